"""The robustness analysis of one design: scenarios -> robots as built -> E -> statistics, sensitivities.

Every solve is `cr_design.robustness.evaluation.evaluate`'s: on the batched solver where it covers
the model and the robots, else one warm-started reduced-model solve (or sweep, re-wound) per robot.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from cr_design.design import Design
from cr_design.errors import InputError
from cr_design.robustness import analysis, scenarios
from cr_design.robustness.evaluation import Outcomes, evaluate
from cr_design.robustness.report import RobustnessReport
from cr_design.robustness.uncertainty import Uncertainty

#: Default half-span of the re-winding, mm, and its step, mm.
RETUNE_SPAN_MM = 10.0
RETUNE_STEP_MM = 0.5


def default_sensitivity_samples(samples: int) -> int:
    """n_s: the largest power of 2 <= samples / 4, at least 8."""
    return max(8, 1 << max(0, (samples // 4).bit_length() - 1))


def check_settings(samples: int, sensitivity_samples: int | None, retune: float | None, step_mm: float) -> None:
    """InputError for a bad number of samples, sensitivity samples or re-winding span."""
    if isinstance(samples, bool) or not isinstance(samples, int) or samples < 2:
        raise InputError(f"samples: must be an integer >= 2, got {samples!r}")
    n = sensitivity_samples
    if n is not None and (isinstance(n, bool) or not isinstance(n, int) or n < 0 or (n and n & (n - 1))):
        raise InputError(f"sensitivity samples: must be 0 (none) or a power of 2, got {n!r}")
    if retune is not None and not (retune > 0 and np.isfinite(retune)):
        raise InputError(f"retune: the span must be a finite number > 0 mm, got {retune!r}")
    if not step_mm > 0:
        raise InputError(f"retune step: must be > 0 mm, got {step_mm!r}")


def planned_robots(design: Design, uncertainty: Uncertainty, samples: int, sensitivity_samples: int | None,
                   per_segment: bool = False) -> int:
    """How many robots an analysis solves (for a progress bar): nominal + samples + n_s (G + 2)."""
    params = scenarios.parameters(design, uncertainty)
    if not params:
        return 1 + samples
    n_s = default_sensitivity_samples(samples) if sensitivity_samples is None else sensitivity_samples
    g = len(analysis.groups(tuple(p.name for p in params), tuple(p.kind for p in params), per_segment))
    return 1 + samples + (n_s * (g + 2) if n_s else 0)


def robustness(design: Design, target: Any, uncertainty: Uncertainty, samples: int = 256,
               retune: float | None = None, seed: int = 0, *, points: int = 6, model: Any = None,
               method: str = "sobol", sensitivity_samples: int | None = None, per_segment: bool = False,
               step_mm: float = RETUNE_STEP_MM, on_robot: Callable[[int], None] | None = None,
               target_spec: str = "") -> RobustnessReport:
    """E of ``design`` on ``samples`` robots as built, its statistics and its Sobol indices.

    Args:
        design: the nominal design at its commanded winding.
        target: the [`Target`][cr_design.targets.Target] (of the design's length).
        uncertainty: what is uncertain.
        samples: N, robots of the statistics (>= 2).
        retune: None: each robot at the commanded winding; a span (mm): each robot re-wound to
            its best commanded winding within +- span (steps of ``step_mm``).
        seed: the scenarios' seed (the sensitivity sample uses seed + 1).
        points: M of E.
        model: a model object (default: the reduced model at its defaults).
        method: ``sobol`` or ``lhs`` for the N robots.
        sensitivity_samples: n_s (a power of 2; 0: no indices; None: `default_sensitivity_samples`).
        per_segment: an index per segment length instead of one for all of them.
        step_mm: the re-winding's step, mm.
        on_robot: called with the number of robots done since the last call (a progress bar).
        target_spec: the target's spec, for the report.
    """
    from cr_design.models import get_model

    check_settings(samples, sensitivity_samples, retune, step_mm)
    t0, c0 = time.perf_counter(), time.process_time()
    model = model if model is not None else get_model("reduced")
    base = scenarios.nominal(design, uncertainty)
    params = scenarios.parameters(base, uncertainty)
    grid = retune_grid(base, retune, step_mm)
    nom = score(model, target, points, [base], [(0.0, 1.0)], grid, on_robot)
    scen = scenarios.draw(base, uncertainty, samples, seed, method)
    robots = scenarios.robots(base, uncertainty, scen)
    maps = [scenarios.winding_map(params, u) for u in scen.unit]
    out = score(model, target, points, robots, maps, grid, on_robot)
    stats = analysis.statistics(out.E_percent, out.kinds)
    n_s = 0 if not params else (default_sensitivity_samples(samples) if sensitivity_samples is None
                                else sensitivity_samples)
    sens: tuple = ()
    note = "nothing is uncertain: every robot is the nominal one; indices undefined" if not params else ""
    if n_s:
        names, kinds = tuple(p.name for p in params), tuple(p.kind for p in params)
        grouping = analysis.groups(names, kinds, per_segment)
        a, b, mixed = analysis.saltelli_points(n_s, len(params), grouping, seed + 1)
        units = np.vstack([a, b, *mixed])
        res = score(model, target, points, [scenarios.as_built(base, params, u) for u in units],
                     [scenarios.winding_map(params, u) for u in units], grid, on_robot)
        e = res.E_percent
        sens, note = analysis.sensitivities(e[:n_s], e[n_s:2 * n_s], e[2 * n_s:].reshape(len(grouping), n_s),
                                            grouping, names, seed + 1)
    edge = 0 if grid is None else int(np.sum((out.best_index == 0) | (out.best_index == len(grid) - 1)))
    return RobustnessReport(
        target=target_spec, points=points, uncertainty=uncertainty, parameters=params, samples=samples, seed=seed,
        method=scen.method, retune_span_mm=retune, retune_step_mm=step_mm, commanded_winding_mm=design.winding_mm,
        nominal_E_percent=None if not nom.converged[0] else float(nom.E_percent[0]),
        nominal_winding_mm=None if not nom.converged[0] else float(nom.winding_mm[0]),
        statistics=stats, E_percent=out.E_percent, kinds=out.kinds, winding_mm=out.winding_mm,
        sensitivities=sens, sensitivity_samples=n_s, sensitivity_note=note, model=_describe(model),
        at_span_edge=edge, wall_s=time.perf_counter() - t0, cpu_s=time.process_time() - c0)


def retune_grid(design: Design, retune: float | None, step_mm: float, strict: bool = True
                ) -> NDArray[np.float64] | None:
    """The commanded windings of a re-wound robot: the design's winding +- ``retune`` in steps of
    ``step_mm``, on the side of the design's winding (a winding through zero would wind the other
    tendon); None: the commanded winding only (``retune`` None). ``strict``: an InputError where
    the span reaches past the tendon path l0, else those windings are left out."""
    if retune is None:
        return None
    k = int(np.floor(retune / step_mm + 1e-9))
    grid = design.winding_mm + step_mm * np.arange(-k, k + 1)
    if design.winding_mm != 0.0:
        grid = grid[np.sign(grid) == np.sign(design.winding_mm)]
    if not strict:
        return grid[np.abs(grid) < design.tendon_length_mm]
    for w in (grid[0], grid[-1]):
        design.check_winding(float(w), field_name="--retune (the design's winding +- the span)")
    return grid


def score(model: Any, target: Any, points: int, robots: list[Design], maps: list[tuple[float, float]],
          grid: NDArray[np.float64] | None, on_robot: Callable[[int], None] | None = None) -> Outcomes:
    """`evaluate` the robots, each re-wound over ``grid`` (commanded, mapped by its offset and scale)."""
    if grid is None:
        return evaluate(robots, target, points, model, on_robot=on_robot)
    return evaluate(robots, target, points, model, rewinding_rows(robots, maps, grid), on_robot=on_robot)


def rewinding_rows(robots: list[Design], maps: list[tuple[float, float]], grid: NDArray[np.float64]
                   ) -> list[NDArray[np.float64]]:
    """Each robot's windings for the commanded ``grid`` (offset + scale * grid, |w| below its l0), mm."""
    rows = []
    for d, (offset, scale) in zip(robots, maps):
        ws = offset + scale * grid
        rows.append(ws[np.abs(ws) < d.tendon_length_mm])
    return rows


def _describe(model: Any) -> str:
    cfg = getattr(model, "config", None)
    if cfg is None:
        return str(model.name)
    return f"{model.name} (resolution {cfg.resolution_mm:g} mm{', gravity' if cfg.gravity else ''})"
