"""E of many robots as built: the one place the robustness analysis solves the physics.

`evaluate` takes a list of as-built designs (and, to re-wind them, each one's windings to try)
and returns their E against one target, with each failure recorded as an outcome, never raised.
Where the batched solver covers the model and the robots (`cr_design.models.batch`: the reduced
model without gravity, with its antagonist, an inextensible or a spring tendon and any per-guide
friction factors,
[`cr_design.models.batch.solver.applies`][cr_design.models.batch.solver.applies]; robots of
one topology class whose discs ``cr_design.models.batch.chain.prepare`` accepts, each with its
own friction coefficient, and optionally its own spring tendon k and per-guide friction
factors), the robots are solved together: one call of
[`cr_design.models.batch.solver.sweep`][cr_design.models.batch.solver.sweep] (frictionless) or
``cr_design.models.batch.friction.sweep_slip``
(capstan friction, the ``wind`` slip branch, as the single-design model's solve and increasing
sweep) per topology class, each robot wound from straight through its windings. Everything else
(gravity, another model, a winding row the batch cannot take) runs on the single-design model,
one warm-started solve (or ``sweep`` over its windings) per robot. Both give the same E to rounding
(tests/test_robustness_batched.py).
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
#: Robots solved together in one batched call at most (bounds the memory of the station positions).
BATCH_CHUNK = 128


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
             on_robot: Callable[[int], None] | None = None, batched: bool = True,
             tendon_stiffness_N_mm: Sequence[float] | None = None,
             guide_factors: Sequence[Sequence[float]] | None = None) -> Outcomes:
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
        on_robot: called with the number of robots done since the last call (a progress bar).
        batched: solve on the batched solver where it covers the robots (module docstring);
            False: every robot on the single-design model.
        tendon_stiffness_N_mm: each robot's own spring tendon k, N/mm (the model's
            ``tendon="spring"``; default its ``tendon_stiffness_N_mm``).
        guide_factors: each robot's own per-guide friction factors (one per guide point of its
            tendon; default the model's ``guide_friction_factors``).

    Returns:
        The `Outcomes`, in the order of ``designs``.
    """
    if windings_mm is not None and len(windings_mm) != len(designs):
        raise InputError(f"windings_mm: expected one array per design ({len(designs)}), got {len(windings_mm)}")
    for name, per in (("tendon_stiffness_N_mm", tendon_stiffness_N_mm), ("guide_factors", guide_factors)):
        if per is not None and len(per) != len(designs):
            raise InputError(f"{name}: expected one per design ({len(designs)}), got {len(per)}")
    cfg = getattr(model, "config", None)
    if tendon_stiffness_N_mm is not None and getattr(cfg, "tendon", None) != "spring":
        raise InputError("tendon_stiffness_N_mm: per-robot stiffnesses need the reduced model's spring tendon "
                         "(tendon='spring')")
    if guide_factors is not None and not hasattr(cfg, "guide_friction_factors"):
        raise InputError(f"guide_factors: per-robot friction factors need the reduced model, not {model.name}")
    own = _Own(tendon_stiffness_N_mm, guide_factors)
    if not model.capabilities.friction and any(d.tendon.friction_coefficient > 0 for d in designs):
        raise InputError(f"--model {model.name}: this model has no friction; use --model reduced")
    n = len(designs)
    rows = [np.array([d.winding_mm]) if windings_mm is None else np.asarray(windings_mm[i], dtype=float)
            for i, d in enumerate(designs)]
    e, w = np.full(n, np.nan), np.full(n, np.nan)
    best = np.full(n, -1, dtype=np.int64)
    kinds: list[str] = ["solver failure"] * n
    single = list(range(n))
    config = _batch_config(model) if batched else None
    if config is not None:
        single = _evaluate_batched(designs, rows, target, points, config, e, w, best, kinds, on_robot, own)
    for i in single:
        design = designs[i]
        m = own.model(model, i)
        shapes = [m.solve(design)] if windings_mm is None else _sweep(m, design, rows[i])
        scores = [target_error(s, target, points) for s in shapes]
        ok = [k for k, s in enumerate(scores) if s is not None]
        if ok:
            k = min(ok, key=lambda j: scores[j].E_percent)
            e[i], w[i], best[i] = scores[k].E_percent, shapes[k].winding_mm, k
            kinds[i] = OK
        else:  # the first failure's kind (a re-wound robot: its commanded winding's, if that failed)
            kinds[i] = failure_kind(shapes[len(shapes) // 2]) or "solver failure"
        if on_robot is not None:
            on_robot(1)
    return Outcomes(e, tuple(kinds), w, best)


@dataclass(frozen=True)
class _Own:
    """Each robot's own tendon stiffness and per-guide friction factors (None: the model's)."""

    stiffness: Sequence[float] | None
    factors: Sequence[Sequence[float]] | None

    def model(self, model: Any, i: int) -> Any:
        """The model of robot i: ``model``, or a reduced model of its own k and factors."""
        if self.stiffness is None and self.factors is None:
            return model
        from dataclasses import replace

        from cr_design.models import ReducedModel

        cfg = model.config
        if self.stiffness is not None:
            cfg = replace(cfg, tendon_stiffness_N_mm=float(self.stiffness[i]))
        if self.factors is not None:
            cfg = replace(cfg, guide_friction_factors=tuple(float(f) for f in self.factors[i]))
        return ReducedModel(cfg)

    def batch(self, part: list[int]) -> dict:
        """The batched sweeps' per-design arguments of the robots ``part``."""
        out: dict = {}
        if self.stiffness is not None:
            out["tendon_stiffness_N_mm"] = np.array([self.stiffness[i] for i in part], dtype=float)
        if self.factors is not None:
            out["guide_factors"] = np.array([self.factors[i] for i in part], dtype=float)
        return out


def _sweep(model: Any, design: Design, ws: NDArray[np.float64]) -> list:
    ws = np.asarray(ws, dtype=float)
    start = design.with_winding(float(ws[0]))
    if model.capabilities.sweep:
        return model.sweep(start, ws)
    return [model.solve(design.with_winding(float(v))) for v in ws]


def _batch_config(model: Any) -> Any:
    """The model's `ReducedConfig` where the batched solver covers it, else None."""
    from cr_design.models.batch import solver
    from cr_design.models.reduced.config import ReducedConfig

    cfg = getattr(model, "config", None)
    if getattr(model, "name", None) != "reduced" or not isinstance(cfg, ReducedConfig) or not solver.applies(cfg):
        return None
    return cfg


def _evaluate_batched(designs: Sequence[Design], rows: list[NDArray[np.float64]], target: Any, points: int,
                      config: Any, e: NDArray[np.float64], w: NDArray[np.float64], best: NDArray[np.int64],
                      kinds: list[str], on_robot: Callable[[int], None] | None, own: _Own) -> list[int]:
    """Fill in the robots the batched solver covers, grouped by topology class and row length;
    return the indices of the others (for the single-design model)."""
    from cr_design.models.batch.chain import topology_class
    from cr_design.models.batch.solver import prepare_for

    s, t_xy = target.representative_points(points)
    groups: dict[tuple, list[int]] = {}
    rest = []
    for i, (d, ws) in enumerate(zip(designs, rows)):
        if ws.size == 0 or not np.all(ws > 0) or np.any(np.diff(ws) <= 0) or np.any(ws >= d.tendon_length_mm):
            rest.append(i)  # a row the batch does not take (through zero, not increasing): single-design
            continue
        key = (topology_class(d, config.resolution_mm, config.axial), ws.size, d.tendon.friction_coefficient > 0)
        groups.setdefault(key, []).append(i)
    for (_, _, friction), idx in groups.items():
        for c in range(0, len(idx), BATCH_CHUNK):
            part = idx[c:c + BATCH_CHUNK]
            ds = [designs[i] for i in part]
            try:  # the batch's own refusal (rigid discs today) is the one predicate of what it covers
                chain = prepare_for(ds, config, friction=friction)
            except InputError:
                rest.extend(part)
                continue
            _score_batch(ds, np.stack([rows[i] for i in part]), chain, friction, config, s, t_xy, target.length_mm,
                         part, e, w, best, kinds, own.batch(part))
            if on_robot is not None:
                on_robot(len(part))
    return sorted(rest)


def _score_batch(ds: list[Design], ws: NDArray[np.float64], chain: Any, friction: bool, config: Any,
                 s: NDArray[np.float64], t_xy: NDArray[np.float64], length_mm: float, part: list[int],
                 e: NDArray[np.float64], w: NDArray[np.float64], best: NDArray[np.int64], kinds: list[str],
                 own: dict) -> None:
    """E of one batch of robots (B, rows ws of shape (B, W)) into the outputs at ``part``; ``own``: the
    robots' own k and factors (`_Own.batch`)."""
    from cr_design.failures import classify
    from cr_design.models.batch.friction import sweep_slip
    from cr_design.models.batch.newton import PAST
    from cr_design.models.batch.solver import sweep

    # every station, so that each robot is sampled at the target's arc lengths on its own stations,
    # clamped to its own length as Shape.point_at does (a robot as built may be shorter than L)
    if friction:
        res = sweep_slip(ds, ws, [0.0], "wind", config, keep_xy=True, chain=chain, **own)
    else:
        res = sweep(ds, ws, [0.0], config, keep_xy=True, chain=chain,
                    tendon_stiffness_N_mm=own.get("tendon_stiffness_N_mm"))
    m = len(s)
    for b, i in enumerate(part):
        st = chain.s_mm[:, b]
        ok = res.converged[b]
        if not ok.any():
            mid = ws.shape[1] // 2
            code = int(res.status[b, mid])
            kinds[i] = "beyond reach" if code == PAST else classify(res.message(b, mid))
            continue
        # np.interp on the robot's stations, for all its windings at once: clamped past its ends
        sc = np.clip(s, st[0], st[-1])
        j = np.clip(np.searchsorted(st, sc, side="right") - 1, 0, len(st) - 2)
        f = ((sc - st[j]) / (st[j + 1] - st[j]))[None, :, None]
        xy = res.xy_mm[b]  # (W, K + 1, 2)
        p = xy[:, j] * (1.0 - f) + xy[:, j + 1] * f  # (W, M, 2)
        z = np.sum((p - t_xy[None]) ** 2, axis=(1, 2))
        z = np.where(ok & np.isfinite(z), z, np.inf)
        k = int(np.argmin(z))
        e[i] = 100.0 * np.sqrt(z[k] / (m * length_mm**2))
        w[i], best[i], kinds[i] = ws[b, k], k, OK
