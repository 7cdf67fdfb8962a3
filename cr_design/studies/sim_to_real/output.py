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
#: Goal of the robust design: its measured E at most this many times its simulated median.
ROBUST_RATIO_GOAL = 1.25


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
    robust: Any = None
    """The robust stage (`cr_design.studies.sim_to_real.robust.RobustOutcome`)."""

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

    @property
    def robust_improvement(self) -> float:
        """The robust design's measured E over the frictionless design's."""
        r = self.robust
        return r.E_meas / self.E_meas_frictionless if self.E_meas_frictionless > 0 else math.inf

    @property
    def robust_goals_met(self) -> bool:
        """Whether the robust design meets both goals (`ROBUST_RATIO_GOAL`, `IMPROVEMENT_GOAL`)."""
        return self.robust.sim_ratio <= ROBUST_RATIO_GOAL and self.robust_improvement <= IMPROVEMENT_GOAL


def study_output(rows: list[TargetRow], cal, fit, mu_true: float, loop, records, out_dir: str | Path, subset: bool,
                 wall_s: float, reoptimized_rows: bool, structural: bool = True) -> StudyOutput:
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
        structural: the prototypes had the truth's structural differences.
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
    rtab = Table("sim_to_real_robust", "Robust designs on the synthetic prototype, re-wound on the bench",
                 ("target", "design", "w (mm)", "robots", "E sim median (%)", "E sim P95 (%)", "w bench (mm)",
                  "E measured (%)", "measured / sim median", "robust / frictionless measured", "goals met"),
                 tuple((r.label, r.robust.how, r.robust.design.winding_mm, r.robust.robots, r.robust.median,
                        r.robust.p95, r.robust.bench_winding_mm, r.robust.E_meas, r.robust.sim_ratio,
                        r.robust_improvement, r.robust_goals_met) for r in rows),
                 ("s", "s", ".4g", "d", ".2f", ".2f", ".4g", ".2f", ".2f", ".2f", "s"),
                 note=f"Goals: measured <= {ROBUST_RATIO_GOAL:g} x the simulated median and <= {IMPROVEMENT_GOAL:g} x "
                      "the frictionless design's measured E. Simulated: robots as built (mu on the calibration's "
                      "95 % interval, d_n +-0.3 mm, R +-0.2 mm, E +-10 %), each re-wound to its best winding "
                      "within the span; measured: the prototype photographed at each winding of the same span "
                      "(wound up), the best one photographed afresh.")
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
    from cr_design.hardware.synthetic_prototype import STRUCTURAL

    met = sum(1 for r in rows if r.goals_met)
    robust_met = sum(1 for r in rows if r.robust_goals_met)
    truth = ("Structural differences of the truth on (hidden, drawn per prototype): friction per guide hole "
             f"+-{100 * STRUCTURAL['guide_friction_spread']:g} % around mu_true, an elastic tendon of "
             f"{STRUCTURAL['tendon_stiffness_N_mm']:g} N/mm +-{100 * STRUCTURAL['tendon_stiffness_tolerance']:g} %, "
             f"disc clearance on the rod up to {STRUCTURAL['disc_clearance_mm']:g} mm."
             if structural else "Structural differences of the truth off.")
    notes = (f"Hidden mu_true = {mu_true:.4f}; fitted mu = {mu:.4f} (95 % interval {lo:.4f}..{hi:.4f}); "
             f"RMS point residual {fit.rms_before_mm:.2f} mm frictionless, {fit.rms_after_mm:.2f} mm calibrated. "
             f"The interval covers: {cal.fit.get('ci95_covers', 'the residual variance')}; it "
             + ("contains" if lo <= mu_true <= hi else "misses") + " mu_true.",
             truth,
             f"{met} of {len(rows)} targets meet both goals (friction-aware); {robust_met} of {len(rows)} (robust)."
             + (f" Only {', '.join(r.label for r in rows)} (the quick run)." if subset else ""))
    data = {"mu_true": mu_true, "mu_fitted": mu, "mu_ci95": [lo, hi], "mu_goal_met": mu_ok, "targets_meeting_goals": met,
            "targets_meeting_robust_goals": robust_met, "structural": structural,
            "targets": {r.label: {"E_sim_frictionless": r.E_sim_frictionless, "E_meas_frictionless": r.E_meas_frictionless,
                                  "E_sim_aware": r.E_sim_aware, "E_meas_aware": r.E_meas_aware,
                                  "w_aware_mm": r.aware.winding_mm, "approach_mm": r.approach_mm,
                                  "robust_design": r.robust.how, "w_robust_mm": r.robust.design.winding_mm,
                                  "E_sim_robust_median": r.robust.median, "E_sim_robust_p95": r.robust.p95,
                                  "w_robust_bench_mm": r.robust.bench_winding_mm, "E_meas_robust": r.robust.E_meas}
                        for r in rows}}
    return StudyOutput("sim_to_real", "Sim-to-real: calibration, friction-aware and robust designs on a synthetic prototype",
                       (table, rtab, ctab), figs, notes, wall_s, data)
