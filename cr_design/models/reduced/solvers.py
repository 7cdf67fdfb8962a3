"""The reduced model's two solvers on one prepared design: the shooting fast path and IPOPT.

Each takes a `Prepared` design and a start
(`SolverState` or None) and returns ``(state or None,
iterations, reason of a failure)``. A state is returned only if it passes `accept`: the
checks every answer must pass (tension >= 0, both tendon constraints satisfied, no tendon piece
reversed). [`cr_design.models.reduced`][cr_design.models.reduced] chooses which solver runs when.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from cr_design.failures import solver_reason
from cr_design.models.reduced import continuation, shooting
from cr_design.models.reduced.acceptance import ACCEPT_TOL, ANTAGONIST_LONG, MAIN_LONG, NEGATIVE_TENSION
from cr_design.models.reduced.compiled import Readout
from cr_design.models.reduced.config import ReducedConfig
from cr_design.models.reduced.problem import Prepared, SolverState
from cr_design.models.reduced.reach import reversed_piece

_INF = float("inf")

Outcome = tuple[SolverState | None, int, str]


def x_full(prob: Prepared, core: NDArray, lam_m: float, lam_a: float) -> NDArray:
    """The NLP's variables (core, then the spring elongations) of a state."""
    topo = prob.topology
    if not topo.spring:
        return core
    deltas = [max(lam_m, 0.0) * prob.inv_k] + ([max(lam_a, 0.0) * prob.inv_k] if topo.antagonist else [])
    return np.concatenate([core, deltas])


def accept(prob: Prepared, state: SolverState, out: Readout | None = None) -> str:
    """Empty if ``state`` is a valid tension-only equilibrium, else the reason (caches the read-out)."""
    tol = ACCEPT_TOL
    x = x_full(prob, state.core, state.lam_main, state.lam_ant)
    if not np.all(np.isfinite(x)):
        return "non-finite solution"
    if out is None:
        out = prob.comp.read(x, prob.p_dm)
    prob.readout_cache = (state, out)
    if state.lam_main < -tol or state.lam_ant < -tol:
        return NEGATIVE_TENSION
    if out.l_main - max(state.lam_main, 0.0) * prob.inv_k > prob.targets[0] + tol:
        return MAIN_LONG
    if prob.topology.antagonist and out.l_ant - max(state.lam_ant, 0.0) * prob.inv_k > prob.targets[1] + tol:
        return ANTAGONIST_LONG
    return reversed_piece(prob, out)


def shoot(prob: Prepared, start: SolverState | None, config: ReducedConfig, cold: bool = True) -> Outcome:
    """The fast path: Newton on the shooting system from the warm start or (``cold``) a continuation."""
    resid, jac, _ = prob.comp.shooting(config.codegen)
    tol = config.tol
    iters = 0
    if start is not None and start.z is not None and start.active == prob.active:
        z0 = start.z
        dw = prob.design.winding_mm - start.winding_mm
        if dw and start.jac is not None:  # tangent predictor: d(target)/dw = -/+ 1 / L
            e = np.zeros(len(z0))
            e[-1] = prob.active / prob.L
            try:
                z0 = z0 - dw * np.linalg.solve(start.jac, e)
            except np.linalg.LinAlgError:
                pass
        z, ok, iters, why, J = shooting.newton(resid, jac, z0, (prob.pd, prob.pw), tol, start.jac,
                                               max_iter=12 if cold else 4)
        if ok:
            return from_z(prob, z, iters, J, config.codegen)
        if config.solver == "auto" or not cold:
            return None, iters, why
    # Cold: linear beam theory (after settling under the loads), continuation in w.
    state, n, why = continuation.cold(prob, resid, jac, tol,
                                      lambda z, it, J: from_z(prob, z, it, J, config.codegen))
    return state, iters + n, why


def from_z(prob: Prepared, z: NDArray, iters: int, J: NDArray | None, codegen: bool) -> Outcome:
    """The state of a converged shooting solution ``z``, if it passes `accept`."""
    _, _, full = prob.comp.shooting(codegen)
    out = full(z, prob.pd, prob.pw)
    core = np.asarray(out[0]).ravel()
    lam = float(z[1]) / prob.radius
    lam_m, lam_a = (lam, 0.0) if prob.active > 0 else (0.0, lam)
    state = SolverState(core, lam_m, lam_a, prob.design.winding_mm, z, prob.active, J)
    why = accept(prob, state, Readout.of(out[1:]))
    if why:
        return None, iters, solver_reason("newton", why)
    return state, iters, ""


def ipopt(prob: Prepared, start: SolverState | None) -> Outcome:
    """IPOPT on the lifted NLP, warm from ``start`` (with its multipliers) or from the straight rod."""
    topo = prob.topology
    comp = prob.comp
    warm = start is not None
    solver = comp.ipopt(warm)
    n_eq, n_g = comp.n_eq, comp.n_g
    if warm:
        base = x_full(prob, start.core, start.lam_main, start.lam_ant)
        lam_t = [start.lam_main] + ([start.lam_ant] if topo.antagonist else [])
    else:
        base = np.zeros(topo.n_x)
        lam_t = [0.0] * n_g
    x0 = comp.lift(base, prob.p_dm)
    lbx = np.full(len(x0), -_INF)
    lbx[topo.n_core:topo.n_x] = 0.0
    ubg = np.concatenate([np.zeros(n_eq), prob.targets[:n_g]])
    lbg = np.concatenate([np.zeros(n_eq), np.full(n_g, -_INF)])
    lam_g0 = np.concatenate([np.zeros(n_eq), lam_t])
    try:
        sol = solver(x0=x0, p=prob.p_dm, lbx=lbx, ubx=_INF, lbg=lbg, ubg=ubg, lam_g0=lam_g0)
        st = solver.stats()
    except RuntimeError as exc:  # CasADi raises on evaluation errors (NaN) despite error_on_fail
        return None, 0, f"ipopt: {exc}".splitlines()[0]
    x = np.asarray(sol["x"]).ravel()
    lam = np.asarray(sol["lam_g"]).ravel()[n_eq:]
    slack = ubg[n_eq:] - np.asarray(sol["g"]).ravel()[n_eq:]
    lam[slack > 1e-9] = 0.0  # an interior point's multiplier of an inactive constraint is ~mu / slack
    lam_m = float(lam[0])
    lam_a = float(lam[1]) if topo.antagonist else 0.0
    iters = int(st.get("iter_count", 0))
    if not st.get("success", False):
        return None, iters, f"ipopt: {st.get('return_status', 'failed')}"
    core = x[: topo.n_core]
    raw = SolverState(core, lam_m, lam_a, prob.design.winding_mm, None, 1.0)
    why = accept(prob, raw)
    if why:
        return None, iters, solver_reason("ipopt", why)
    lam_m, lam_a = max(lam_m, 0.0), max(lam_a, 0.0)
    active = 1.0 if lam_m >= lam_a else -1.0
    out = prob.readout_cache[1]
    verts = (out.v_main if active > 0 else out.v_ant).T
    theta = np.concatenate([[0.0], core[:topo.n_theta]])
    z = shooting.start_from_vertices(prob.first_unknown(theta), lam_m if active > 0 else lam_a, prob.radius, verts)
    state = SolverState(core, lam_m, lam_a, prob.design.winding_mm, z, active)
    prob.readout_cache = (state, out)
    return state, iters, ""
