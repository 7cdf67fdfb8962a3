"""The sim-to-real study's orchestration (`cr_design.studies.sim_to_real`): build the
prototypes, measure the frictionless designs, calibrate, re-design, measure again, report."""

from __future__ import annotations

import math
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from cr_design import io
from cr_design.studies.paper_data import STUDY_W_MAX_MM, published
from cr_design.studies.presets import Settings
from cr_design.studies.records import optimized
from cr_design.studies.common import StudyOutput, write_output
from cr_design.studies.sim_to_real.measurement import calibrate, hysteresis, measured_E
from cr_design.studies.sim_to_real.output import TargetRow, study_output
from cr_design.studies.sim_to_real.rewind import rewind
from cr_design.studies.sim_to_real.robust import FALLBACK, NOT_RUN, measure_robust, robust_design, uncertainty

#: The design whose prototype is photographed for the calibration.
CALIBRATION_DESIGN = "table2_circle"
#: Range of the hidden mu_true.
MU_RANGE = (0.1, 0.3)
#: Seed of the hidden mu_true.
SEED = 20231018
#: Robots of the robust design's simulated spread: quick and full mode.
QUICK_SAMPLES, FULL_SAMPLES = 16, 64


def run(out_dir: str | Path, quick: bool = False, workers: int | None = None, setup=None,
        structural: bool = True) -> StudyOutput:
    """The sim-to-real study (`cr_design.studies.sim_to_real`); quick: the circle only, coarser
    sweeps. ``setup`` is not used: this study runs on its emulated prototype's own truth model.
    ``structural=False`` switches the truth's structural differences off."""
    return run_targets(out_dir, quick, workers, keys=(CALIBRATION_DESIGN,) if quick else None, structural=structural)


def run_targets(out_dir: str | Path, quick: bool = False, workers: int | None = None,
                keys: tuple[str, ...] | None = None, reoptimize: bool | None = None, structural: bool = True,
                robust_samples: int | None = None, robust: bool = True) -> StudyOutput:
    """The study on the published targets ``keys`` (None: all nine; the calibration design is always
    built). ``quick``: the quick optimizer settings and coarser sweeps. ``reoptimize`` (default: not
    ``quick``): the friction-aware designs are new GA optimizations under the calibrated mu, built
    as new prototypes; otherwise the frictionless robots re-wound. ``structural``: the prototypes
    have the truth's structural differences
    (`cr_design.hardware.synthetic_prototype.STRUCTURAL`). ``robust_samples``: robots
    of the robust design's simulated spread (default `QUICK_SAMPLES` or `FULL_SAMPLES`). ``robust=False``:
    the robust stage does not run the robust optimizer and measures the friction-aware design."""
    from cr_design.calibration import apply_calibration
    from cr_design.models import simulate
    from cr_design.targets import make_target

    t0 = time.perf_counter()
    settings = Settings(quick=quick, workers=workers)
    reoptimize = not quick if reoptimize is None else reoptimize
    samples = robust_samples or (QUICK_SAMPLES if quick else FULL_SAMPLES)
    rng = np.random.default_rng(SEED)
    mu_true = float(rng.uniform(*MU_RANGE))
    pubs = [p for p in published() if keys is None or p.key in keys or p.key == CALIBRATION_DESIGN]
    frictionless = {p.key: certified(p.key) for p in pubs}
    protos = {p.key: prototype(frictionless[p.key], mu_true, k, structural) for k, p in enumerate(pubs)}
    cal_key = CALIBRATION_DESIGN
    fit, records = calibrate(protos[cal_key], frictionless[cal_key], replay_step_mm=4.0 if quick else 2.0)
    cal = fit.calibration
    cal.save(Path(out_dir) / "sim_to_real_calibration.json")
    unc = uncertainty(cal)
    mus = tuple(max(0.0, v) for v in cal.ci95["friction_coefficient"])  # the interval's ends: choose robustly
    rows = []
    for i, p in enumerate(pubs):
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
                proto = prototype(robot, mu_true, 100 + i, structural)
        e_meas1, pts1 = measured_E(proto, aware.winding_mm, target, p.points, top)
        io.save_design(Path(out_dir) / "designs" / f"sim_to_real_{p.key}.json", aware)
        design_r, how = (robust_design(p, cal, build_discs(robot, cal), settings, out_dir, aware, samples) if robust
                         else (aware, NOT_RUN))
        if how not in (FALLBACK, NOT_RUN):
            proto = prototype(design_r, mu_true, 200 + i, structural)
        robust = measure_robust(design_r, how, proto, target, p.points, unc, samples, STUDY_W_MAX_MM[p.study])
        io.save_design(Path(out_dir) / "designs" / f"sim_to_real_{p.key}_robust.json", design_r)
        rows.append(TargetRow(p.label, p.target, p.points, frictionless[p.key], aware, top, e_sim0, e_meas0, e_sim1,
                              e_meas1, pts0, pts1, shape1.xy_mm, simulate(frictionless[p.key]).xy_mm, robust))
    loop = hysteresis(protos[cal_key], apply_calibration(frictionless[cal_key], cal),
                      frictionless[cal_key].winding_mm * 1.2, 4.0 if quick else 2.0)
    return write_output(study_output(rows, cal, fit, mu_true, loop, records, out_dir, len(rows) < len(published()),
                                     time.perf_counter() - t0, reoptimize, structural), out_dir)


def prototype(design, mu_true: float, seed: int, structural: bool):
    """The synthetic prototype of ``design``: the hidden mu_true, the build tolerances and, with
    ``structural``, the truth's structural differences, all drawn from ``seed``."""
    from cr_design.hardware.synthetic_prototype import STRUCTURAL, Prototype, TruthSettings

    return Prototype(design, TruthSettings(friction_coefficient=mu_true, seed=seed, **(STRUCTURAL if structural else {})))


def certified(key: str):
    """The certified frictionless grid optimum of a published target (``data/grid_optima.json``,
    ``cr-design exhaustive``) at its winding: the frictionless design that the study builds."""
    from cr_design.io import data_path
    from cr_design.optimize import study_problem
    from cr_design.reading import read_json

    o = read_json(data_path("grid_optima.json"), "grid_optima.json")["optima"][key]
    problem = study_problem(o["study"], o["target"])
    design = problem.base_design([problem.d_grid.index_of(v) for v in o["segments_mm"]])
    return replace(design, crossings=tuple(o["crossings"])).with_winding(float(o["winding_mm"]))


def reoptimized(pub, mu: float, discs, settings: Settings, out_dir: str | Path):
    """A new design for ``pub``'s target optimized by the GA under friction ``mu`` (wind branch), one seed,
    with the build's ``discs`` (thickness, rigidity: known build facts)."""
    key = f"sim_to_real_{pub.key}_mu{mu:.4f}" + (f"_rigid{discs.thickness_mm:g}" if discs.rigid else "")
    run = optimized(key, pub.target, pub.study, settings, out_dir, friction_coefficient=round(mu, 4),
                    disc_template=discs)
    return run.design


def build_discs(design, cal):
    """The discs the workshop builds (``design``'s thickness), rigid as the calibration models them."""
    rigid = design.discs.rigid if cal.rigid_discs is None else cal.rigid_discs
    return replace(design.discs, rigid=rigid)


def _grid(design, study: str, quick: bool) -> np.ndarray:
    """The windings `rewind` searches, mm."""
    w_max = STUDY_W_MAX_MM[study]
    if quick:  # a smoke run: 2 mm steps around the design's own winding
        return np.arange(max(1.0, round(0.4 * design.winding_mm)), min(w_max, 1.6 * design.winding_mm) + 1e-9, 2.0)
    return np.arange(1.0, w_max + 1e-9, 1.0)


def _sim_E(design, target, points: int) -> float:
    from cr_design.metrics import target_error
    from cr_design.models import simulate

    shape = simulate(design)
    return target_error(shape, target, points).E_percent if shape.converged else math.nan
