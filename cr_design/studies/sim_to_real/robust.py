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
from dataclasses import dataclass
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
#: How the robust stage got its design when the robust optimizer is not available.
FALLBACK = "friction-aware design (no robust optimizer)"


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
    """The robust design of ``pub``'s target under the calibration ``cal`` with the build's ``discs``.

    Until the robust optimizer exists (``optimize --robust``), this stage keeps ``fallback`` (the
    friction-aware design at its winding) and says so: ``(design, FALLBACK)``.
    """
    del pub, cal, discs, settings, out_dir, samples
    return fallback, FALLBACK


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
