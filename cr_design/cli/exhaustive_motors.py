"""``cr-design exhaustive --motors K``: the certified optimum of a small several-motor grid.

Every body (segmentation, each tendon's side, end disc and crossings) and, per target, every
K-tuple of motor-grid windings is solved once (`cr_design.optimize.motor_exhaustive`); writes
DIR/design.json (the optimum with one pose per target, a design file ``simulate --pose`` and
``verify`` accept) and DIR/report.json (the objective, E per pose recomputed by ``simulate``,
bodies, solves, failed, wall_s). One process; no ``--resume`` (the grids it can finish take minutes).
"""

from __future__ import annotations

import time
from pathlib import Path

from cr_design.errors import InputError


def run_motors(args) -> int:
    """The several-motor branch of ``cr-design exhaustive`` (``args`` of its parser)."""
    from cr_design.cli.problem_args import check_out, crossing_settings
    from cr_design.io import design_to_dict, save_design, write_json
    from cr_design.metrics import error_percent_from_z, target_error
    from cr_design.models import simulate
    from cr_design.optimize import study_problem
    from cr_design.optimize.motor_exhaustive import certify
    from cr_design.optimize.motors import Body, motor_layout, pose_design
    from cr_design.targets import make_target

    if args.resume or args.scheduler or args.friction is not None:
        raise InputError("--motors: not with --resume, --scheduler or --friction (one process, frictionless)")
    if not args.target:
        raise InputError("--target: required (give the target specs, e.g. --target circle --target sine)")
    t0 = time.perf_counter()
    targets = list(args.target)
    problem = study_problem(args.study, targets if len(targets) > 1 else targets[0], n_segments=args.segments,
                            points=args.points, d_grid=args.d_grid, w_grid=args.w_grid, motors=args.motors,
                            **crossing_settings(args.crossings))
    out = Path(args.out or "exhaustive-out")
    check_out(out, args.force)
    best = certify(problem)
    body = Body(problem, motor_layout(problem, len(problem.targets)), best.genome)
    windings = [body.windings_mm(row) for row in body.w_genes]
    design = pose_design(problem, body.segments_mm, body.routes, windings, problem.targets)
    L, M = problem.length_mm, problem.points
    poses = []
    for k, spec in enumerate(problem.targets, start=1):
        err = target_error(simulate(design.at_pose(k)), make_target(spec, L), M)
        poses.append({"target": spec, "windings_mm": list(windings[k - 1]), "z_mm2": best.pose_z_mm2[k - 1],
                      "E_percent": error_percent_from_z(best.pose_z_mm2[k - 1], M, L),
                      "E_recomputed_percent": err.E_percent if err else None})
    wall = time.perf_counter() - t0
    out.mkdir(parents=True, exist_ok=True)
    save_design(out / "design.json", design)
    write_json(out / "report.json", {
        "schema_version": 1, "targets": list(problem.targets), "study": problem.study, "motors": problem.motors,
        "objective": problem.objective, "z_mm2": best.z_mm2,
        "E_percent": error_percent_from_z(sum(best.pose_z_mm2), len(poses) * M, L), "poses": poses,
        "bodies": best.bodies, "solves": best.solves, "failed": best.failed, "confirmed": best.confirmed,
        "batched_z_mm2": best.batched_z_mm2, "wall_s": wall,
        "design": design_to_dict(design), "problem": problem.to_dict(),
        "solver": "ReducedModel (cold start), every grid point; the best bodies' poses confirmed by simulate"})
    pose_E = ", ".join(f"{p['E_percent']:.3f}" for p in poses)
    print(f"exhaustive: {best.bodies} bodies x {best.solves // max(best.bodies, 1)} windings ({best.failed} of "
          f"{best.solves} solves failed, {best.confirmed} by simulate) in {wall:.1f} s; "
          f"optimum z = {best.z_mm2:.4g} mm^2 (batched alone {best.batched_z_mm2:.4g}), E per pose "
          f"{pose_E} %\nwrote {out}/design.json, report.json")
    return 0
