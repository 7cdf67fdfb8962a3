"""The CasADi functions of one topology, built once per process: IPOPT, Newton, the read-out.

`Compiled` builds them lazily from the topology's symbols (`cr_design.models.reduced.symbols`):
IPOPT on the lifted NLP (`cr_design.models.reduced.lifted`), the shooting fast path
(`cr_design.models.reduced.shooting`), the plain KKT Newton rootfinder, and the read-out of a
solution. `compiled` caches one per (topology, tolerance, iteration limit).
"""

from __future__ import annotations

import os
from collections import OrderedDict
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from cr_design.models.reduced import lifted, shooting
from cr_design.models.reduced.symbols import Symbols, symbols
from cr_design.models.reduced.topology import Topology


@dataclass(frozen=True, eq=False)
class Readout:
    """A solution read out (scaled by L): the chain and both tendons, as numpy arrays."""

    X: NDArray[np.float64]
    """Station x / L, shape (K + 1,)."""
    Y: NDArray[np.float64]
    """Station y / L, shape (K + 1,)."""
    theta: NDArray[np.float64]
    """Station angles, shape (K + 1,), rad."""
    strain: NDArray[np.float64]
    """Axial strain of each interval, shape (K,) (empty without ``axial``)."""
    v_main: NDArray[np.float64]
    """The main tendon's vertices / L, shape (2, P)."""
    v_ant: NDArray[np.float64]
    """The antagonist's vertices / L, shape (2, P)."""
    l_main: float
    """The main tendon's path length / L."""
    l_ant: float
    """The antagonist's path length / L."""

    @classmethod
    def of(cls, outputs: Sequence[Any]) -> Readout:
        """From the outputs of ``Compiled.readout`` (or of the shooting ``full`` after its core)."""
        X, Y, TH, EPS, VM, VA, LM, LA = (np.asarray(v) for v in outputs)
        return cls(X.ravel(), Y.ravel(), TH.ravel(), EPS.ravel(), VM, VA, float(LM.ravel()[0]), float(LA.ravel()[0]))


class Compiled:
    """The CasADi functions of one topology: IPOPT solvers, the Newton rootfinder, the read-out."""

    def __init__(self, topology: Topology, tol: float, max_iter: int) -> None:
        import casadi as cs

        self.topology = topology
        sym = symbols(topology, cs)
        self.n_g = 1 + int(topology.antagonist)
        self.n_eq = lifted.n_equalities(topology)
        self._lifted: Any = None
        self._ipopt_base = {
            "print_time": False, "error_on_fail": False,
            "ipopt": {"print_level": 0, "sb": "yes", "tol": tol, "constr_viol_tol": tol,
                      "dual_inf_tol": 1e-8, "compl_inf_tol": tol, "acceptable_iter": 0,
                      "max_iter": max_iter, "bound_relax_factor": 0.0, "honor_original_bounds": "yes"},
        }
        self._ipopt: dict[bool, Any] = {}
        self._sym: Symbols = sym
        self._kkt_newton: Any = None
        self._shoot: dict[bool, Any] = {}
        self._tol = tol
        vm = cs.horzcat(*[cs.vertcat(a, b) for a, b in sym.v_main])
        va = cs.horzcat(*[cs.vertcat(a, b) for a, b in sym.v_ant])
        self.readout = cs.Function("readout", [sym.x, sym.p],
                                   [sym.X, sym.Y, sym.TH, sym.strain, vm, va, sym.l_main, sym.l_ant])
        self._memo: dict[str, Any] = {}
        self._size = self.readout.n_instructions()  # the expression graph's size, a floor of what a build holds
        self.bytes = 0  # what this topology holds, estimated, bytes (`compiled` bounds the sum)

    def grew(self, rss_before: int, floor_per_instruction: int) -> None:
        """Account for a build: the process's resident growth since ``rss_before`` (bytes), at least
        ``floor_per_instruction`` bytes per instruction of the read-out (memory freed by an evicted
        topology and reused by this build does not show as growth)."""
        self.bytes += max(resident_bytes() - rss_before, floor_per_instruction * self._size)

    def memo(self, key: str, build: Any) -> Any:
        """``build()`` once per topology, kept (and evicted) with it: e.g. the friction shooting
        functions (`cr_design.models.reduced.friction.functions`)."""
        if key not in self._memo:
            r0 = resident_bytes()
            self._memo[key] = build()
            self.grew(r0, FLOOR_SHOOTING)
        return self._memo[key]

    def read(self, x: NDArray, p: Any) -> Readout:
        """The `Readout` of the NLP variables ``x`` at parameters ``p``."""
        return Readout.of(self.readout(x, p))

    def has_ipopt(self, warm: bool) -> bool:
        """Whether `ipopt` of this kind is built already."""
        return warm in self._ipopt

    def has_shooting(self, codegen: bool) -> bool:
        """Whether `shooting` of this kind is built already."""
        return codegen in self._shoot

    def ipopt(self, warm: bool) -> Any:
        """IPOPT on the lifted NLP (`cr_design.models.reduced.lifted`), built on first use; ``warm``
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
            r0 = resident_bytes()
            if self._lifted is None:
                self._lifted = lifted.build(self.topology, self._sym)
            self._ipopt[warm] = cs.nlpsol(f"reduced_ipopt_{int(warm)}", "ipopt", self._lifted[0], opts)
            self.grew(r0, FLOOR_IPOPT)
        return self._ipopt[warm]

    def lift(self, x: NDArray, p: Any) -> NDArray:
        """The IPOPT variables of the chain described by ``x`` (core and delta); needs `ipopt` first."""
        return np.asarray(self._lifted[1](x, p)).ravel()

    def kkt_newton(self, z0: NDArray, p: NDArray) -> tuple[NDArray, bool, int]:
        """Newton's method on the full optimality conditions in (theta, u, lambda) (CasADi rootfinder).

        The plain alternative to the shooting fast path (`cr_design.models.reduced.shooting`): the
        same equations with 2K + 1 unknowns and a structurally dense Jacobian; kept for the
        benchmark and as a cross-check (thin discs only: it has no rows for rigid discs). Returns
        (z, success, iterations).
        """
        if self.topology.rigid:
            from cr_design.errors import InputError

            raise InputError("discs.rigid: the plain KKT Newton solver models thin discs only; use the shooting or IPOPT")
        if self._kkt_newton is None:
            self._kkt_newton = self._build_kkt_newton()
        z = np.asarray(self._kkt_newton(z0, p)).ravel()
        st = self._kkt_newton.stats()
        ok = bool(st.get("success", False)) and bool(np.all(np.isfinite(z)))
        return z, ok, int(st.get("iter_count", 0) or 0)

    def _build_kkt_newton(self) -> Any:
        import casadi as cs

        topology, sym, tol = self.topology, self._sym, self._tol
        x, q = sym.x, sym.params
        # Newton system of the optimality conditions with one taut tendon (delta eliminated).
        core = x[: topology.n_core]
        lam = cs.SX.sym("lam")
        zero_delta = cs.vertcat(core, cs.SX.zeros(topology.n_delta))
        f_core = cs.substitute(sym.energy, x, zero_delta)
        act = q.active
        c = 0.5 * (1 + act) * (sym.l_main - q.t_main) + 0.5 * (1 - act) * (sym.l_ant - q.t_ant)
        c = cs.substitute(c, x, zero_delta)
        z = cs.vertcat(core, lam)
        resid = cs.vertcat(cs.gradient(f_core + lam * c, core), c - lam * q.inv_k)
        kkt = cs.Function("kkt", [z, sym.p], [resid])
        return cs.rootfinder("kkt_newton", "newton", kkt,
                             {"abstol": tol, "max_iter": 30, "error_on_fail": False, "linear_solver": "csparse"})

    def shooting(self, codegen: bool = False) -> tuple[Any, Any, Any]:
        """``(residual, jacobian, full)`` of the shooting fast path (`cr_design.models.reduced.shooting.build`),
        built on first use; ``codegen`` compiles the residual and ``full`` to C
        (`cr_design.models.reduced.codegen`) and differentiates the compiled residual."""
        if codegen not in self._shoot:
            r0 = resident_bytes()
            self._shoot_build(codegen)
            self.grew(r0, FLOOR_SHOOTING)
        return self._shoot[codegen]

    def _shoot_build(self, codegen: bool) -> None:
        if codegen not in self._shoot:
            if codegen:
                from cr_design.models.reduced import codegen as cg

                plain = self.shooting(False)
                resid, full = plain[0].fn, plain[2].fn
                fast = cg.compile_function(resid)
                jac = cg.ForwardDifferenceJacobian(shooting.Buffered(fast)) if fast is not resid else plain[1]
                self._shoot[True] = (shooting.Buffered(fast), jac, shooting.Buffered(cg.compile_function(full)))
            else:
                from cr_design.models.reduced.codegen import ForwardDifferenceJacobian

                resid, jac, full = shooting.build(self.topology, self.readout)
                fast = shooting.Buffered(resid)
                jac = shooting.Buffered(jac) if jac is not None else ForwardDifferenceJacobian(fast)
                self._shoot[False] = (fast, jac, shooting.Buffered(full))


#: Most topologies kept built in one process (least recently used go first), and the most memory
#: they may hold together (`Compiled.bytes`: each topology's resident growth while its functions
#: were built, at least a floor per instruction of its read-out). A thin-disc topology without
#: IPOPT holds 20-30 MB, one with rigid discs, friction, gravity and IPOPT about 80-100 MB; a
#: process that solves many designs of different topologies (1,000 random designs,
#: benchmarks/bench_memory.py) otherwise grows past 4.7 GB. The GA reuses a few topologies.
CACHE_SIZE = 32
CACHE_BYTES = 640 * 2**20
FLOOR_READOUT = 1_500  # bytes per read-out instruction: the symbols and the read-out (measured 2,400-4,000)
FLOOR_SHOOTING = 500  # the shooting functions
FLOOR_IPOPT = 2_000  # the lifted NLP and IPOPT (measured 3,000-4,000)
_CACHE: OrderedDict[tuple, Compiled] = OrderedDict()


def resident_bytes() -> int:
    """This process's resident memory, bytes (Linux ``/proc/self/statm``; 0 elsewhere)."""
    try:
        with open("/proc/self/statm") as fh:
            return int(fh.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")
    except (OSError, ValueError, IndexError):
        return 0


def held_bytes() -> int:
    """What the cached topologies hold together, estimated, bytes."""
    return sum(c.bytes for c in _CACHE.values())


def kept() -> int:
    """How many topologies the cache keeps built."""
    return len(_CACHE)


def compiled(topology: Topology, tol: float, max_iter: int) -> Compiled:
    """The cached `Compiled` of a topology (built on first use in this process; at most
    `CACHE_SIZE` are kept, holding at most `CACHE_BYTES` together: the least recently used go
    first, never the one returned)."""
    key = (topology, tol, max_iter)
    if key in _CACHE:
        _CACHE.move_to_end(key)
        built = _CACHE[key]
    else:
        r0 = resident_bytes()
        built = _CACHE[key] = Compiled(topology, tol, max_iter)
        built.grew(r0, FLOOR_READOUT)
    evicted = False
    while len(_CACHE) > 1 and (len(_CACHE) > CACHE_SIZE or held_bytes() > CACHE_BYTES):
        _CACHE.popitem(last=False)
        evicted = True
    if evicted:
        _return_freed_memory()
    return built


def _return_freed_memory() -> None:
    """Give the memory of evicted topologies back to the system (glibc's ``malloc_trim``), so that
    the process stays small and the next build's resident growth is what it holds."""
    try:
        import ctypes

        ctypes.CDLL("libc.so.6").malloc_trim(0)
    except (OSError, AttributeError):
        pass
