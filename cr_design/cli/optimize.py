"""``cr-design optimize``: a target (or several) in, a buildable design out.

Writes DIR/design.json (a design file ``simulate`` and ``verify`` accept; ``poses`` for several
targets), DIR/report.json, DIR/shape.png, DIR/convergence.png and DIR/checkpoint.json (the state
after each generation, for ``--resume DIR``). An existing folder with files in it is never
overwritten without ``--force``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from cr_design.cli._common import announce_first_compile, non_negative_float, positive_float, positive_int
from cr_design.cli.problem_args import check_out, crossing_settings, crossings, friction_coefficient, grid
from cr_design.errors import InputError

if TYPE_CHECKING:
    from cr_design.optimize.problem import Problem

OUTPUTS = ("design.json", "report.json", "shape.png", "convergence.png", "checkpoint.json")
#: What ``--budget-s`` keeps for after the search, s: the recompute of the best design by the
#: single-design model (its CasADi build, about 0.6 s) and the output files (pyplot's import and two
#: PNGs, about 1.3 s), measured by py-spy on 2 cores at load 2.5 (benchmarks/bench_wall.py has the
#: phases).
FINISH_S = 2.0
#: What it keeps in addition where that recompute has friction, rigid discs, gravity or several
#: tendons, s (the
#: single-design model then builds more: the plain circle with rigid 3 mm discs at mu 0.2 and
#: ``--budget-s 5`` ended 3.2 s after its search, 6.2 s wall in all).
FINISH_MORE_S = 1.0


def finish_s(problem) -> float:
    """The time ``--budget-s`` keeps after the search of ``problem``, s (`FINISH_S`, `FINISH_MORE_S`)."""
    if problem.motors > 1:  # several tendons: the single-design model's recompute of every pose
        return FINISH_S + FINISH_MORE_S
    d = problem.base_design([0] * problem.n_segments, list(range(1, problem.n_free_crossings + 1)))
    more = d.tendon.friction_coefficient > 0.0 or d.discs.rigid or bool(problem.model_options.get("gravity"))
    return FINISH_S + (FINISH_MORE_S if more else 0.0)


def process_started() -> float:
    """The ``time.perf_counter()`` value at which this process started (Linux: from /proc, to
    about 10 ms; elsewhere: now), so that a budget counts the interpreter's start and the imports."""
    import os
    import time

    now = time.perf_counter()
    try:
        with open("/proc/self/stat") as f:
            started_ticks = float(f.read().rsplit(")", 1)[1].split()[19])
        with open("/proc/uptime") as f:
            uptime_s = float(f.read().split()[0])
        age = uptime_s - started_ticks / os.sysconf("SC_CLK_TCK")
    except (OSError, ValueError, IndexError):
        return now
    return now - min(max(age, 0.0), 60.0)


def register(subparsers) -> None:
    p = subparsers.add_parser("optimize", help="optimize a design (segment lengths, crossings, winding) for a target",
                              description=__doc__.splitlines()[0].replace("``", ""))
    p.add_argument("--target", action="append", metavar="SPEC",
                   help="target spec (repeat for one body reaching several shapes, one winding each)")
    p.add_argument("--study", default="plain", help="plain | penetration-1 | penetration-2 (default plain)")
    p.add_argument("--segments", type=positive_int("--segments"), metavar="N", help="number of segments N")
    p.add_argument("--points", type=positive_int("--points"), metavar="M", help="representative points M")
    p.add_argument("--length", type=positive_float("--length"), metavar="MM", help="rod length L, mm")
    p.add_argument("--crossings", type=crossings, default="auto", metavar="SPEC",
                   help="auto (the study's) | none | free | free:K (K crossings placed by the optimizer) | "
                        "upto:K (at most K, none included) | 2,4")
    p.add_argument("--d-grid", type=grid("--d-grid"), metavar="MIN:MAX:STEP", help="segment-length grid, mm")
    p.add_argument("--w-grid", type=grid("--w-grid"), metavar="MIN:MAX:STEP", help="winding grid, mm")
    p.add_argument("--radius", type=positive_float("--radius"), metavar="MM", help="guide-hole offset R, mm")
    p.add_argument("--base-design", metavar="FILE",
                   help="design file whose rod, discs (R, thickness, mass, rigidity) and tendon the optimized "
                        "design keeps (its segments, crossings and winding are ignored); --radius overrides R")
    p.add_argument("--gravity", action="store_true",
                   help="optimize under the weight of the rod and the discs (-y); simulate/verify the result "
                        "with --gravity too")
    p.add_argument("--friction", type=non_negative_float("--friction"), metavar="MU",
                   help="optimize under capstan friction mu (0..1) of the tendon; design.json carries "
                        "tendon.friction_coefficient (default 0, frictionless)")
    p.add_argument("--direction", metavar="DIR", help="with --friction: the slip branch, wind (default) or release")
    p.add_argument("--calibration", metavar="FILE",
                   help="model calibration file (cr-design calibrate): optimize under its friction coefficient "
                        "(instead of --friction); its rigid discs, E and disc mass are not part of the problem")
    p.add_argument("--setup", metavar="FILE",
                   help="setup file (e.g. data/setups/paper_inferred.json): its R (unless --radius) and its "
                        "target parameters (where a target spec leaves them out)")
    add_robust_arguments(p)
    p.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    p.add_argument("--workers", type=positive_int("--workers"), metavar="K", help="local processes (default: all CPUs; one for the batched solver, which a pool slows down)")
    p.add_argument("--scheduler", metavar="ADDRESS", help="Dask scheduler address (tcp://host:8786)")
    p.add_argument("--budget-s", type=positive_float("--budget-s"), metavar="T", help="wall-time budget of the command, s, from its start to its outputs: the search (checked "
                        f"within each generation, the polish too) ends {FINISH_S:g} s before it ({FINISH_S + FINISH_MORE_S:g} s "
                        "with friction, rigid discs or gravity), for the recompute of the best design and "
                        "the output files")
    p.add_argument("--generations", type=positive_int("--generations"), metavar="G", help="generation budget (default 100)")
    p.add_argument("--population", type=positive_int("--population"), metavar="P", help="population size (default 24)")
    p.add_argument("--min-generations", type=int, metavar="G", help="generations before the z stop rule (default 100)")
    p.add_argument("--variant", choices=("auto", "w-sweep", "w-gene"),
                   help="w as a gene, or by a sweep per candidate over the whole w grid; auto (default): w-sweep, "
                        "except w-gene for one target where the batched solver does not apply (friction, "
                        "rigid discs, gravity)")
    p.add_argument("--motors", type=positive_int("--motors"), default=1, metavar="K",
                   help="motors (1..4), one tendon each: the optimizer also routes each tendon (side, crossings, "
                        "end disc) and gives each pose one winding per motor (default 1: today's single tendon)")
    p.add_argument("--monotone", action="store_true", help="several targets: windings increase from pose to pose")
    p.add_argument("--objective", choices=("sum", "max"), default="sum", help="several targets: sum or max of z")
    p.add_argument("--out", metavar="DIR", help="output folder (default optimize-out)")
    p.add_argument("--resume", metavar="DIR", help="continue the run in DIR (written by an earlier --out DIR)")
    p.add_argument("--force", action="store_true", help="overwrite an existing output folder")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


# -- robust optimization: its flags and its fitness, in this one block ------------------
ROBUST_FLAGS = ("samples", "uncertainty", "friction_range", "tolerance", "retune", "scenario_seed")


def add_robust_arguments(p) -> None:
    """``--robust`` and the flags of the uncertainty it minimizes over."""
    p.add_argument("--robust", metavar="MEASURE",
                   help="minimize a risk measure of E over robots as built instead of the nominal E: mean, p90 "
                        "(any pXX), cvar:0.95 (any level) or worst; the winner is re-scored on 256 fresh robots "
                        "(report.json 'robust')")
    p.add_argument("--samples", type=positive_int("--samples"), metavar="N",
                   help="--robust: robots as built each candidate is scored on, the same for every candidate "
                        "(default 32)")
    p.add_argument("--uncertainty", metavar="FILE",
                   help="--robust: uncertainty file (JSON, docs/how-to/robustness.md); the flags below override it")
    p.add_argument("--friction-range", metavar="LO:HI",
                   help="--robust: mu uniform on LO..HI; the design is optimized at its midpoint (default: mu fixed "
                        "at --friction, or a --calibration file's 95 %% interval)")
    p.add_argument("--tolerance", metavar="KEY=VALUE,...",
                   help="--robust: uniform +- tolerances d=MM, R=MM, E=FRACTION, t=MM, mass=FRACTION, offset=MM, "
                        "scale=FRACTION (default without --uncertainty: d=0.3,R=0.2,E=0.1)")
    p.add_argument("--retune", nargs="?", const=10.0, type=float, metavar="SPAN_MM",
                   help="--robust: each robot re-wound to its own best winding within +-SPAN of the design's "
                        "(default 10 mm, 0.5 mm steps); the design keeps its nominal winding")
    p.add_argument("--scenario-seed", type=int, metavar="S", help="--robust: seed of the scenarios (default 0)")


def robust_fitness(args):
    """The [`RobustFitness`][cr_design.optimize.robust_fitness.RobustFitness] of ``--robust`` (None
    without it), every flag checked by name."""
    if args.robust is None:
        given = [f for f in ROBUST_FLAGS if getattr(args, f) is not None]
        if given:
            raise InputError(f"--{given[0].replace('_', '-')}: needs --robust MEASURE")
        return None
    from cr_design.cli.robustness import uncertainty_from_args
    from cr_design.optimize.robust import RiskMeasure, RobustConfig
    from cr_design.optimize.robust_fitness import RobustFitness

    if args.resume:
        raise InputError("--robust: a robust run cannot be resumed; start it again")
    if args.friction is not None and args.friction_range is not None:
        raise InputError("--friction-range: give either --friction (mu fixed) or --friction-range, not both")
    if args.retune is not None and not (0 < args.retune < float("inf")):
        raise InputError(f"--retune: the span must be a finite number > 0 mm, got {args.retune:g}")
    if args.samples is not None and args.samples < 2:
        raise InputError(f"--samples: must be >= 2, got {args.samples}")
    if args.scenario_seed is not None and args.scenario_seed < 0:
        raise InputError(f"--scenario-seed: must be >= 0, got {args.scenario_seed}")
    measure = RiskMeasure.parse(args.robust, "--robust")
    unc = uncertainty_from_args(args)
    return RobustFitness(RobustConfig(unc, measure, args.samples or 32, args.retune, seed=args.scenario_seed or 0))


def _robust_line(result) -> str:
    r = result.robust
    if r is None:
        return ""
    fresh = "" if r.fresh is None else (f", fresh {r.fresh.risk_percent:.3f} % ({r.fresh.samples} robots, seed "
                                        f"{r.fresh.seed}; P95 {r.fresh.statistics['p95']:.3f} %)")
    return f"robust {r.config.measure.name} of E: in-sample {r.in_sample.risk_percent:.3f} % ({r.in_sample.samples} robots){fresh}\n"
# -- end of the robust block -------------------------------------------------------------------


def _config_overrides(args) -> dict:
    keys = {"population": args.population, "generations": args.generations, "budget_s": args.budget_s,
            "variant": args.variant, "workers": args.workers, "min_generations": args.min_generations}
    return {k: v for k, v in keys.items() if v is not None}


def _kernels(problem: Problem) -> list:
    """The batched kernels the problem's fitness runs (for the first-run compile's announcement)."""
    if problem.motors > 1:
        from cr_design.models.batch.several_newton import sweep_rows

        return [sweep_rows]
    from cr_design.models.batch.sweep_kernel import sweep_many

    kernels = [sweep_many]
    if problem.gravity:
        from cr_design.models.batch.gravity import settle_many

        kernels.append(settle_many)
    if problem.friction_coefficient > 0.0:
        from cr_design.models.batch.friction_lanes import sweep_lanes

        kernels.append(sweep_lanes)
    return kernels


def _build(args):
    from cr_design.optimize import OptimizerConfig, study_problem

    if not args.target:
        raise InputError("--target: required (give a target spec, e.g. --target circle)")
    targets, radius = list(args.target), args.radius
    if args.setup:
        from cr_design.io import load_setup

        setup = load_setup(args.setup)
        targets = [setup.target_spec(t) for t in targets]
        radius = setup.radius_mm if radius is None else radius
    hardware = {}
    if args.base_design:
        from cr_design.io import load_design

        base = load_design(args.base_design)
        hardware = {"rod": base.rod, "disc_template": base.discs, "tendon": base.tendon,
                    "radius_mm": radius if radius is not None else base.discs.radius_mm}
    problem = study_problem(
        args.study, targets if len(targets) > 1 else targets[0],
        n_segments=args.segments, points=args.points, length_mm=args.length, **crossing_settings(args.crossings),
        d_grid=args.d_grid, w_grid=args.w_grid, **({"radius_mm": radius} | hardware),
        gravity=True if args.gravity else None, friction_coefficient=_friction(args), direction=args.direction,
        monotone=True if args.monotone else None, objective=args.objective if len(args.target) > 1 else None,
        motors=args.motors,
    )
    if args.monotone and len(args.target) == 1:
        raise InputError("--monotone: needs two or more --target")
    overrides = _config_overrides(args)
    if args.robust is not None:  # a robust run: descents only after the GA (robust.ROBUST_POLISH_PATIENCE)
        from cr_design.optimize.robust import robust_settings

        overrides = robust_settings(overrides)
    return problem, OptimizerConfig.from_settings(**overrides)


def _friction(args) -> float | None:
    """--friction as a checked mu (and --direction checked), naming the option on bad input."""
    if args.direction is not None:
        from cr_design.design import check_direction

        check_direction(args.direction, "--direction")
    if args.friction_range is not None:  # --robust: the design's nominal mu is the range's midpoint
        from cr_design.robustness import FrictionRange

        return FrictionRange.parse(args.friction_range).centre
    if args.calibration is not None:
        if args.friction is not None:
            raise InputError("--calibration: give either --friction or --calibration, not both")
        from cr_design.calibration import load_calibration_files

        _, cal = load_calibration_files(args.calibration, pulley=False)
        return cal.friction_coefficient
    return None if args.friction is None else friction_coefficient(args.friction)


def run(args) -> int:
    from cr_design.optimize import optimize

    if args.seed < 0:
        raise InputError(f"--seed: must be >= 0, got {args.seed}")
    fitness = robust_fitness(args)
    if args.resume:
        from cr_design.optimize.checkpoint import load_run

        if args.target:
            raise InputError("--resume: the run's targets come from its checkpoint; do not give --target")
        if args.setup:
            raise InputError("--resume: the run's setup comes from its checkpoint; do not give --setup")
        problem, config, seed = load_run(args.resume)
        more = {k: v for k, v in _config_overrides(args).items() if k in ("generations", "budget_s", "workers")}
        config = config.with_settings(**more)
        out = Path(args.out or args.resume)
        if out.resolve() != Path(args.resume).resolve():
            raise InputError("--out: a resumed run writes into its own folder; leave --out out or give the same DIR")
        resume = True
    else:
        problem, config = _build(args)
        seed = args.seed
        out = Path(args.out or "optimize-out")
        check_out(out, args.force)
        resume = False
    deadline = None if args.budget_s is None else process_started() + args.budget_s - finish_s(problem)
    from cr_design.optimize.batch_fitness import REDUCED_MODEL

    if problem.motors > 1 or REDUCED_MODEL.capabilities(problem).batched:
        announce_first_compile(_kernels(problem))
    if fitness is not None:
        fitness.capabilities(problem)  # a problem robust optimization does not take: one line, before the run
    from cr_design.cli.plot_ahead import PlotAhead

    with PlotAhead() as plots:  # pyplot imported by a child while the search runs
        if args.scheduler:
            from cr_design.optimize.parallel import dask_executor

            with dask_executor(args.scheduler) as (executor, n_threads):
                # with an executor given, workers only sets how the evaluations are chunked
                result = optimize(problem, config.with_settings(workers=n_threads), seed, executor=executor,
                                  progress=not args.no_progress,
                                  checkpoint_dir=_mkdir(out), resume=resume, fitness=fitness, deadline=deadline)
        else:
            result = optimize(problem, config, seed, progress=not args.no_progress, checkpoint_dir=_mkdir(out),
                              resume=resume, fitness=fitness, deadline=deadline)
        write_outputs(out, result, plots)
    poses = "".join(f"  pose {i + 1} {p.target}: w = {_windings(p)} mm, E = {p.E_percent:.3f} %\n"
                    for i, p in enumerate(result.poses)) if len(result.poses) > 1 else ""
    print(f"E = {result.E_percent:.3f} % (z = {result.z_mm2:.4g} mm^2) after {result.generations} generations, "
          f"{result.evaluations} evaluations, {_failed_share(result)}, {result.wall_s:.1f} s "
          f"[{result.stop_reason}]\n{poses}{_robust_line(result)}wrote {out}/design.json, report.json, shape.png")
    return _failed_solves(result)


def _windings(pose) -> str:
    """A pose's winding, or its motors' windings ``(a, b)`` with several motors."""
    if pose.windings_mm:
        return "(" + ", ".join(f"{w:.4g}" for w in pose.windings_mm) + ")"
    return f"{pose.winding_mm:.4g}"


def _failed_share(result) -> str:
    """``"N of M solves failed (x %)"``: windings past a candidate's reach fail by nature in a w-sweep."""
    share = 100.0 * result.failed_solves / result.solves if result.solves else 0.0
    return f"{result.failed_solves} of {result.solves} solves failed ({share:.1f} %)"


def _failed_solves(result) -> int:
    """1 (and one line per pose on stderr) when the best design's fresh solve failed, else 0."""
    for k, pose in result.failed_poses:
        d = result.design
        print(f"cr-design: optimize: the best design (d = {', '.join(f'{v:g}' for v in d.segments_mm)} mm, "
              f"j = {', '.join(map(str, d.crossings)) or 'none'}) does not solve at pose {k} ({pose.target}, "
              f"w = {pose.winding_mm:.4g} mm): {pose.message}", file=sys.stderr)
    return 1 if result.failed_poses else 0


def _mkdir(out: Path) -> Path:
    out.mkdir(parents=True, exist_ok=True)
    return out


def write_outputs(out: Path, result, plots=None) -> None:
    """design.json, report.json, shape.png and convergence.png of a result (the figures by
    ``plots``, a [`PlotAhead`][cr_design.cli.plot_ahead.PlotAhead], where given)."""
    from dataclasses import replace

    from cr_design.io import save_design, write_json
    from cr_design.models import simulate

    save_design(out / "design.json", result.design)
    write_json(out / "report.json", result.to_report_dict())
    L, M = result.design.length_mm, result.problem.points
    designs = [result.design.at_pose(k + 1) for k in range(len(result.design.poses))] or [result.design]
    options = result.problem.model_options
    # the recompute's own shapes where they are of these designs (poses aside)
    shapes = [p.shape if p.shape is not None and replace(p.shape.design, poses=()) == replace(d, poses=()) else
              simulate(d, direction=result.problem.direction, **options) for p, d in zip(result.poses, designs)]
    title = f"{', '.join(p.target for p in result.poses)}: E = {result.E_percent:.2f} %"
    job = (out, shapes, [p.target for p in result.poses], L, M, [p.E_percent for p in result.poses], title,
           list(result.history))
    if plots is None:
        write_plots(*job)
    else:
        plots.run(write_plots, *job)


def write_plots(out: Path, shapes: list, targets: list[str], length_mm: float, points: int,
                errors_percent: list[float], title: str, history: list[float]) -> None:
    """shape.png (the shapes of each pose with its target, spec ``targets``, and the ``points``
    representative points) and convergence.png (``history``: best E per generation, %) in ``out``."""
    from cr_design.cli._common import save_figure
    from cr_design.plotting.optimization import plot_convergence, plot_optimized
    from cr_design.targets import make_target

    curves = [make_target(t, length_mm) for t in targets]
    save_figure(plot_optimized(shapes, curves, points, errors_percent, title), out / "shape.png")
    save_figure(plot_convergence(history, title="convergence"), out / "convergence.png")
