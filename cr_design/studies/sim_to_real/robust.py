"""The sim-to-real study's robust stage: a design for the robots as built, its simulated spread, and
its prototype re-wound on the bench.

What the calibration leaves uncertain (`uncertainty`): mu on its 95 % interval (nominal at the
estimate) and the build's stated tolerances (d_n +-0.3 mm, R +-0.2 mm, E +-10 %). The robust
design (`robust_design`) minimizes a risk of E over robots drawn from it, each re-wound within
+-`RETUNE_SPAN_MM` of the design's winding (``cr-design optimize --robust cvar:0.95 --retune``).
Its simulated spread (`simulated`) is E on `robustness` robots, each re-wound the same way;
its prototype is re-wound on the bench over the same windings, from photos
(`cr_design.studies.sim_to_real.measurement.bench_rewind`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

#: The risk measure the robust design minimizes.
RISK = "cvar:0.95"
#: Each robot (and the prototype on the bench) is re-wound within +- this of the design's winding, mm.
RETUNE_SPAN_MM = 10.0
#: The re-winding's step, mm (the robustness analysis's default).
RETUNE_STEP_MM = 0.5
#: The build's stated tolerances (+-, uniform): d_n mm, R mm, E fraction.
TOLERANCES = {"segment_mm": 0.3, "radius_mm": 0.2, "modulus_fraction": 0.1}
#: How the robust stage names its design when the friction-aware one scores better on the robust scenarios.
FALLBACK = "friction-aware (scores better)"
#: ... and when the robust optimizer was not run (``run_targets(..., robust=False)``).
NOT_RUN = "friction-aware (robust optimizer off)"
#: The robust optimizer's settings: quick mode, and the full run (a wall-time budget per target).
QUICK_GA = {"population": 4, "generations": 1, "polish_starts": 0}
FULL_GA = {"budget_s": 120.0}
#: Robots each candidate of the robust optimizer is scored on: quick mode, full run.
QUICK_SCENARIOS, FULL_SCENARIOS = 4, 32


@dataclass(frozen=True, eq=False)
class RobustOutcome:
    """The robust stage of one target."""

    design: Any
    """The robust Design at its nominal winding."""
    how: str
    """Where it came from: the robust optimizer's risk, or `FALLBACK`."""
    median: float
    """Simulated median E (%) over the robots as built, each re-wound."""
    p95: float
    """Simulated P95 of E (%)."""
    robots: int
    """Robots of the simulated statistics."""
    bench_winding_mm: float
    """The commanded winding the bench re-winding chose, mm."""
    E_meas: float
    """The prototype's E at it, from a fresh photo, %."""
    measured_mm: np.ndarray
    """Its measured points, shape (M, 2), mm."""
    photos: int
    """Photos the bench re-winding took."""

    @property
    def sim_ratio(self) -> float:
        """Measured E over the simulated median."""
        return self.E_meas / self.median if self.median > 0 else math.inf


def uncertainty(cal) -> Any:
    """What the calibration ``cal`` leaves uncertain: mu on its 95 % interval, the build's tolerances."""
    from cr_design.robustness import FrictionRange, Tolerances, Uncertainty

    mu = cal.friction_coefficient
    lo, hi = cal.ci95.get("friction_coefficient", (mu, mu))
    return Uncertainty(FrictionRange(max(0.0, lo), min(1.0, hi), mu, "sim_to_real calibration"),
                       Tolerances(**TOLERANCES))


def robust_design(pub, cal, discs, settings, out_dir: str | Path, fallback, samples: int) -> tuple[Any, str]:
    """The robust design of ``pub``'s target under the calibration ``cal`` with the build's ``discs``
    (``cr-design optimize --robust cvar:0.95 --samples N --retune 10 --calibration ... --base-design ...``):
    ``cr.optimize_robust_design`` (the GA and the polish minimize `RISK` of E over
    `QUICK_SCENARIOS` or `FULL_SCENARIOS` robots as built from `uncertainty`, each re-wound within
    +-`RETUNE_SPAN_MM`; one seed; quick: `QUICK_GA`, full: `FULL_GA`), computed once and then read
    from ``out_dir/results``.

    Returns:
        (the design at its nominal winding, how it was made). Where the optimizer's design is
        not better than ``fallback`` (the friction-aware design at its winding) on ``samples``
        fresh robots (the same for both, not the optimizer's), ``(fallback, FALLBACK)``.
    """
    import cr_design as cr
    from cr_design import io
    from cr_design.optimize.robust import RobustConfig
    from cr_design.optimize.robust_fitness import score_design
    from cr_design.optimize import study_problem

    unc = uncertainty(cal)
    mu = cal.friction_coefficient
    scenarios = QUICK_SCENARIOS if settings.quick else FULL_SCENARIOS
    key = f"sim_to_real_{pub.key}_robust_mu{mu:.4f}_n{scenarios}" + ("_quick" if settings.quick else "")
    path = Path(out_dir) / "results" / f"{key}.json"
    base = replace(fallback, discs=discs)
    if path.exists():
        design = io.load_design(path)
    else:
        ga = QUICK_GA if settings.quick else FULL_GA
        result = cr.optimize_robust_design(pub.target, unc, RISK, samples=scenarios, retune=RETUNE_SPAN_MM,
                                           study=pub.study, seed=settings.seed, fresh_samples=0, base=base,
                                           workers=settings.workers or 1, **ga)
        design = result.design
        io.save_design(path, design)
    # both on the same fresh robots (not the optimizer's): keep the better one (the GA's budget may
    # leave it behind the friction-aware design)
    problem = study_problem(pub.study, pub.target, friction_coefficient=mu, rod=base.rod, disc_template=base.discs,
                            tendon=base.tendon, radius_mm=base.discs.radius_mm)
    config = RobustConfig(unc, RISK, scenarios, RETUNE_SPAN_MM, fresh_samples=0)
    risk = [score_design(d, problem, config, samples, config.rescore_seed).risk_percent for d in (design, fallback)]
    return (design, f"robust {RISK}") if risk[0] <= risk[1] else (fallback, FALLBACK)


def retune_grid(design, w_max: float) -> np.ndarray:
    """The commanded windings of the re-winding: the design's winding +- a span in `RETUNE_STEP_MM`
    steps, the span `RETUNE_SPAN_MM` or less, so that every winding is > 0, <= w_max and short of
    the tendon length; shape (2 k + 1,), mm."""
    w, h = design.winding_mm, RETUNE_STEP_MM
    room = min(RETUNE_SPAN_MM, w - h, w_max - w, design.tendon_length_mm - w - h)
    k = max(0, int(math.floor(room / h + 1e-9)))
    return w + h * np.arange(-k, k + 1)


def simulated(design, target, points: int, unc, samples: int, grid: np.ndarray):
    """E of ``design`` on ``samples`` robots as built from ``unc``, each re-wound over ``grid``
    (`retune_grid`): the robustness analysis (`cr_design.robustness.run.robustness`, no Sobol indices)."""
    from cr_design.robustness.run import robustness

    span = 0.5 * float(grid[-1] - grid[0])
    return robustness(design, target, unc, samples, retune=span if span > 0 else None, points=points,
                      sensitivity_samples=0, step_mm=RETUNE_STEP_MM)


def measure_robust(design, how: str, prototype, target, points: int, unc, samples: int, w_max: float
                   ) -> RobustOutcome:
    """The robust stage's numbers for ``design``: simulated spread and the prototype on the bench."""
    from cr_design.studies.sim_to_real.measurement import bench_rewind

    grid = retune_grid(design, w_max)
    report = simulated(design, target, points, unc, samples, grid)
    st = report.statistics
    w, e, pts, photos = bench_rewind(prototype, grid, target, points)
    return RobustOutcome(design, how, math.inf if st.median is None else st.median,
                         math.inf if st.p95 is None else st.p95, st.robots, w, e, pts, photos)
