"""The Shape of a reduced-model state: the read-out in mm and N, the message and the diagnostics."""

from __future__ import annotations

import time
from dataclasses import replace
from typing import Any

import numpy as np

from cr_design.models.reduced.compiled import Readout
from cr_design.failures import failure_message
from cr_design.models.reduced.problem import Prepared, SolverState
from cr_design.models.reduced.solvers import x_full
from cr_design.shape import Shape, WarmStart

#: The model's name in every Shape it returns.
NAME = "reduced"


def shape_of(prob: Prepared, state: SolverState, iters: int, ok: bool, message: str, ms: float, method: str,
             build_ms: float, resolution_mm: float, explain: bool = True, extra: dict[str, Any] | None = None
             ) -> Shape:
    """The Shape of ``state`` (converged if ``ok``); ``explain`` adds the pinch to a failure's message.

    Args:
        prob: the design at its winding. state: the solution (or, failed, the start).
        iters: solver iterations. message: ``"ok"`` or the reason. ms, build_ms: solve and build times.
        method: which solver answered. resolution_mm: the configured station spacing.
        extra: further ``info`` entries.
    """
    lam_m, lam_a = (max(state.lam_main, 0.0), max(state.lam_ant, 0.0)) if ok else (0.0, 0.0)
    cached = prob.readout_cache
    if ok and cached is not None and cached[0] is state:
        out: Readout = cached[1]
    else:
        out = prob.comp.read(x_full(prob, state.core, lam_m, lam_a), prob.p_dm)
    L = prob.L
    X, Y, TH = out.X * L, out.Y * L, out.theta
    reach_hint = False
    if explain and not ok and state.winding_mm != 0.0:  # the start (last good or extrapolated state) explains it
        pieces = np.linalg.norm(np.diff((out.v_main if state.active > 0 else out.v_ant).T, axis=0), axis=1) * L
        i = int(np.argmin(pieces))
        if pieces[i] < 0.05 * prob.design.discs.radius_mm:
            reach_hint = True
            message += (f" (the tendon's piece {i + 1} shrinks to {pieces[i]:.2f} mm: two guide holes meet,"
                        " past the model's reach)")
    if not ok:
        message = failure_message(message, reach_hint)
    g = prob.grid
    di = g.disc_index
    strain = out.strain if prob.topology.axial else np.zeros(0)
    info: dict[str, Any] = {
        "theta_rad": TH.tolist(),
        "axial_strain": strain.tolist(),
        "l0_mm": prob.l0,
        "tendon_path_mm": out.l_main * L,
        "antagonist_path_mm": out.l_ant * L,
        "target_path_mm": prob.targets[0] * L,
        "stations": int(g.n_intervals + 1),
        "resolution_mm": resolution_mm,
        "solver": method,
        "build_ms": build_ms,
        **(extra or {}),
    }
    return Shape(
        model=NAME, design=prob.design, converged=bool(ok), message=message,
        s_mm=g.s_mm, x_mm=X, y_mm=Y,
        disc_xy_mm=np.column_stack([X[di], Y[di]]), disc_angle_rad=TH[di],
        tendon_xy_mm=out.v_main.T * L, tension_N=lam_m * prob.force_scale,
        antagonist_tension_N=lam_a * prob.force_scale,
        antagonist_xy_mm=out.v_ant.T * L if prob.topology.antagonist else None,
        iterations=int(iters), solve_ms=float(ms), info=info, warm_start=WarmStart(TH, strain),
    )


def beyond_reach(prob: Prepared, start: SolverState | None, reach: tuple[float, float, float, int], ms: float,
                 resolution_mm: float) -> Shape:
    """The failed Shape of a winding past the design's reach; ``ms`` spent on it so far.

    ``reach`` is (sign of w, w of the failed step, w at the reach, index of the vanishing piece).
    """
    t0 = time.perf_counter()
    w_reach, piece = reach[2], reach[3]
    min_path = prob.l0 - abs(w_reach)
    which = "the tendon path cannot shorten past l0 - w" if reach[0] > 0 else \
        "the antagonist's path cannot shorten past l0 + w"
    message = (f"beyond the reach of this design: {which} = {min_path:.2f} mm (tendon piece {piece + 1}"
               f" shrinks to zero, two guide holes meet, at w = {w_reach:.2f} mm)")
    state = start if start is not None else SolverState.straight(prob)
    shape = shape_of(prob, state, 0, False, message, 0.0, "reach", 0.0, resolution_mm, explain=False,
                     extra={"reach_winding_mm": w_reach, "min_path_mm": min_path})
    return replace(shape, solve_ms=ms + (time.perf_counter() - t0) * 1e3)
