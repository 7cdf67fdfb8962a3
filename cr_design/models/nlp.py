"""The reduced model's NLP, its Newton system and its read-out, built once per topology.

Everything is scaled: lengths by L, energies by EI / L, so that the shape does not depend on E
without gravity and the tension is T = lambda EI / L^2 with lambda the multiplier of the scaled
length constraint.

Decision variables x (scaled): theta_1..theta_K (theta_0 = 0 is the clamp), u_0..u_{K-1} (axial
strain eps_k = alpha u_k, alpha = sqrt(EI / (EA L^2)); only with ``axial``), and with a spring
tendon the elongations delta (main, antagonist) >= 0.

Parameters p (one vector, see :func:`parameter_vector`): the interval lengths, the one-hot
selection of the disc and crossing stations (so that one NLP serves every design with the same
number of stations), R, alpha, the station loads, the tendon's side at the disc stations, 1/k,
and last the winding's part: the two target path lengths l0 -/+ w and the active tendon of the
Newton system.

    minimize   E_bend + E_axial - sum_k f_k . p_k (+ k/2 delta^2)
    subject to path_main(x) - delta_main <= l0 - w,   path_antagonist(x) - delta_ant <= l0 + w
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from cr_design.models import kinematics as kin


@dataclass(frozen=True)
class Topology:
    """What fixes the NLP's structure."""

    n_segments: int
    crossings: tuple[int, ...]
    n_intervals: int
    axial: bool
    spring: bool
    antagonist: bool

    @property
    def n_theta(self) -> int:
        return self.n_intervals

    @property
    def n_strain(self) -> int:
        return self.n_intervals if self.axial else 0

    @property
    def n_core(self) -> int:
        """Variables of the Newton system besides the multiplier (theta and u)."""
        return self.n_theta + self.n_strain

    @property
    def n_delta(self) -> int:
        return (1 + int(self.antagonist)) if self.spring else 0

    @property
    def n_x(self) -> int:
        return self.n_core + self.n_delta

    @property
    def n_vertices(self) -> int:
        return self.n_segments + 1 + len(self.crossings)

    @property
    def n_params(self) -> int:
        k, nd, nc = self.n_intervals, self.n_segments + 1, len(self.crossings)
        return k + (nd + nc) * (k + 1) + 2 + 3 * (k + 1) + 1 + N_WINDING_PARAMS


#: The last parameters, the only ones that change with the winding: (l0 - w) / L, (l0 + w) / L, active.
N_WINDING_PARAMS = 3


def sides(topology: Topology) -> NDArray[np.float64]:
    """Side (+1 / -1) of the main tendon at each disc, shape (N + 1,)."""
    out = np.ones(topology.n_segments + 1)
    side = 1.0
    for n in range(1, topology.n_segments + 1):
        if n in topology.crossings:
            side = -side
        out[n] = side
    return out


def parameter_vector(topology: Topology, spacing: NDArray, disc_index: NDArray, crossing_index: NDArray,
                     radius: float, alpha: float, target_main: float, target_antagonist: float,
                     loads: NDArray, inv_stiffness: float, active: float) -> NDArray[np.float64]:
    """The NLP parameters (all scaled by L and EI) in the order :func:`unpack` reads them.

    Args:
        spacing: g_k / L, shape (K,).
        disc_index, crossing_index: station indices, shapes (N + 1,) and (C,).
        radius: R / L. alpha: sqrt(EI / (EA L^2)).
        target_main, target_antagonist: (l0 - w) / L and (l0 + w) / L.
        loads: station forces F_k L^2 / EI, shape (K + 1, 2).
        inv_stiffness: EI / (k L^3) for a spring tendon (0 for an inextensible one).
        active: +1 when the main tendon is taut in the Newton system, -1 for the antagonist.
    """
    k = topology.n_intervals
    sel = np.zeros((len(disc_index) + len(crossing_index), k + 1))
    sel[np.arange(len(disc_index)), disc_index] = 1.0
    sel[len(disc_index) + np.arange(len(crossing_index)), crossing_index] = 1.0
    station_side = np.zeros(k + 1)
    station_side[disc_index] = sides(topology)
    return np.concatenate([spacing, sel.ravel(), [radius, alpha], loads[:, 0], loads[:, 1], station_side,
                           [inv_stiffness, target_main, target_antagonist, active]])


def unpack(topology: Topology, p: Any, cs: Any) -> dict[str, Any]:
    """The named parts of the symbolic parameter vector ``p`` (see :func:`parameter_vector`).

    ``sel`` is the (N + 1 + C) x (K + 1) one-hot selection of the disc and crossing stations;
    ``station_side`` is the main tendon's side at each disc station (0 elsewhere).
    """
    k, n = topology.n_intervals, topology.n_segments
    nsel = n + 1 + len(topology.crossings)
    at = 0
    g = [p[at + i] for i in range(k)]
    at += k
    sel = cs.reshape(p[at:at + nsel * (k + 1)], k + 1, nsel).T
    at += nsel * (k + 1)
    radius, alpha = p[at], p[at + 1]
    at += 2
    fx, fy, station_side = p[at:at + k + 1], p[at + k + 1:at + 2 * (k + 1)], p[at + 2 * (k + 1):at + 3 * (k + 1)]
    at += 3 * (k + 1)
    return dict(g=g, sel=sel, radius=radius, alpha=alpha, fx=fx, fy=fy, station_side=station_side,
                inv_k=p[at], t_main=p[at + 1], t_ant=p[at + 2], active=p[at + 3])


def _symbols(topology: Topology, cs: Any) -> dict[str, Any]:
    """Symbolic variables, parameters and every derived expression of one topology."""
    k, n = topology.n_intervals, topology.n_segments
    x = cs.SX.sym("x", topology.n_x)
    p = cs.SX.sym("p", topology.n_params)
    theta = [cs.SX(0.0)] + [x[i] for i in range(k)]
    u = [x[k + i] for i in range(topology.n_strain)]
    delta = [x[topology.n_core + i] for i in range(topology.n_delta)]
    q = unpack(topology, p, cs)
    g, sel, radius, alpha, fx, fy = q["g"], q["sel"], q["radius"], q["alpha"], q["fx"], q["fy"]
    t_main, t_ant, inv_k, active = q["t_main"], q["t_ant"], q["inv_k"], q["active"]
    strain = [alpha * ui for ui in u] if topology.axial else None
    xs, ys = kin.chain_positions(theta, g, strain, cs)
    X, Y, TH = cs.vertcat(*xs), cs.vertcat(*ys), cs.vertcat(*theta)
    # Discs 0 and N sit on stations 0 and K by construction; the others are selected.
    disc = [(xs[0], ys[0], theta[0])]
    disc += [(cs.dot(sel[i, :].T, X), cs.dot(sel[i, :].T, Y), cs.dot(sel[i, :].T, TH)) for i in range(1, n)]
    disc += [(xs[-1], ys[-1], theta[-1])]
    cross = [(cs.dot(sel[n + 1 + i, :].T, X), cs.dot(sel[n + 1 + i, :].T, Y)) for i in range(len(topology.crossings))]
    side = sides(topology)
    v_main = kin.tendon_vertices(disc, side, radius, topology.crossings, cross, cs)
    v_ant = kin.tendon_vertices(disc, -side, radius, topology.crossings, cross, cs)
    l_main, l_ant = kin.path_length(v_main, cs), kin.path_length(v_ant, cs)

    energy = kin.bending_energy(theta, g, 1.0) - cs.dot(fx, X) - cs.dot(fy, Y)
    if topology.axial:
        energy = energy + kin.axial_energy(u, g, 1.0)
    return dict(x=x, p=p, X=X, Y=Y, TH=TH, u=u, delta=delta, energy=energy, l_main=l_main, l_ant=l_ant,
                t_main=t_main, t_ant=t_ant, inv_k=inv_k, active=active, v_main=v_main, v_ant=v_ant,
                strain=cs.vertcat(*strain) if strain else cs.SX.zeros(0, 1), g=g, sel=sel, radius=radius,
                alpha=alpha, fx=fx, fy=fy)


class Compiled:
    """The CasADi functions of one topology: IPOPT solvers, the Newton rootfinder, the read-out."""

    def __init__(self, topology: Topology, tol: float, max_iter: int) -> None:
        import casadi as cs

        self.topology = topology
        sym = _symbols(topology, cs)
        x, p = sym["x"], sym["p"]
        self.n_g = 1 + int(topology.antagonist)
        self._lifted: Any = None
        self._ipopt_base = {
            "print_time": False, "error_on_fail": False,
            "ipopt": {"print_level": 0, "sb": "yes", "tol": tol, "constr_viol_tol": tol,
                      "dual_inf_tol": 1e-8, "compl_inf_tol": tol, "acceptable_iter": 0,
                      "max_iter": max_iter, "bound_relax_factor": 0.0, "honor_original_bounds": "yes"},
        }
        self._ipopt: dict[bool, Any] = {}
        self._sym = sym
        self._kkt_newton: Any = None
        self._shoot: dict[bool, Any] = {}
        self._tol = tol
        n_v = topology.n_vertices
        vm = cs.horzcat(*[cs.vertcat(a, b) for a, b in sym["v_main"]])
        va = cs.horzcat(*[cs.vertcat(a, b) for a, b in sym["v_ant"]])
        self.readout = cs.Function("readout", [x, p],
                                   [sym["X"], sym["Y"], sym["TH"], sym["strain"], vm, va, sym["l_main"], sym["l_ant"]])
        assert vm.shape == (2, n_v)

    def ipopt(self, warm: bool) -> Any:
        """IPOPT on the lifted NLP (:mod:`cr_design.models.lifted`), built on first use; ``warm``
        starts with a small barrier parameter from given multipliers."""
        if warm not in self._ipopt:
            import casadi as cs

            opts = {**self._ipopt_base, "ipopt": dict(self._ipopt_base["ipopt"])}
            if warm:
                # a warm start converges in a few iterations or is far from the answer: then the
                # caller falls back to a cold start (or, in a sweep, reports the failure)
                opts["ipopt"]["max_iter"] = min(30, opts["ipopt"]["max_iter"])
                opts["ipopt"].update({"warm_start_init_point": "yes", "mu_init": 1e-6,
                                      "warm_start_bound_push": 1e-9, "warm_start_mult_bound_push": 1e-9,
                                      "warm_start_slack_bound_push": 1e-9})
            if self._lifted is None:
                from cr_design.models import lifted

                self._lifted = lifted.build(self.topology, self._sym)
                self.n_eq = lifted.n_equalities(self.topology)
            self._ipopt[warm] = cs.nlpsol(f"reduced_ipopt_{int(warm)}", "ipopt", self._lifted[0], opts)
        return self._ipopt[warm]

    def lift(self, x: NDArray, p: Any) -> NDArray:
        """The IPOPT variables of the chain described by ``x`` (core and delta); needs :meth:`ipopt` first."""
        return np.asarray(self._lifted[1](x, p)).ravel()

    def kkt_newton(self, z0: NDArray, p: NDArray) -> tuple[NDArray, bool, int]:
        """Newton's method on the full optimality conditions in (theta, u, lambda) (CasADi rootfinder).

        The plain alternative to the shooting fast path (:mod:`cr_design.models.shooting`): the
        same equations with 2K + 1 unknowns and a structurally dense Jacobian; kept for the
        benchmark and as a cross-check. Returns (z, success, iterations).
        """
        if self._kkt_newton is None:
            self._kkt_newton = self._build_kkt_newton()
        z = np.asarray(self._kkt_newton(z0, p)).ravel()
        st = self._kkt_newton.stats()
        ok = bool(st.get("success", False)) and bool(np.all(np.isfinite(z)))
        return z, ok, int(st.get("iter_count", 0) or 0)

    def _build_kkt_newton(self) -> Any:
        import casadi as cs

        topology, sym, x, p, tol = self.topology, self._sym, self._sym["x"], self._sym["p"], self._tol
        # Newton system of the optimality conditions with one taut tendon (delta eliminated).
        core = x[: topology.n_core]
        lam = cs.SX.sym("lam")
        zero_delta = cs.vertcat(core, cs.SX.zeros(topology.n_delta))
        f_core = cs.substitute(sym["energy"], x, zero_delta)
        act = sym["active"]
        c = 0.5 * (1 + act) * (sym["l_main"] - sym["t_main"]) + 0.5 * (1 - act) * (sym["l_ant"] - sym["t_ant"])
        c = cs.substitute(c, x, zero_delta)
        z = cs.vertcat(core, lam)
        resid = cs.vertcat(cs.gradient(f_core + lam * c, core), c - lam * sym["inv_k"])
        kkt = cs.Function("kkt", [z, p], [resid])
        return cs.rootfinder("kkt_newton", "newton", kkt,
                             {"abstol": tol, "max_iter": 30, "error_on_fail": False, "linear_solver": "csparse"})

    def shooting(self, codegen: bool = False) -> tuple[Any, Any, Any]:
        """``(residual, jacobian, full)`` of the shooting fast path (:func:`cr_design.models.shooting.build`),
        built on first use; ``codegen`` compiles the residual and ``full`` to C
        (:mod:`cr_design.models.codegen`) and differentiates the compiled residual."""
        if codegen not in self._shoot:
            if codegen:
                from cr_design.models import codegen as cg

                from cr_design.models.shooting import Buffered

                plain = self.shooting(False)
                resid, full = plain[0].fn, plain[2].fn
                fast = cg.compile_function(resid)
                jac = cg.ForwardDifferenceJacobian(Buffered(fast)) if fast is not resid else plain[1]
                self._shoot[True] = (Buffered(fast), jac, Buffered(cg.compile_function(full)))
            else:
                from cr_design.models import shooting
                from cr_design.models.codegen import ForwardDifferenceJacobian

                resid, jac, full = shooting.build(self.topology, self.readout)
                fast = shooting.Buffered(resid)
                jac = shooting.Buffered(jac) if jac is not None else ForwardDifferenceJacobian(fast)
                self._shoot[False] = (fast, jac, shooting.Buffered(full))
        return self._shoot[codegen]


_CACHE: dict[tuple, Compiled] = {}


def compiled(topology: Topology, tol: float, max_iter: int) -> Compiled:
    """The cached :class:`Compiled` of a topology (built on first use in this process)."""
    key = (topology, tol, max_iter)
    if key not in _CACHE:
        _CACHE[key] = Compiled(topology, tol, max_iter)
    return _CACHE[key]


def scale_alpha(ei: float, ea: float, length: float) -> float:
    """alpha = sqrt(EI / (EA L^2)) (strain per unit of the scaled variable u)."""
    return math.sqrt(ei / (ea * length**2))
