"""Several tendons (``Design.tendons``): the reduced model's equilibrium with one tension per tendon piece.

The rod is the same Hencky bar chain as for one tendon (`cr_design.models.reduced.kinematics`,
stations from the one mesher at every disc and every tendon's crossing midpoints, scaled by L and
EI / L). Tendon t runs through its own vertices (its guide holes at its signed offset on discs
0..end_disc, the centreline at its crossing midpoints) and pulls the rod only there, so a tendon
ending at disc k acts on the rod below k only. Unknowns: the chain's variables x (theta_1..theta_K,
u_0..u_{K-1}) and the scaled tension tau_p = T_p L^2 / EI of every straight piece p. Equations:

    dE/dx + sum_p tau_p dl_p/dx = 0                       (equilibrium, the virtual work of the pieces)
    sum_{p in t} l_p = (l0_t - w_motor(t)) / L            (taut tendon t; slack: tau of its first piece = 0)
    tau_{p+1} = tau_p exp(c_t |turn_p|)                   (at each inner vertex; c_t = -/+ mu_t wind/release)

Without friction (mu_t = 0) every piece of a tendon carries its tendon's tension and these are the
optimality conditions of the energy minimum under "path_t <= l0_t - w" that IPOPT solves
(`system`, ``nlp``); its multipliers are the tensions. Newton's method solves the equations
(least-squares steps, so two tendons on one route share their summed tension evenly), continued
in the windings from the straight rod or the last solution of the same design; which tendons are
taut is settled by an active-set loop (a taut tendon pushing or a slack one too long flips).
The solution of the frictionless conditions is the same discrete equilibrium as the
single-tendon model's where that applies.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from cr_design.design import Design, direction_sign
from cr_design.errors import InputError
from cr_design.models.reduced import kinematics as kin
from cr_design.models.reduced.config import ReducedConfig
from cr_design.models.reduced.grid import station_grid, station_loads_N
from cr_design.models.reduced.topology import scale_alpha
from cr_design.tendons import route_length_mm


@dataclass(frozen=True)
class SeveralTopology:
    """What fixes the structure of the several-tendon system: K, the axial strain, each tendon's vertices."""

    n_intervals: int
    axial: bool
    vertices: tuple[int, ...]
    """Vertices V_t of each tendon (guides 0..end_disc and its crossing points)."""

    @property
    def n_core(self) -> int:
        return self.n_intervals * (2 if self.axial else 1)

    @property
    def pieces(self) -> tuple[int, ...]:
        return tuple(v - 1 for v in self.vertices)


def tendon_layout(design: Design, disc_index: NDArray, crossing_s: dict[float, int], s_mm: NDArray
                  ) -> list[tuple[NDArray[np.int64], NDArray[np.float64]]]:
    """Per route: (station of each vertex in path order, signed offset / mm of each: 0 at a crossing point)."""
    out = []
    pos = design.disc_positions_mm
    for r in design.routes:
        side = r.side
        st, off = [], []
        for n in range(int(r.end_disc) + 1):
            if n in r.crossings:
                st.append(crossing_s[0.5 * (pos[n - 1] + pos[n])])
                off.append(0.0)
                side = -side
            st.append(int(disc_index[n]))
            off.append(side * r.radius_mm)
        out.append((np.array(st, dtype=np.int64), np.array(off)))
    return out


def n_params(topo: SeveralTopology) -> int:
    """Length of `system`'s parameter vector p."""
    k = topo.n_intervals
    return k + 1 + 2 * (k + 1) + sum(v * (k + 1) + v + 1 + (v - 2) + 1 for v in topo.vertices)


def unpack(topo: SeveralTopology, p: Any, cs: Any) -> tuple[list, Any, Any, Any, list[tuple]]:
    """The parts of p (CasADi): (g (K scalars), alpha, fx (K + 1), fy (K + 1), per tendon (sel (V_t x (K + 1)),
    off (V_t), target, c (V_t - 2), taut)); see `system`."""
    k = topo.n_intervals
    g = [p[i] for i in range(k)]
    at = 3 * k + 3
    tendons = []
    for v in topo.vertices:
        sel = cs.reshape(p[at:at + v * (k + 1)], k + 1, v).T
        at += v * (k + 1)
        tendons.append((sel, p[at:at + v], p[at + v], p[at + v + 1:at + 2 * v - 1], p[at + 2 * v - 1]))
        at += 2 * v
    return g, p[k], p[k + 1:2 * k + 2], p[2 * k + 2:3 * k + 3], tendons


def several_grid(design: Design, resolution_mm: float) -> tuple[Design, Any, list[tuple[NDArray[np.int64], NDArray[np.float64]]]]:
    """The stations of a several-tendon design and its routes on them: (the one-tendon design whose
    crossings are the union of the tendons', which the one mesher grids; its `station_grid`; each
    route's `tendon_layout`). The reduced model and the batched solver share it."""
    union = tuple(sorted({j for r in design.routes for j in r.crossings}))
    grid_design = Design(design.segments_mm, union, 0.0, design.rod, design.discs, tendon=design.tendon)
    grid = station_grid(grid_design, resolution_mm)
    pos = design.disc_positions_mm
    crossing_s = {0.5 * (pos[j - 1] + pos[j]): int(i) for j, i in zip(union, grid.crossing_index)}
    return grid_design, grid, tendon_layout(design, grid.disc_index, crossing_s, grid.s_mm)


@functools.lru_cache(maxsize=16)
def system(topo: SeveralTopology) -> dict[str, Any]:
    """CasADi functions of one topology: ``F(v, p)``, ``J(v, p)``, ``read(v, p)`` and the frictionless NLP.

    p = (g (K), alpha, fx (K + 1), fy (K + 1), then per tendon: its one-hot vertex stations (V_t (K + 1)),
    offsets / L (V_t), target path / L, c_g of its inner vertices (V_t - 2), taut (0 / 1)).
    """
    import casadi as cs

    k = topo.n_intervals
    x = cs.SX.sym("x", topo.n_core)
    tau = cs.SX.sym("tau", sum(topo.pieces))
    p = cs.SX.sym("p", n_params(topo))
    g, alpha, fx, fy, tendons = unpack(topo, p, cs)
    theta = [cs.SX(0.0)] + [x[i] for i in range(k)]
    u = [x[k + i] for i in range(k)] if topo.axial else []
    strain = [alpha * ui for ui in u] if topo.axial else None
    xs, ys = kin.chain_positions(theta, g, strain, cs)
    X, Y, TH = cs.vertcat(*xs), cs.vertcat(*ys), cs.vertcat(*theta)
    energy = kin.bending_energy(theta, g, 1.0) - cs.dot(fx, X) - cs.dot(fy, Y)
    if topo.axial:
        energy = energy + kin.axial_energy(u, g, 1.0)
    work, rows_len, rows_slip, paths, verts, constraints = 0.0, [], [], [], [], []
    t0 = 0
    for v, (sel, off, target, c, taut) in zip(topo.vertices, tendons):
        pts = []
        for i in range(v):
            a = cs.dot(sel[i, :].T, TH)
            pts.append(kin.guide_hole(cs.dot(sel[i, :].T, X), cs.dot(sel[i, :].T, Y), a, off[i], cs))
        d = [(pts[i + 1][0] - pts[i][0], pts[i + 1][1] - pts[i][1]) for i in range(v - 1)]
        lens = [cs.sqrt(dx**2 + dy**2) for dx, dy in d]
        ts = [tau[t0 + i] for i in range(v - 1)]
        work = work + sum(ti * li for ti, li in zip(ts, lens))
        path = sum(lens)
        rows_len.append(taut * (path - target) + (1 - taut) * ts[0])
        for i in range(v - 2):
            turn = cs.fabs(cs.atan2(d[i][0] * d[i + 1][1] - d[i][1] * d[i + 1][0], d[i][0] * d[i + 1][0] + d[i][1] * d[i + 1][1]))
            rows_slip.append(ts[i + 1] - ts[i] * cs.exp(c[i] * turn))
        paths.append(path)
        constraints.append(path - target)
        verts.append(cs.horzcat(*[cs.vertcat(a, b) for a, b in pts]))
        t0 += v - 1
    vv = cs.vertcat(x, tau)
    res = cs.vertcat(cs.gradient(energy + work, x), *rows_len, *rows_slip)
    out = {
        "F": cs.Function("several_r", [vv, p], [res]),
        "J": cs.Function("several_j", [vv, p], [cs.jacobian(res, vv)]),
        "read": cs.Function("several_read", [vv, p], [X, Y, TH, cs.vertcat(*strain) if strain else cs.SX.zeros(0, 1),
                                                      cs.vertcat(*paths), *verts]),
        "nlp": {"x": x, "p": p, "f": energy, "g": cs.vertcat(*constraints)},
    }
    return out


@functools.lru_cache(maxsize=16)
def ipopt(topo: SeveralTopology, tol: float, max_iter: int) -> Any:
    """IPOPT on the frictionless NLP: min E subject to path_t <= target_t (its multipliers: the tensions)."""
    import casadi as cs

    opts = {"print_time": False, "error_on_fail": False,
            "ipopt": {"print_level": 0, "sb": "yes", "tol": tol, "constr_viol_tol": tol, "acceptable_iter": 0,
                      "max_iter": max(max_iter, 200), "bound_relax_factor": 0.0}}
    return cs.nlpsol("several_ipopt", "ipopt", system(topo)["nlp"], opts)


class SeveralPrepared:
    """One several-tendon design prepared: its grid, topology, scaled parameters (windings apart)."""

    def __init__(self, design: Design, config: ReducedConfig, direction: str) -> None:
        if design.discs.rigid:
            raise InputError("discs.rigid: several tendons are modelled with thin discs (discs.rigid = false)")
        if config.tendon != "inextensible":
            raise InputError("tendon: several tendons are modelled inextensible (ReducedConfig.tendon)")
        self.design, self.config = design, config
        grid_design, grid, self.layout = several_grid(design, config.resolution_mm)
        self.grid = grid
        k = grid.n_intervals
        self.topology = SeveralTopology(k, config.axial, tuple(len(st) for st, _ in self.layout))
        L, ei = design.length_mm, design.rod.bending_stiffness_Nmm2
        self.L, self.force_scale = L, ei / L**2
        self.l0 = np.array([route_length_mm(design.segments_mm, r) for r in design.routes])
        loads = station_loads_N(grid_design, grid, config.gravity_direction_deg) * (L**2 / ei) if config.gravity \
            else np.zeros((k + 1, 2))
        self.has_loads = bool(np.any(loads))
        sign = direction_sign(direction)
        self._head = np.concatenate([grid.spacing_mm / L, [scale_alpha(ei, design.rod.axial_stiffness_N, L)],
                                     loads[:, 0], loads[:, 1]])
        self._tendon_parts = []
        for (st, off), r in zip(self.layout, design.routes):
            sel = np.zeros((len(st), k + 1))
            sel[np.arange(len(st)), st] = 1.0
            c = np.full(len(st) - 2, sign * float(r.friction_coefficient))
            self._tendon_parts.append((sel.ravel(), off / L, c))
        self.motor = np.array([r.motor for r in design.routes])

    def targets(self, windings_mm: NDArray[np.float64]) -> NDArray[np.float64]:
        """(l0_t - w_motor(t)) / L per tendon, shape (T,)."""
        return (self.l0 - np.asarray(windings_mm, dtype=float)[self.motor]) / self.L

    def params(self, windings_mm: NDArray[np.float64], taut: NDArray[np.bool_]) -> NDArray[np.float64]:
        """The parameter vector of `system` at these windings (one per motor) and taut tendons."""
        return self.params_of(self.targets(windings_mm), taut)

    def params_of(self, targets: NDArray[np.float64], taut: NDArray[np.bool_], load_factor: float = 1.0
                  ) -> NDArray[np.float64]:
        """The parameter vector of `system` at these target paths / L (T,), taut tendons and a factor on the loads."""
        head = self._head
        if load_factor != 1.0:
            k = self.topology.n_intervals
            head = head.copy()
            head[k + 1:] *= load_factor
        parts = [head]
        for (sel, off, c), t, tt in zip(self._tendon_parts, targets, taut):
            parts += [sel, off, [t], c, [float(tt)]]
        return np.concatenate(parts)

    def piece_slices(self) -> list[slice]:
        """The slice of each tendon's pieces in tau."""
        out, at = [], 0
        for n in self.topology.pieces:
            out.append(slice(at, at + n))
            at += n
        return out


def newton(prep: SeveralPrepared, v0: NDArray, p: NDArray, tol: float, max_iter: int = 40
           ) -> tuple[NDArray[np.float64], bool, int]:
    """Newton's method on `system`'s equations, least-squares steps, backtracking on max |r|."""
    fn = system(prep.topology)
    F, J = fn["F"], fn["J"]
    v = np.array(v0, dtype=float)
    r = np.asarray(F(v, p)).ravel()
    norm = float(np.abs(r).max())
    nc = prep.topology.n_core
    for it in range(max_iter):
        if not np.isfinite(norm):
            return v, False, it
        if norm <= tol:
            return v, True, it
        step = -np.linalg.lstsq(np.asarray(J(v, p)), r, rcond=None)[0]
        big = float(np.max(np.abs(step[:nc]))) / 0.5
        if big > 1.0:
            step /= big
        for _ in range(10):
            rn = np.asarray(F(v + step, p)).ravel()
            nn = float(np.abs(rn).max())
            if np.isfinite(nn) and (nn < norm or nn <= tol):
                break
            step *= 0.5
        else:
            return v, False, it + 1
        v, r, norm = v + step, rn, nn
    return v, norm <= tol, max_iter
