"""``cr-design exhaustive``: the certified optimum of a study's grid (every grid point evaluated).

Writes DIR/design.json (the optimum, a design file ``simulate`` and ``verify`` accept),
DIR/report.json (``E_percent``, ``z_mm2``, ``evaluated``, ``failed``, ``wall_s``, the ten best
points, and the optimum's E recomputed by a cold single-design solve), DIR/shape.png, DIR/run.json
(the problem) and DIR/units/ (one file per finished unit of work, so that ``--resume DIR``
continues a killed run). An existing folder with files in it is never overwritten without ``--force``.
"""

from __future__ import annotations

import time
from pathlib import Path

from cr_design.cli._common import announce_first_compile, positive_int
from cr_design.cli.problem_args import check_out, crossing_settings, crossings, friction_coefficient, grid
from cr_design.errors import InputError


def register(subparsers) -> None:
    p = subparsers.add_parser("exhaustive", help="evaluate every grid point of a study: the certified optimum",
                              description=__doc__.splitlines()[0].replace("``", ""))
    p.add_argument("--target", action="append", metavar="SPEC",
                   help="target spec (one target; several only with --motors K >= 2)")
    p.add_argument("--motors", type=positive_int("--motors"), default=1, metavar="K",
                   help="motors (1..4, one tendon each; with 2..4: every body and every K-tuple of windings per "
                        "target on one CPU, cr_design.optimize.motor_exhaustive; small grids only); default 1")
    p.add_argument("--study", default="plain", help="plain | penetration-1 | penetration-2 (default plain)")
    p.add_argument("--crossings", type=crossings, default="auto", metavar="SPEC",
                   help="auto (the study's) | none | free | free:K (every placement of K crossings) | 2,4")
    p.add_argument("--segments", type=positive_int("--segments"), metavar="N", help="number of segments N")
    p.add_argument("--points", type=positive_int("--points"), metavar="M",
                   help="representative points M (default: the study's)")
    p.add_argument("--d-grid", type=grid("--d-grid"), metavar="MIN:MAX:STEP", help="segment-length grid, mm")
    p.add_argument("--w-grid", type=grid("--w-grid"), metavar="MIN:MAX:STEP", help="winding grid, mm")
    p.add_argument("--friction", type=float, metavar="MU",
                   help="every grid point under capstan friction mu (0..1) (default 0)")
    p.add_argument("--direction", metavar="DIR", help="with --friction: the slip branch, wind (default) or release")
    p.add_argument("--base-design", metavar="FILE",
                   help="design file whose rod, discs (R, thickness, rigidity) and tendon every grid point takes "
                        "(as optimize --base-design)")
    p.add_argument("--workers", type=positive_int("--workers"), metavar="K", help="local processes (default: all CPUs)")
    p.add_argument("--scheduler", metavar="ADDRESS", help="Dask scheduler address (tcp://host:8786)")
    p.add_argument("--chunk", type=positive_int("--chunk"), default=500, metavar="S",
                   help="segmentations per unit of work (default 500)")
    p.add_argument("--out", metavar="DIR", help="output folder (default exhaustive-out)")
    p.add_argument("--resume", metavar="DIR", help="continue the run in DIR (its finished units are kept)")
    p.add_argument("--force", action="store_true", help="overwrite an existing output folder")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def _problem(args):
    from cr_design.optimize import study_problem

    if not args.target:
        raise InputError("--target: required (give one target spec, e.g. --target circle)")
    if len(args.target) > 1:
        raise InputError("--target: one target (several only with --motors K >= 2)")
    friction = {}
    if args.direction is not None and args.friction is None:
        raise InputError("--direction: only with --friction")
    if args.friction is not None:
        from cr_design.design import check_direction

        friction = {"friction_coefficient": friction_coefficient(args.friction),
                    "direction": check_direction(args.direction or "wind", "--direction")}
    hardware = {}
    if args.base_design:
        from cr_design.io import load_design

        base = load_design(args.base_design)
        hardware = {"rod": base.rod, "disc_template": base.discs, "tendon": base.tendon,
                    "radius_mm": base.discs.radius_mm}
    return study_problem(args.study, args.target[0], n_segments=args.segments, points=args.points, d_grid=args.d_grid,
                         w_grid=args.w_grid, **crossing_settings(args.crossings), **friction, **hardware)


def _start(args):
    """(problem, chunk, out) of a new or resumed run; writes DIR/run.json for a new one."""
    from cr_design.io import write_json
    from cr_design.reading import read_json
    from cr_design.optimize.problem import problem_from_dict

    if args.resume:
        if args.target:
            raise InputError("--resume: the run's target comes from DIR/run.json; do not give --target")
        out = Path(args.resume)
        if args.out and Path(args.out).resolve() != out.resolve():
            raise InputError("--out: a resumed run writes into its own folder; leave --out out or give the same DIR")
        if not (out / "run.json").is_file():
            raise InputError(f"--resume: {str(out)!r} has no run.json (not a folder written by cr-design exhaustive)")
        run_obj = read_json(out / "run.json", "run.json")
        try:
            return problem_from_dict(run_obj["problem"]), int(run_obj["chunk"]), out
        except (KeyError, TypeError, ValueError):
            raise InputError(f"--resume: {str(out / 'run.json')!r} is not a run file of cr-design exhaustive") from None
    problem = _problem(args)
    out = Path(args.out or "exhaustive-out")
    check_out(out, args.force)
    (out / "units").mkdir(parents=True, exist_ok=True)
    write_json(out / "run.json", {"schema_version": 1, "problem": problem.to_dict(), "chunk": args.chunk})
    return problem, args.chunk, out


def _done(out: Path, todo: list) -> dict:
    """The finished units in DIR/units (a file that does not parse or does not fit is done again)."""
    import json

    from cr_design.optimize.exhaustive import UnitResult

    done = {}
    for u in todo:
        f = out / "units" / f"{u.index:05d}.json"
        if f.is_file():
            try:
                r = UnitResult.from_dict(json.loads(f.read_text()))
            except (ValueError, KeyError, TypeError):
                continue
            if r.index == u.index:
                done[u.index] = r
    return done


def run(args) -> int:
    from cr_design.io import write_json
    from cr_design.metrics import error_percent_from_z
    from cr_design.optimize import exhaustive as ex
    from cr_design.progress import Progress

    if args.motors > 1:  # several motors: their own certified search (cr_design.cli.exhaustive_motors)
        from cr_design.cli.exhaustive_motors import run_motors

        return run_motors(args)
    t0 = time.perf_counter()
    problem, chunk, out = _start(args)
    announce_first_compile()
    units = ex.units(problem, chunk)
    (out / "units").mkdir(parents=True, exist_ok=True)
    done = _done(out, units)
    todo = [u for u in units if u.index not in done]
    n_w = problem.w_grid.size
    total = ex.grid_size(problem)
    with Progress(total, "exhaustive", enabled=not args.no_progress) as bar:
        bar.update(sum(r.evaluated for r in done.values()))
        with _executor(args) as (executor, _):
            for r in _results(executor, problem, todo):
                write_json(out / "units" / f"{r.index:05d}.json", r.to_dict())
                done[r.index] = r
                best = ex.merge(list(done.values()))[2]
                text = f"best E {error_percent_from_z(best[0].z_mm2, problem.points, problem.length_mm):.3f} %" if best else ""
                bar.update(r.evaluated, text)
    evaluated, failed, best = ex.merge([done[u.index] for u in units])
    if not best:
        raise InputError("--target: no grid point has an equilibrium (every solve failed)")
    wall = time.perf_counter() - t0
    report, design = _report(problem, best, evaluated, failed, total, wall, n_w, len(todo), len(units))
    from cr_design.io import save_design

    save_design(out / "design.json", design)
    write_json(out / "report.json", report)
    _plot(out, problem, design, report["E_percent"])
    print(f"exhaustive: {evaluated} grid points ({failed} failed) in {wall:.1f} s; optimum E = {report['E_percent']:.4f} % "
          f"(z = {report['z_mm2']:.4g} mm^2), recomputed {report['E_recomputed_percent']:.4f} %: "
          f"d = {' '.join(f'{v:g}' for v in design.segments_mm)}, crossings {list(design.crossings)}, "
          f"w = {report['w_grid_value']:g} (the paper's w; winding {design.winding_mm:.4g} mm)\n"
          f"wrote {out}/design.json, report.json, shape.png")
    return 0


def _results(executor, problem, todo):
    """Each unit's result as it is done: in this process one unit at a time (so that the bar moves
    and each unit is written before the next starts), else as the workers finish them."""
    from concurrent.futures import as_completed

    from cr_design.optimize import exhaustive as ex
    from cr_design.optimize.parallel import InlineExecutor

    if isinstance(executor, InlineExecutor):
        yield from (ex.evaluate_unit(problem, u) for u in todo)
        return
    futures = [executor.submit(ex.evaluate_unit, problem, u) for u in todo]
    for f in as_completed(futures):
        yield f.result()


def _executor(args):
    from cr_design.optimize.parallel import dask_executor, local_executor

    return dask_executor(args.scheduler) if args.scheduler else local_executor(args.workers, batched=True)


def _point_design(problem, p):
    d = problem.base_design(p.k, p.crossings if problem.crossings == "free" else ())
    return d.with_winding(problem.winding_mm(d, problem.w_grid.value(p.w_index)))


def _report(problem, best, evaluated, failed, total, wall, n_w, ran, n_units):
    """report.json and the optimum's design; the optimum's E recomputed by a cold single-design solve."""
    from cr_design.io import design_to_dict
    from cr_design.metrics import error_percent_from_z, target_error
    from cr_design.models import ReducedConfig, ReducedModel
    from cr_design.targets import make_target

    L, M = problem.length_mm, problem.points
    rows = []
    for p in best:
        d = _point_design(problem, p)
        rows.append({"segments_mm": list(d.segments_mm), "crossings": list(d.crossings),
                     "w_grid_value": problem.w_grid.value(p.w_index), "winding_mm": d.winding_mm,
                     "z_mm2": p.z_mm2, "E_percent": error_percent_from_z(p.z_mm2, M, L)})
    design = _point_design(problem, best[0])
    shape = ReducedModel(ReducedConfig(warm_start=False)).solve(design, direction=problem.direction)
    err = target_error(shape, make_target(problem.target, L), M)
    report = {
        "schema_version": 1, "target": problem.target, "study": problem.study,
        "E_percent": rows[0]["E_percent"], "z_mm2": best[0].z_mm2,
        "E_recomputed_percent": err.E_percent if err else None,
        "w_grid_value": rows[0]["w_grid_value"], "winding_mm": design.winding_mm,
        "evaluated": evaluated, "failed": failed, "grid_points": total, "windings": n_w,
        "wall_s": wall, "units": n_units, "units_run": ran,
        "best": rows, "design": design_to_dict(design), "problem": problem.to_dict(),
        "solver": "batched (cr_design.models.batch), recomputed with ReducedModel (cold start)",
    }
    return report, design


def _plot(out: Path, problem, design, e_percent: float) -> None:
    from cr_design.cli._common import save_figure
    from cr_design.models import simulate
    from cr_design.plotting.optimization import plot_optimized
    from cr_design.targets import make_target

    target = make_target(problem.target, problem.length_mm)
    fig = plot_optimized([simulate(design)], [target], problem.points, [e_percent],
                         f"{problem.target}, grid optimum: E = {e_percent:.3f} %")
    save_figure(fig, out / "shape.png")
