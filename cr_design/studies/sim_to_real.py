"""Sim-to-real: the nine targets on a synthetic prototype that is not our model (beyond the paper).

The prototype (:mod:`cr_design.truth`) has a hidden tendon friction mu_true (one for all robots:
the same tendon and discs), rigid discs, build tolerances (d_n +- 0.3 mm, R +- 0.2 mm, E +- 10 %)
and camera noise; it is measured only through rendered photos and marker detection, as a real
one would be. The study:

1. measures our frictionless designs (the Table 2-4 optimizations) on their prototypes: E against
   the target from one photo each, wound up from the straight rod;
2. calibrates mu from five photos of one calibration design (the circle; M = 9; windings 0.5, 0.8,
   1.0, 0.8, 0.5 of its own, so both directions and a reversal), with ``cr-design calibrate``'s fit
   (:mod:`cr_design.calibration.fit`; the build's rigid discs and its stated tolerances are known
   facts the fit uses, the interval includes the tolerances; the records replayed in order);
3. re-designs every target with the calibrated model (rigid discs): the robot already built is
   re-wound, and where a re-optimization is run (``reoptimize``: d_n, j and w anew by the GA under
   the calibrated mu, the build's discs, one seed) its design replaces the built one if it
   simulates better (it is then built as a new prototype with its own tolerances). The winding
   and the way to reach it are chosen on the study's grid (:func:`rewind`): wound up from the
   straight rod (the wind branch), or wound past it and released to it (the tendon sticks, then
   slides back: the release branch pulls the tip harder than the base, which the targets that
   curl toward the tip need), scored by the worst E over the calibrated mu and the ends of its
   95 % interval (a path that fails at one of them, e.g. past the reach, is out);
4. measures the friction-aware designs on their prototypes, reached the same way.

Goals of the friction-aware design loop: mu within +-0.02 of mu_true; each friction-aware design measures within 1.5 x
its simulated E and at most half of the frictionless design's measured E. Quick mode runs the
circle only, with coarser sweeps (the winding grid around its own winding in 2 mm steps, the
calibration's and the hysteresis loop's replay in 4 mm steps).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from cr_design import io
from cr_design.studies._common import StudyOutput, Table, save_figure, write_output
from cr_design.studies.paper_data import STUDY_W_MAX_MM, published
from cr_design.studies.presets import Settings
from cr_design.studies.records import best_run, optimized, optimized_runs

#: Fractions of the calibration design's winding at which its five photos are taken (up, then down).
CALIBRATION_FRACTIONS = (0.5, 0.8, 1.0, 0.8, 0.5)
#: The design whose prototype is photographed for the calibration.
CALIBRATION_DESIGN = "table2_circle"
#: Points per calibration photo.
CALIBRATION_POINTS = 9
#: Range of the hidden mu_true.
MU_RANGE = (0.1, 0.3)
#: Tops of the release approaches tried by :func:`rewind`.
APPROACH_TOPS = 3
#: Goals of the issue.
MU_TOLERANCE = 0.02
SIM_RATIO_GOAL = 1.5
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
        return self.E_meas_aware / self.E_sim_aware if self.E_sim_aware > 0 else math.inf

    @property
    def improvement(self) -> float:
        return self.E_meas_aware / self.E_meas_frictionless if self.E_meas_frictionless > 0 else math.inf


def measure(prototype, points: int) -> np.ndarray:
    """The prototype's representative points from one photo: rendered, markers detected, clamp frame, mm."""
    from cr_design.measure.photo import detect_markers
    from cr_design.measure.points import to_clamp_frame

    photo = prototype.photograph(points)
    pix = detect_markers(photo.rgb, expected_points=points, scale_mm=photo.scale_mm)
    pts, _ = to_clamp_frame(pix, prototype.nominal.length_mm)
    return pts


def measured_E(prototype, winding_mm: float, target, points: int, via_mm: float | None = None
               ) -> tuple[float, np.ndarray]:
    """E (%) of the prototype wound up from the straight rod to ``winding_mm`` (first to ``via_mm``
    and released from there, when given), from one photo; (inf, no points) where the prototype
    cannot get there (a frictionless design wound past what the built robot, with its friction and
    rigid discs, can reach)."""
    from cr_design.metrics import representative_arclengths, shape_error

    prototype.move_to(0.0)
    path = [winding_mm] if via_mm is None else [via_mm, winding_mm]
    if not all(shape.converged for shape in prototype.follow(path)):  # one replay of the path
        return math.inf, np.empty((0, 2))
    pts = measure(prototype, points)
    L = prototype.nominal.length_mm
    return shape_error(pts, target.points(representative_arclengths(L, points)), L).E_percent, pts


def calibrate(prototype, design, winding_fractions=CALIBRATION_FRACTIONS, replay_step_mm: float = 2.0):
    """Fit mu to photos of ``prototype`` at the given fractions of ``design``'s winding.

    Returns:
        (FitResult, the measurement records).
    """
    from cr_design.calibration.fit import FitSettings, fit_calibration, observations_from_records
    from cr_design.measure.score import score

    prototype.move_to(0.0)
    records = []
    for f in winding_fractions:
        w = f * design.winding_mm
        prototype.move_to(w)
        rec = score(design.with_winding(w), measure(prototype, CALIBRATION_POINTS)).to_record()
        records.append({**rec, "direction": prototype.direction})
    # the build's rigid discs and its stated tolerances are known facts; mu_true and the drawn errors are not
    st = prototype.settings
    settings = FitSettings(("friction_coefficient",), rigid_discs=st.rigid_discs, replay_step_mm=replay_step_mm,
                           segment_tolerance_mm=st.segment_tolerance_mm, radius_tolerance_mm=st.radius_tolerance_mm)
    return fit_calibration(observations_from_records(records), settings), records


def rewind(design, target, points: int, windings_mm: np.ndarray, tops: int = APPROACH_TOPS,
           mus: tuple[float, ...] = ()):
    """The winding of ``design`` (calibrated) and the way to reach it with the smallest simulated E.

    Candidates: every winding of the grid wound up from the straight rod (the wind branch), and
    every grid winding below a top reached by winding up to the top and releasing (the tendon
    sticks after the reversal, then slides back: the release branch, which pulls the tip harder
    than the base). ``tops`` tops: the largest converged grid winding and evenly spaced ones
    between the wind branch's best winding and it. The calibrated model follows each path. With
    ``mus`` (e.g. the ends of the calibration's interval) every candidate is also simulated at
    those friction coefficients and scored by its worst E (a path that fails at one of them, e.g.
    past the design's reach, is out): a choice robust to what the calibration does not know.

    Returns:
        (design at that winding, its E % at the design's mu, its Shape, the top or None for the wind branch).
    """
    ws = np.asarray([w for w in windings_mm if abs(w) < design.tendon_length_mm])
    nominal, k_tops = _candidates(design, target, points, ws, tops, None)
    if not nominal:
        raise RuntimeError(f"sim_to_real: no winding of {ws[0]:g}..{ws[-1]:g} mm converged")
    worst = {key: c[0] for key, c in nominal.items()}
    for mu in mus:
        other, _ = _candidates(replace(design, tendon=replace(design.tendon, friction_coefficient=mu)), target,
                               points, ws, tops, k_tops)
        worst = {key: max(e, other[key][0]) if key in other else math.inf for key, e in worst.items()}
    key = min(worst, key=lambda k: (worst[k], nominal[k][0]))
    e, shape = nominal[key]
    return design.with_winding(key[0]), float(e), shape, key[1]


def _candidates(design, target, points: int, ws: np.ndarray, tops: int, k_tops: list[int] | None):
    """{(w, top or None): (E %, Shape)} of :func:`rewind`'s candidates, and the grid indices of the tops
    (``k_tops``: use these instead of choosing them)."""
    from cr_design.metrics import target_error
    from cr_design.models import get_model

    model = get_model("reduced")
    start = design.with_winding(0.0)
    shapes = model.sweep(start, ws, direction="wind")
    ok = [k for k, s in enumerate(shapes) if s.converged]
    out = {(float(ws[k]), None): (target_error(shapes[k], target, points).E_percent, shapes[k]) for k in ok}
    if k_tops is None:
        if not ok:
            return out, []
        best = min(out, key=lambda k: out[k][0])[0]
        first = int(np.searchsorted(ws, best))
        k_tops = sorted({int(round(v)) for v in np.linspace(first, ok[-1], tops + 1)[1:]})
    for k_top in k_tops:
        if k_top not in ok:
            continue
        path = np.concatenate([ws[:k_top + 1], ws[:k_top][::-1]])
        down = model.sweep(start, path, direction="wind")[k_top + 1:]
        for w, sh in zip(path[k_top + 1:], down):
            if sh.converged:
                out[(float(w), float(ws[k_top]))] = (target_error(sh, target, points).E_percent, sh)
    return out, k_tops


def _grid(design, study: str, quick: bool) -> np.ndarray:
    w_max = STUDY_W_MAX_MM[study]
    if quick:  # a smoke run: 2 mm steps around the design's own winding
        return np.arange(max(1.0, round(0.4 * design.winding_mm)), min(w_max, 1.6 * design.winding_mm) + 1e-9, 2.0)
    return np.arange(1.0, w_max + 1e-9, 1.0)


def hysteresis(prototype, model_design, w_max: float, step_mm: float) -> dict[str, np.ndarray]:
    """Tip angle (deg) of the prototype and of the calibrated model over 0 -> w_max -> 0."""
    from cr_design.models import get_model

    up = np.arange(0.0, w_max + 1e-9, step_mm)
    path = np.concatenate([up, up[::-1][1:]])
    prototype.move_to(0.0)
    truth = [math.degrees(sh.disc_angle_rad[-1]) for sh in prototype.follow([float(w) for w in path])]
    model = get_model("reduced").sweep(model_design.with_winding(0.0), path, direction="wind")
    nominal = get_model("reduced").sweep(replace(model_design, tendon=replace(model_design.tendon, friction_coefficient=0.0),
                                                 discs=replace(model_design.discs, rigid=False)).with_winding(0.0), up)
    return {"w_mm": path, "prototype_deg": np.array(truth),
            "model_deg": np.array([math.degrees(s.disc_angle_rad[-1]) if s.converged else math.nan for s in model]),
            "w_up_mm": up, "frictionless_deg": np.array([math.degrees(s.disc_angle_rad[-1]) if s.converged else math.nan
                                                         for s in nominal])}


def run(out_dir: str | Path, quick: bool = False, workers: int | None = None, setup=None) -> StudyOutput:
    """The sim-to-real study (module docstring); quick: the circle only, coarser sweeps. ``setup`` is not
    used: this study runs on its emulated prototype's own truth model."""
    return run_targets(out_dir, quick, workers, keys=(CALIBRATION_DESIGN,) if quick else None)


def reoptimized(pub, mu: float, discs, settings: Settings, out_dir: str | Path):
    """A new design for ``pub``'s target optimized by the GA under friction ``mu`` (wind branch), one seed,
    with the build's ``discs`` (thickness, rigidity: known build facts)."""
    key = f"sim_to_real_{pub.key}_mu{mu:.4f}" + (f"_rigid{discs.thickness_mm:g}" if discs.rigid else "")
    run = optimized(key, pub.target, pub.study, settings, out_dir, friction_coefficient=round(mu, 4),
                    disc_template=discs)
    return run.design


def run_targets(out_dir: str | Path, quick: bool = False, workers: int | None = None,
                keys: tuple[str, ...] | None = None, reoptimize: bool | None = None) -> StudyOutput:
    """The study on the published targets ``keys`` (None: all nine; the calibration design is always
    built). ``quick``: the quick optimizer settings and coarser sweeps. ``reoptimize`` (default: not
    ``quick``): the friction-aware designs are new GA optimizations under the calibrated mu, built
    as new prototypes; otherwise the frictionless robots re-wound."""
    from cr_design.calibration import apply_calibration
    from cr_design.models import simulate
    from cr_design.targets import make_target
    from cr_design.truth import Prototype, TruthSettings

    t0 = time.perf_counter()
    settings = Settings(quick=quick, workers=workers)
    reoptimize = not quick if reoptimize is None else reoptimize
    rng = np.random.default_rng(20231018)
    mu_true = float(rng.uniform(*MU_RANGE))
    pubs = [p for p in published() if keys is None or p.key in keys or p.key == CALIBRATION_DESIGN]
    frictionless = {p.key: best_run(optimized_runs(p.key, p.target, p.study, settings, out_dir)).design for p in pubs}
    protos = {p.key: Prototype(frictionless[p.key], TruthSettings(friction_coefficient=mu_true, seed=k))
              for k, p in enumerate(pubs)}
    cal_key = CALIBRATION_DESIGN
    fit, records = calibrate(protos[cal_key], frictionless[cal_key], replay_step_mm=4.0 if quick else 2.0)
    cal = fit.calibration
    mus = tuple(max(0.0, v) for v in cal.ci95["friction_coefficient"])  # the interval's ends: choose robustly
    rows = []
    for p in pubs:
        target = make_target(p.target, frictionless[p.key].length_mm)
        e_sim0 = _sim_E(frictionless[p.key], target, p.points)
        e_meas0, pts0 = measured_E(protos[p.key], frictionless[p.key].winding_mm, target, p.points)
        robot, proto = frictionless[p.key], protos[p.key]
        grid = _grid(robot, p.study, quick)
        aware, e_sim1, shape1, top = rewind(apply_calibration(robot, cal), target, p.points, grid, mus=mus)
        if reoptimize:  # a new design under the calibrated model; kept only where it simulates better
            new = reoptimized(p, cal.friction_coefficient, build_discs(robot, cal), settings, out_dir)
            candidate = rewind(apply_calibration(new, cal), target, p.points, _grid(new, p.study, quick), mus=mus)
            if candidate[1] < e_sim1:
                robot, (aware, e_sim1, shape1, top) = new, candidate
                proto = Prototype(robot, TruthSettings(friction_coefficient=mu_true, seed=100 + pubs.index(p)))
        e_meas1, pts1 = measured_E(proto, aware.winding_mm, target, p.points, top)
        io.save_design(Path(out_dir) / "designs" / f"sim_to_real_{p.key}.json", aware)
        rows.append(TargetRow(p.label, p.target, p.points, frictionless[p.key], aware, top, e_sim0, e_meas0, e_sim1, e_meas1,
                              pts0, pts1, shape1.xy_mm, simulate(frictionless[p.key]).xy_mm))
    loop = hysteresis(protos[cal_key], apply_calibration(frictionless[cal_key], cal), frictionless[cal_key].winding_mm * 1.2,
                      4.0 if quick else 2.0)
    return write_output(_output(rows, cal, fit, mu_true, loop, records, out_dir, len(rows) < len(published()),
                                time.perf_counter() - t0, reoptimize), out_dir)


def build_discs(design, cal):
    """The discs the workshop builds (``design``'s thickness), rigid as the calibration models them."""
    rigid = design.discs.rigid if cal.rigid_discs is None else cal.rigid_discs
    return replace(design.discs, rigid=rigid)


def _sim_E(design, target, points: int) -> float:
    from cr_design.metrics import target_error
    from cr_design.models import simulate

    shape = simulate(design)
    return target_error(shape, target, points).E_percent if shape.converged else math.nan


def _output(rows: list[TargetRow], cal, fit, mu_true: float, loop, records, out_dir, subset: bool,
            wall_s: float, reoptimized_rows: bool) -> StudyOutput:
    from cr_design.plotting.sim_to_real import plot_hysteresis, plot_overlays

    mu, (lo, hi) = cal.friction_coefficient, cal.ci95["friction_coefficient"]
    mu_ok = abs(mu - mu_true) <= MU_TOLERANCE
    table = Table("sim_to_real", "Frictionless vs friction-aware designs on the synthetic prototype",
                  ("target", "M", "w frictionless (mm)", "E sim frictionless (%)", "E measured frictionless (%)",
                   "w friction-aware (mm)", "reached by", "E sim friction-aware (%)", "E measured friction-aware (%)",
                   "measured / sim", "aware / frictionless measured", "goals met"),
                  tuple((r.label, r.points, r.frictionless.winding_mm, r.E_sim_frictionless, r.E_meas_frictionless,
                         r.aware.winding_mm, "winding up" if r.approach_mm is None else f"release from {r.approach_mm:g}",
                         r.E_sim_aware, r.E_meas_aware, r.sim_ratio, r.improvement,
                         r.sim_ratio <= SIM_RATIO_GOAL and r.improvement <= IMPROVEMENT_GOAL) for r in rows),
                  ("s", "d", ".4g", ".2f", ".2f", ".4g", "s", ".2f", ".2f", ".2f", ".2f", "s"),
                  note=f"Goals: measured <= {SIM_RATIO_GOAL:g} x simulated and <= {IMPROVEMENT_GOAL:g} x the frictionless "
                       "design's measured E (inf: the prototype cannot reach the design's winding). Friction-aware: " + ("re-optimized by the GA under the calibrated mu."
                                                                   if reoptimized_rows else
                                                                   "the same robot re-wound under the calibrated model."))
    ctab = Table("sim_to_real_calibration", "Calibration from five photos of the circle design",
                 ("mu true (hidden)", "mu fitted", "95 % interval low", "95 % interval high", "|error|",
                  "RMS before (mm)", "RMS after (mm)", "photos", "points"),
                 ((mu_true, mu, lo, hi, abs(mu - mu_true), fit.rms_before_mm, fit.rms_after_mm, len(records),
                   cal.fit["points"]),), (".4f", ".4f", ".4f", ".4f", ".4f", ".3f", ".3f", "d", "d"),
                 note=f"Goal |error| <= {MU_TOLERANCE:g}: {'met' if mu_ok else 'NOT met'}. Photos at "
                      f"{', '.join(f'{f:g}' for f in CALIBRATION_FRACTIONS)} of the design's winding (wind, then release).")
    figs = (save_figure(plot_overlays(rows), out_dir, "sim_to_real_overlays",
                        "Synthetic prototype: target (dashed), simulated frictionless (grey) and calibrated friction-aware "
                        "(blue) shapes, measured points of the frictionless (x) and friction-aware (o) designs."),
            save_figure(plot_hysteresis(loop, mu_true, cal.friction_coefficient), out_dir, "sim_to_real_hysteresis",
                        "Hysteresis of the calibration design: tip angle over a wind-release cycle, prototype and "
                        "calibrated model; the frictionless model for comparison."))
    met = sum(1 for r in rows if r.sim_ratio <= SIM_RATIO_GOAL and r.improvement <= IMPROVEMENT_GOAL)
    notes = (f"Hidden mu_true = {mu_true:.4f}; fitted mu = {mu:.4f} (95 % interval {lo:.4f}..{hi:.4f}); "
             f"RMS point residual {fit.rms_before_mm:.2f} mm frictionless, {fit.rms_after_mm:.2f} mm calibrated. "
             f"The interval covers: {cal.fit.get('ci95_covers', 'the residual variance')}; it "
             + ("contains" if lo <= mu_true <= hi else "misses") + " mu_true.",
             f"{met} of {len(rows)} targets meet both goals." + (f" Only {', '.join(r.label for r in rows)} (the quick run)." if subset else ""))
    data = {"mu_true": mu_true, "mu_fitted": mu, "mu_ci95": [lo, hi], "mu_goal_met": mu_ok, "targets_meeting_goals": met,
            "targets": {r.label: {"E_sim_frictionless": r.E_sim_frictionless, "E_meas_frictionless": r.E_meas_frictionless,
                                  "E_sim_aware": r.E_sim_aware, "E_meas_aware": r.E_meas_aware,
                                  "w_aware_mm": r.aware.winding_mm, "approach_mm": r.approach_mm} for r in rows}}
    return StudyOutput("sim_to_real", "Sim-to-real: calibration and friction-aware designs on a synthetic prototype",
                       (table, ctab), figs, notes, wall_s, data)
