"""What the sim-to-real study reports: one row per target, the two tables, the two figures, the
notes and the summary numbers, judged against the study's goals."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from cr_design.studies.common import StudyOutput, Table, write_figure
from cr_design.studies.sim_to_real.measurement import CALIBRATION_FRACTIONS

#: Goals of the friction-aware design loop: |mu fitted - mu_true| at most this.
MU_TOLERANCE = 0.02
#: ... each friction-aware design's measured E at most this many times its simulated E.
SIM_RATIO_GOAL = 1.5
#: ... and at most this fraction of the frictionless design's measured E.
IMPROVEMENT_GOAL = 0.5


@dataclass(frozen=True, eq=False)
class TargetRow:
    """One target: the frictionless design and the friction-aware one, simulated and measured."""

    label: str
    target: str
    points: int
    frictionless: Any
    """The frictionless Design."""
    aware: Any
    """The friction-aware Design (calibrated mu, rigid discs, re-wound)."""
    approach_mm: float | None
    """How the friction-aware design reaches its winding: None winds up from the straight rod;
    a value winds up to it first, then releases to the winding."""
    E_sim_frictionless: float
    E_meas_frictionless: float
    E_sim_aware: float
    E_meas_aware: float
    measured_frictionless_mm: np.ndarray
    measured_aware_mm: np.ndarray
    sim_aware_curve_mm: np.ndarray
    sim_frictionless_curve_mm: np.ndarray

    @property
    def sim_ratio(self) -> float:
        """The friction-aware design's measured E over its simulated E."""
        return self.E_meas_aware / self.E_sim_aware if self.E_sim_aware > 0 else math.inf

    @property
    def improvement(self) -> float:
        """The friction-aware design's measured E over the frictionless design's."""
        return self.E_meas_aware / self.E_meas_frictionless if self.E_meas_frictionless > 0 else math.inf

    @property
    def goals_met(self) -> bool:
        """Whether both per-target goals hold (`SIM_RATIO_GOAL`, `IMPROVEMENT_GOAL`)."""
        return self.sim_ratio <= SIM_RATIO_GOAL and self.improvement <= IMPROVEMENT_GOAL


def study_output(rows: list[TargetRow], cal, fit, mu_true: float, loop, records, out_dir: str | Path, subset: bool,
                 wall_s: float, reoptimized_rows: bool) -> StudyOutput:
    """The study's output; writes its two figures under ``out_dir``.

    Args:
        rows: one per target.
        cal, fit: the calibration and its FitResult; ``records``: the calibration's photos.
        mu_true: the prototypes' hidden friction coefficient.
        loop: the calibration design's hysteresis loop
            (`hysteresis`).
        subset: only some of the nine targets ran (the quick run).
        wall_s: the study's wall time, s.
        reoptimized_rows: the friction-aware designs are GA re-optimizations (else re-wound robots).
    """
    from cr_design.plotting.sim_to_real import plot_hysteresis, plot_overlays

    mu, (lo, hi) = cal.friction_coefficient, cal.ci95["friction_coefficient"]
    mu_ok = abs(mu - mu_true) <= MU_TOLERANCE
    table = Table("sim_to_real", "Frictionless vs friction-aware designs on the synthetic prototype",
                  ("target", "M", "w frictionless (mm)", "E sim frictionless (%)", "E measured frictionless (%)",
                   "w friction-aware (mm)", "reached by", "E sim friction-aware (%)", "E measured friction-aware (%)",
                   "measured / sim", "aware / frictionless measured", "goals met"),
                  tuple((r.label, r.points, r.frictionless.winding_mm, r.E_sim_frictionless, r.E_meas_frictionless,
                         r.aware.winding_mm, "winding up" if r.approach_mm is None else f"release from {r.approach_mm:g}",
                         r.E_sim_aware, r.E_meas_aware, r.sim_ratio, r.improvement, r.goals_met) for r in rows),
                  ("s", "d", ".4g", ".2f", ".2f", ".4g", "s", ".2f", ".2f", ".2f", ".2f", "s"),
                  note=f"Goals: measured <= {SIM_RATIO_GOAL:g} x simulated and <= {IMPROVEMENT_GOAL:g} x the frictionless "
                       "design's measured E (inf: the prototype cannot reach the design's winding). Friction-aware: "
                       + ("re-optimized by the GA under the calibrated mu." if reoptimized_rows else
                          "the same robot re-wound under the calibrated model."))
    ctab = Table("sim_to_real_calibration", "Calibration from five photos of the circle design",
                 ("mu true (hidden)", "mu fitted", "95 % interval low", "95 % interval high", "|error|",
                  "RMS before (mm)", "RMS after (mm)", "photos", "points"),
                 ((mu_true, mu, lo, hi, abs(mu - mu_true), fit.rms_before_mm, fit.rms_after_mm, len(records),
                   cal.fit["points"]),), (".4f", ".4f", ".4f", ".4f", ".4f", ".3f", ".3f", "d", "d"),
                 note=f"Goal |error| <= {MU_TOLERANCE:g}: {'met' if mu_ok else 'NOT met'}. Photos at "
                      f"{', '.join(f'{f:g}' for f in CALIBRATION_FRACTIONS)} of the design's winding (wind, then release).")
    figs = (write_figure(plot_overlays(rows), out_dir, "sim_to_real_overlays",
                         "Synthetic prototype: target (dashed), simulated frictionless (grey) and calibrated friction-aware "
                         "(blue) shapes, measured points of the frictionless (x) and friction-aware (o) designs."),
            write_figure(plot_hysteresis(loop, mu_true, cal.friction_coefficient), out_dir, "sim_to_real_hysteresis",
                         "Hysteresis of the calibration design: tip angle over a wind-release cycle, prototype and "
                         "calibrated model; the frictionless model for comparison."))
    met = sum(1 for r in rows if r.goals_met)
    notes = (f"Hidden mu_true = {mu_true:.4f}; fitted mu = {mu:.4f} (95 % interval {lo:.4f}..{hi:.4f}); "
             f"RMS point residual {fit.rms_before_mm:.2f} mm frictionless, {fit.rms_after_mm:.2f} mm calibrated. "
             f"The interval covers: {cal.fit.get('ci95_covers', 'the residual variance')}; it "
             + ("contains" if lo <= mu_true <= hi else "misses") + " mu_true.",
             f"{met} of {len(rows)} targets meet both goals."
             + (f" Only {', '.join(r.label for r in rows)} (the quick run)." if subset else ""))
    data = {"mu_true": mu_true, "mu_fitted": mu, "mu_ci95": [lo, hi], "mu_goal_met": mu_ok, "targets_meeting_goals": met,
            "targets": {r.label: {"E_sim_frictionless": r.E_sim_frictionless, "E_meas_frictionless": r.E_meas_frictionless,
                                  "E_sim_aware": r.E_sim_aware, "E_meas_aware": r.E_meas_aware,
                                  "w_aware_mm": r.aware.winding_mm, "approach_mm": r.approach_mm} for r in rows}}
    return StudyOutput("sim_to_real", "Sim-to-real: calibration and friction-aware designs on a synthetic prototype",
                       (table, ctab), figs, notes, wall_s, data)
