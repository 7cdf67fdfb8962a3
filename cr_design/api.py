"""The public Python API: ``import cr_design as cr``, then one call per step of the design flow.

Each function joins the package's nouns the way the command line does, with the same defaults
and the same errors ([`InputError`][cr_design.errors.InputError] for bad input). Heavy libraries
(CasADi, Exudyn, matplotlib, Pillow) are imported by the call that needs them, never by
``import cr_design``.

The examples below run as tests (``tests/test_api.py``), from the repository root or an install.

Three verbs carry a suffix (``verify_design``, ``optimize_design``, ``measure_shape``), and the
robustness analysis is ``robustness_report``, because ``cr_design.verify``, ``cr_design.optimize``,
``cr_design.measure`` and ``cr_design.robustness`` are modules: Python binds a submodule as an
attribute of its package when it is imported, which would replace a function of the same name.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # pragma: no cover - only for the type hints
    from cr_design.buildsheet import BuildSheet
    from cr_design.design import Design
    from cr_design.hardware.pulley import Calibration
    from cr_design.measure.score import Measurement
    from cr_design.metrics import ShapeError
    from cr_design.optimize import OptimizationResult
    from cr_design.robustness import RobustnessReport, Uncertainty
    from cr_design.shape import Shape
    from cr_design.targets import Target
    from cr_design.verify import Comparison

PathLike = str | os.PathLike


def data_path(*parts: str) -> Path:
    """A file shipped with cr_design (the published designs, the example measurements).

    Examples:
        >>> import cr_design as cr
        >>> cr.data_path("designs", "table2_circle.json").name
        'table2_circle.json'
    """
    from cr_design.io import data_path as _data_path

    return _data_path(*parts)


def make_target(spec: str, length_mm: float) -> Target:
    """A target curve in the clamp frame with arc length ``length_mm``.

    Args:
        spec: a target spec as on the command line: ``circle``, ``clothoid:turn_deg=120``,
            ``inchworm:b=0.606``, ``csv:points.csv``, ``curvature:kappa.csv`` (``cr-design targets``).
        length_mm: the rod length L, mm.

    Examples:
        >>> import cr_design as cr
        >>> circle = cr.make_target("circle", 180.0)  # a half circle of length 180 mm
        >>> x, y = circle.points(180.0)               # its end: (0, 2 L / pi)
        >>> print(f"{abs(x):.3f} {y:.3f}")
        0.000 114.592
    """
    from cr_design.targets import make_target as _make_target

    return _make_target(spec, length_mm)


def load_design(path: PathLike) -> Design:
    """Read a design file (JSON, see the README's "Design files").

    Examples:
        >>> import cr_design as cr
        >>> design = cr.load_design(cr.data_path("designs", "table2_circle.json"))
        >>> design.segments_mm, design.winding_mm, design.length_mm
        ((50.0, 15.0, 20.0, 25.0, 30.0, 40.0), 37.0, 180.0)
    """
    from cr_design.io import load_design as _load_design

    return _load_design(path)


def save_design(path: PathLike, design: Design) -> None:
    """Write a design file (atomically: an interrupted write keeps the old file).

    Examples:
        >>> import cr_design as cr, tempfile, os
        >>> design = cr.load_design(cr.data_path("designs", "table2_circle.json"))
        >>> path = os.path.join(tempfile.mkdtemp(), "circle_w30.json")
        >>> cr.save_design(path, design.with_winding(30.0))
        >>> cr.load_design(path).winding_mm
        30.0
    """
    from cr_design.io import save_design as _save_design

    _save_design(path, design)


def simulate(design: Design, winding_mm: float | None = None, model: str = "reduced", **options: Any) -> Shape:
    """The equilibrium shape of ``design`` at its winding (or at ``winding_mm``).

    Args:
        design: the robot.
        winding_mm: the winding w, mm; default ``design.winding_mm``.
        model: ``"reduced"`` (CasADi/IPOPT, milliseconds) or ``"exudyn"`` (ANCF, the check).
        **options: fields of the model's configuration, e.g. ``gravity=True``,
            ``resolution_mm=2.5`` ([`ReducedConfig`][cr_design.models.reduced.config.ReducedConfig]).

    Examples:
        >>> import cr_design as cr
        >>> design = cr.load_design(cr.data_path("designs", "table2_circle.json"))
        >>> shape = cr.simulate(design)
        >>> shape.converged, round(shape.tension_N, 3)
        (True, 0.518)
        >>> round(cr.target_error(shape, cr.make_target("circle", design.length_mm), 6).E_percent, 2)
        5.57
    """
    from cr_design.models import simulate as _simulate

    if winding_mm is not None:
        design.check_winding(winding_mm, field_name="winding_mm")
        design = design.with_winding(winding_mm)
    return _simulate(design, model, **options)


def target_error(shape: Shape, target: Target, points: int = 6) -> ShapeError | None:
    """z (Eq. 5) and E (Eq. 6) of a shape against a target at M = ``points`` representative points.

    Returns None when the shape did not converge. See [`simulate`][cr_design.api.simulate] for an example.
    """
    from cr_design.metrics import target_error as _target_error

    return _target_error(shape, target, points)


def verify_design(design: Design, tolerance_percent: float = 0.5, *, gravity: bool = False,
                  direction: str = "wind", start: str = "reduced") -> Comparison:
    """Solve ``design`` with the reduced model and with Exudyn; compare the two shapes.

    Args:
        design: the robot at its winding.
        tolerance_percent: the verdict's tolerance on the largest centreline distance, % of L.
        gravity: whether the weight of the rod and the discs acts (in both models).
        direction: with friction, the slip branch of both models: ``"wind"`` or ``"release"``.
        start: where the Exudyn solve starts: ``"reduced"`` (warm from the reduced shape) or
            ``"straight"`` (load steps from the straight rod, independent of the reduced model).

    Examples:
        >>> import cr_design as cr
        >>> design = cr.load_design(cr.data_path("designs", "table2_circle.json"))
        >>> check = cr.verify_design(design)
        >>> check.agree, check.max_distance_percent < 0.1
        (True, True)
    """
    from cr_design.verify import verify as _verify

    return _verify(design, tolerance_percent, gravity=gravity, direction=direction, start=start)


def optimize_design(target: str | list[str], study: str = "plain", *, seed: int = 0, generations: int | None = None,
             population: int | None = None, budget_s: float | None = None, workers: int | None = 1,
             base: Design | None = None, gravity: bool = False, progress: bool = False,
             **settings: Any) -> OptimizationResult:
    """Design a robot for a target (or one body for several targets) with the genetic algorithm.

    Args:
        target: a target spec, or a list of specs (one body, one winding per pose).
        study: the paper's preset for N, M, L and the grids: ``plain``, ``penetration-1``,
            ``penetration-2``.
        seed: the run's seed (the same seed gives the same result).
        generations: GA generations (default: [`OptimizerConfig`][cr_design.optimize.config.OptimizerConfig]'s).
        population: GA population (default: [`OptimizerConfig`][cr_design.optimize.config.OptimizerConfig]'s).
        budget_s: wall-time budget of the run, s (default: [`OptimizerConfig`][cr_design.optimize.config.OptimizerConfig]'s).
        workers: processes (1: this process; None: every CPU).
        base: a design whose rod, discs and tendon the optimized design keeps (its segments,
            crossings and winding are what is optimized); default the NOTES.md defaults.
        gravity: optimize under the weight of the rod and the discs (every solve, and the result's
            recomputed E; simulate the result with ``gravity=True`` too).
        progress: draw a progress bar on stderr.
        **settings: any problem setting of [`study_problem`][cr_design.optimize.studies.study_problem]
            (``n_segments``, ``points``, ``length_mm``, ``d_grid``, ``crossings``, ...).

    Examples:
        >>> import cr_design as cr
        >>> result = cr.optimize_design("circle", study="plain", generations=2, population=6, seed=1)
        >>> result.design.n_segments, result.design.length_mm, result.generations
        (6, 180.0, 2)
    """
    from cr_design.optimize import OptimizerConfig, study_problem
    from cr_design.optimize.config import SETTINGS
    from cr_design.optimize import optimize as _optimize

    given = dict(generations=generations, population=population, budget_s=budget_s, workers=workers)
    config = OptimizerConfig.from_settings(**{k: v for k, v in given.items() if v is not None or k == "workers"})
    if base is not None:
        settings = {"rod": base.rod, "disc_template": base.discs, "tendon": base.tendon,
                    "radius_mm": base.discs.radius_mm, **settings}
    if gravity:
        settings["gravity"] = True
    known = set(SETTINGS)
    if known & set(settings):
        raise TypeError(f"optimize_design: GA settings go by name: {sorted(known & set(settings))}")
    problem = study_problem(study, target, **settings)
    return _optimize(problem, config, seed=seed, progress=progress)


def optimize_robust_design(target: str, uncertainty: Uncertainty | PathLike | None = None,
                           measure: str = "cvar:0.95", samples: int = 32, retune: float | None = None,
                           study: str = "plain", *, seed: int = 0, scenario_seed: int = 0,
                           fresh_samples: int = 256, generations: int | None = None,
                           population: int | None = None, budget_s: float | None = None, workers: int | None = 1,
                           base: Design | None = None, progress: bool = False,
                           **settings: Any) -> OptimizationResult:
    """Design a robot whose E stays low on the robot as built: the GA and the polish minimize a risk
    measure of E over ``samples`` robots as built (the same robots for every candidate), and the
    winner is re-scored on ``fresh_samples`` new ones (``result.robust``: both scores).

    Args:
        target: a target spec.
        uncertainty: an [`Uncertainty`][cr_design.robustness.uncertainty.Uncertainty], the path of an
            uncertainty file, or None: d_n +-0.3 mm, R +-0.2 mm, E +-10 %, mu the problem's. With
            a friction range the design is optimized (and its nominal E computed) at the range's
            nominal mu.
        measure: ``mean``, ``pXX`` (``p90``), ``cvar:A`` (``cvar:0.95``) or ``worst`` of E.
        samples: robots as built each candidate is scored on (>= 2).
        retune: None: every robot at the design's winding; a span in mm: each robot re-wound to its
            own best winding within +- span (0.5 mm steps); the design keeps its nominal winding.
        study: the paper's preset (``plain``, ``penetration-1``, ``penetration-2``).
        seed: the GA's seed.
        scenario_seed: the scenarios' seed (the fresh re-score uses another).
        fresh_samples: robots of the winner's fresh re-score (0: none).
        generations, population, budget_s, workers: as [`optimize_design`][cr_design.api.optimize_design].
        base: a design whose rod, discs (rigidity included) and tendon the optimized design keeps.
        progress: draw a progress bar on stderr.
        **settings: any problem setting of [`study_problem`][cr_design.optimize.studies.study_problem].

    Examples:
        >>> import cr_design as cr
        >>> from cr_design.robustness import FrictionRange, Tolerances, Uncertainty
        >>> u = Uncertainty(FrictionRange(0.1, 0.3), Tolerances(segment_mm=0.3, radius_mm=0.2))
        >>> result = cr.optimize_robust_design("circle", u, "cvar:0.95", samples=8, retune=10.0,
        ...                                    generations=2, population=6, fresh_samples=16, polish_starts=0)
        >>> result.design.tendon.friction_coefficient, result.robust.fresh.samples, result.robust.fresh.seed != 0
        (0.2, 16, True)
    """
    from cr_design.optimize import OptimizerConfig, study_problem
    from cr_design.optimize import optimize as _optimize
    from cr_design.optimize.config import SETTINGS
    from cr_design.optimize.robust import RobustConfig, robust_settings
    from cr_design.optimize.robust_fitness import RobustFitness
    from cr_design.robustness import Tolerances
    from cr_design.robustness import Uncertainty as _Uncertainty

    if uncertainty is None:
        uncertainty = _Uncertainty(tolerances=Tolerances(segment_mm=0.3, radius_mm=0.2, modulus_fraction=0.1))
    elif not isinstance(uncertainty, _Uncertainty):
        uncertainty = _Uncertainty.load(uncertainty)
    ga = {k: settings.pop(k) for k in list(settings) if k in SETTINGS}
    given = robust_settings(dict(generations=generations, population=population, budget_s=budget_s, workers=workers,
                                 **ga))  # descents only after the GA unless polish_patience is given
    config = OptimizerConfig.from_settings(**{k: v for k, v in given.items() if v is not None or k == "workers"})
    if base is not None:
        settings = {"rod": base.rod, "disc_template": base.discs, "tendon": base.tendon,
                    "radius_mm": base.discs.radius_mm, **settings}
    if uncertainty.friction is not None:
        settings.setdefault("friction_coefficient", uncertainty.friction.centre)
    robust = RobustConfig(uncertainty, measure, samples, retune, seed=scenario_seed, fresh_samples=fresh_samples)
    problem = study_problem(study, target, **settings)
    return _optimize(problem, config, seed=seed, progress=progress, fitness=RobustFitness(robust))


def build_sheet(design: Design, name: str = "design", out: PathLike | None = None, force: bool = False,
                calibration: Calibration | None = None) -> BuildSheet:
    """The build sheet of ``design``: disc positions, crossing holes, cut lengths, pulley turns.

    Args:
        design: the design.
        name: its name on the sheet.
        out: if given, a folder to write ``build_sheet.md``, ``rod.svg``, ``rod.pdf`` (1:1) and
            ``design.json`` into (it must be empty unless ``force``).
        force: overwrite the build files in a non-empty ``out``.
        calibration: a [`Calibration`][cr_design.hardware.pulley.Calibration] of the pulley, or None.

    Examples:
        >>> import cr_design as cr
        >>> design = cr.load_design(cr.data_path("designs", "table2_circle.json"))
        >>> sheet = cr.build_sheet(design, name="circle")
        >>> sheet.disc_positions_mm.tolist()
        [0.0, 50.0, 65.0, 85.0, 110.0, 140.0, 180.0]
        >>> round(sheet.rod_cut_mm - design.length_mm, 1) > 0   # the clamp allowance
        True
    """
    from cr_design.buildsheet import build_sheet as _build_sheet
    from cr_design.buildsheet import write_build

    sheet = _build_sheet(design, name=name, calibration=calibration)
    if out is not None:
        write_build(sheet, out, force=force)
    return sheet


def measure_shape(design: Design, photo: PathLike | None = None, points: PathLike | None = None,
            target: str | None = None, scale_mm: float | None = None, winding_mm: float | None = None,
            model: str = "reduced") -> Measurement:
    """Score the prototype's shape from a photo with markers or a points CSV.

    E is computed against the target and against the simulated shape at the same winding.

    Args:
        design: the design that was built.
        photo: a photo with coloured markers (README, "Measuring the prototype"), or
        points: a CSV of labelled pixel points (exactly one of ``photo`` and ``points``).
        target: the target spec to score against; None: no E against a target.
        scale_mm: the scale bar's length, mm (default: the one the file states).
        winding_mm: the measured winding, mm (default ``design.winding_mm``).
        model: the model simulated for comparison.

    Examples:
        >>> import cr_design as cr
        >>> design = cr.load_design(cr.data_path("designs", "table2_circle.json"))
        >>> m = cr.measure_shape(design, photo=cr.data_path("measurements", "table2_circle_photo.jpg"), target="circle")
        >>> m.points, m.E_simulation_percent < 1.0, 4.0 < m.E_target_percent < 7.0
        (6, True, True)
    """
    from cr_design.measure.pipeline import measure_pixels, read_source

    if winding_mm is not None:
        design.check_winding(winding_mm, field_name="winding_mm")
        design = design.with_winding(winding_mm)
    tgt = make_target(target, design.length_mm) if target is not None else None
    pixels, source = read_source(photo=photo, points=points)
    return measure_pixels(design, pixels, tgt, scale_mm, model=model, source_file=source)


def robustness_report(design: Design, target: str | Target, uncertainty: Uncertainty | PathLike | None = None,
                      samples: int = 256, retune: float | None = None, seed: int = 0, *, points: int = 6,
                      sensitivity_samples: int | None = None, per_segment: bool = False, method: str = "sobol",
                      progress: bool = False, **options: Any) -> RobustnessReport:
    """E of ``design`` on ``samples`` robots as built: median, P90, P95, CVaR95, worst, Sobol indices.

    Args:
        design: the nominal design at its commanded winding.
        target: a target spec (``"circle"``) or a [`Target`][cr_design.targets.Target].
        uncertainty: an [`Uncertainty`][cr_design.robustness.uncertainty.Uncertainty], the path of an
            uncertainty file, or None: d_n +-0.3 mm, R +-0.2 mm, E +-10 %, mu the design's.
        samples: robots as built (>= 2).
        retune: None: every robot at the commanded winding; a span in mm: each robot re-wound to
            its best winding within +- span (0.5 mm steps), as on the bench.
        seed: the scenarios' seed.
        points: M of E.
        sensitivity_samples: base points of the Sobol indices' sample (a power of 2; 0: none;
            default the largest power of 2 <= samples / 4).
        per_segment: one index per d_n instead of one for all.
        method: ``"sobol"`` (scrambled Sobol, default) or ``"lhs"``.
        progress: draw a progress bar on stderr.
        **options: fields of the reduced model's configuration (``gravity=True``, ``resolution_mm=2.5``).

    Examples:
        >>> import cr_design as cr
        >>> from cr_design.robustness import Tolerances, Uncertainty
        >>> design = cr.load_design(cr.data_path("designs", "table2_circle.json"))
        >>> report = cr.robustness_report(design, "circle", Uncertainty(tolerances=Tolerances(radius_mm=0.2)),
        ...                               samples=16, sensitivity_samples=8, resolution_mm=2.5)
        >>> report.statistics.converged, report.statistics.worst > report.statistics.median
        (16, True)
        >>> [s.name for s in report.sensitivities]
        ['R']
    """
    from cr_design.models import get_model
    from cr_design.progress import Progress
    from cr_design.robustness import Tolerances
    from cr_design.robustness import Uncertainty as _Uncertainty
    from cr_design.robustness.run import planned_robots, robustness
    from cr_design.robustness.scenarios import nominal

    if uncertainty is None:
        uncertainty = _Uncertainty(tolerances=Tolerances(segment_mm=0.3, radius_mm=0.2, modulus_fraction=0.1))
    elif not isinstance(uncertainty, _Uncertainty):
        uncertainty = _Uncertainty.load(uncertainty)
    spec = target if isinstance(target, str) else getattr(target, "spec", type(target).__name__)
    tgt = make_target(target, design.length_mm) if isinstance(target, str) else target
    model = get_model("reduced", **options)
    total = planned_robots(nominal(design, uncertainty), uncertainty, samples, sensitivity_samples, per_segment)
    with Progress(total, "robustness", enabled=progress) as bar:
        return robustness(design, tgt, uncertainty, samples, retune, seed, points=points, model=model, method=method,
                          sensitivity_samples=sensitivity_samples, per_segment=per_segment, on_robot=bar.update,
                          target_spec=str(spec))


__all__ = ["build_sheet", "data_path", "load_design", "make_target", "measure_shape", "optimize_design",
           "optimize_robust_design", "robustness_report", "save_design", "simulate", "target_error", "verify_design"]
