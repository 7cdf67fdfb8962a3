"""E of many robots as built: the one place the robustness analysis solves the physics.

`evaluate` takes a list of as-built designs (and, to re-wind them, each one's windings to try)
and returns their E against one target, with each failure recorded as an outcome, never raised.
It runs on the single-design model today (the reduced model, one warm-started solve per robot,
or one warm-started ``sweep`` over a robot's windings when it is re-wound); a batched solver
(many designs in one solve, ``cr_design.models.batch``) can take its place behind the same signature without touching the statistics
([`cr_design.robustness.analysis`][cr_design.robustness.analysis]).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from cr_design.design import Design
from cr_design.errors import InputError
from cr_design.failures import failure_kind
from cr_design.metrics import target_error

#: The outcome of a robot whose E was computed.
OK = "ok"


@dataclass(frozen=True, eq=False)
class Outcomes:
    """E of N robots; a failed robot has E = NaN and its failure kind (`cr_design.failures`)."""

    E_percent: NDArray[np.float64]
    """E of each robot (its best winding when re-wound), shape (N,), %; NaN where it failed."""
    kinds: tuple[str, ...]
    """``"ok"`` or the failure kind (``"beyond reach"``, ``"slack"``, ``"solver failure"``) of each robot."""
    winding_mm: NDArray[np.float64]
    """The winding of each robot's E (the model's w, mm): its own, or its best when re-wound; NaN where it failed."""
    best_index: NDArray[np.int64]
    """Index of the best of each robot's windings (0 when not re-wound; -1 where it failed), shape (N,)."""

    @property
    def converged(self) -> NDArray[np.bool_]:
        """Which robots have an E, shape (N,)."""
        return np.isfinite(self.E_percent)


def evaluate(designs: Sequence[Design], target: Any, points: int, model: Any,
             windings_mm: Sequence[NDArray[np.float64]] | None = None,
             on_robot: Callable[[int], None] | None = None) -> Outcomes:
    """E (Eq. 6) of each design against ``target`` at M = ``points`` representative points.

    Args:
        designs: the robots, each at its own winding.
        target: the [`Target`][cr_design.targets.Target] (of the nominal rod length: every robot is
            scored against the same curve, at the target's arc lengths, as ``simulate --target``).
        points: M.
        model: a model object (``get_model``); it is reused, so its warm starts carry over.
        windings_mm: None: each robot at its own winding. Else, per robot, the windings to try
            (shape (W,), increasing, mm): E is the best over them (a re-wound robot), found with
            one ``sweep`` when the model has one.
        on_robot: called with 1 after each robot (a progress bar).

    Returns:
        The `Outcomes`, in the order of ``designs``.
    """
    if windings_mm is not None and len(windings_mm) != len(designs):
        raise InputError(f"windings_mm: expected one array per design ({len(designs)}), got {len(windings_mm)}")
    if not model.capabilities.friction and any(d.tendon.friction_coefficient > 0 for d in designs):
        raise InputError(f"--model {model.name}: this model has no friction; use --model reduced")
    n = len(designs)
    e, w = np.full(n, np.nan), np.full(n, np.nan)
    best = np.full(n, -1, dtype=np.int64)
    kinds: list[str] = []
    for i, design in enumerate(designs):
        shapes = [model.solve(design)] if windings_mm is None else _sweep(model, design, windings_mm[i])
        scores = [target_error(s, target, points) for s in shapes]
        ok = [k for k, s in enumerate(scores) if s is not None]
        if ok:
            k = min(ok, key=lambda j: scores[j].E_percent)
            e[i], w[i], best[i] = scores[k].E_percent, shapes[k].winding_mm, k
            kinds.append(OK)
        else:  # the first failure's kind (a re-wound robot: its commanded winding's, if that failed)
            kinds.append(failure_kind(shapes[len(shapes) // 2]) or "solver failure")
        if on_robot is not None:
            on_robot(1)
    return Outcomes(e, tuple(kinds), w, best)


def _sweep(model: Any, design: Design, ws: NDArray[np.float64]) -> list:
    ws = np.asarray(ws, dtype=float)
    start = design.with_winding(float(ws[0]))
    if model.capabilities.sweep:
        return model.sweep(start, ws)
    return [model.solve(design.with_winding(float(v))) for v in ws]
