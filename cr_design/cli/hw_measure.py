"""``cr-design hw measure`` and ``cr-design hw report`` (registered into the ``hw`` group).

``hw measure DESIGN.json (--points CSV | --photo IMG) [--winding MM] [--pose K] [--target SPEC]
[--scale-mm MM] [--direction wind|release] [--log LOG] [--plot PNG]`` converts clicked points or
detected markers into the clamp frame, scores them against the target and the simulation at the same winding, appends a
``measurement`` record to the experiment log and plots it. ``hw report LOG [--plot PNG]`` prints
the E table of a log and plots measured vs simulated vs target per design and winding.

Every input is checked before anything is written: on bad input the log is untouched.
"""

from __future__ import annotations

import sys

from cr_design.cli._common import finite_float, positive_float, positive_int
from cr_design.design import DIRECTIONS


def register(hw_sub) -> None:
    """Add the measurement sub-commands to the ``hw`` sub-command group."""
    p = hw_sub.add_parser(
        "measure", help="score a prototype's shape from clicked points or a photo with markers",
        description="Convert measured points (a CSV of labelled pixel points, or coloured markers detected in a photo) "
                    "into the clamp frame, compute E against the target and against the simulation at the same "
                    "winding, and append the measurement to the experiment log.")
    p.add_argument("design", help="design file (JSON)")
    src = p.add_mutually_exclusive_group(required=True)
    src.add_argument("--points", metavar="CSV", help="CSV of pixel points: base, axis, scale_start, scale_end, p1..pM")
    src.add_argument("--photo", metavar="IMG", help="photo with coloured markers (red points, blue base, green axis, yellow scale)")
    p.add_argument("--winding", type=finite_float("--winding"), metavar="MM", help="winding at which it was measured (default: the design's or the pose's)")
    p.add_argument("--pose", type=positive_int("--pose"), metavar="K", help="pose K of a multi-pose design (its target and winding)")
    p.add_argument("--target", metavar="SPEC", help="target to score against (default: the pose's, or the published design's)")
    p.add_argument("--scale-mm", type=positive_float("--scale-mm"), metavar="MM", help="scale bar length (default: from the CSV or the photo's metadata)")
    p.add_argument("--mirror", action="store_true", help="the photo shows the robot from behind (flip y)")
    p.add_argument("--expect-points", type=positive_int("--expect-points"), metavar="M", help="number of point markers the photo must show")
    p.add_argument("--model", choices=("reduced", "exudyn"), default="reduced", help="model of the simulation to compare with (default reduced)")
    p.add_argument("--direction", choices=DIRECTIONS,
                   help="how the tendon last slid before the photo: wind (wound in) or release (paid out); default: "
                        "the direction of the log's last motion, else wind (matters with friction)")
    p.add_argument("--log", metavar="LOG", help="experiment log (JSONL) to append the measurement to")
    p.add_argument("--plot", metavar="PNG", help="plot measured vs simulated vs target")
    p.set_defaults(func=run_measure)

    r = hw_sub.add_parser("report", help="print the E table of an experiment log and plot its measurements",
                          description="Print every measurement of an experiment log (E vs target and vs simulation) and a "
                                      "summary per design and winding; records of other types are skipped.")
    r.add_argument("log", help="experiment log (JSONL)")
    r.add_argument("--plot", metavar="PNG", help="plot measured vs simulated vs target per design and winding")
    r.set_defaults(func=run_report)


def _check_plot_path(path: str | None) -> None:
    if path is None:
        return
    from pathlib import Path

    from cr_design.cli._common import output_path
    from cr_design.errors import InputError

    output_path("--plot", path)
    suffix = Path(path).suffix.lower().lstrip(".")
    if suffix not in ("png", "pdf", "svg", "jpg", "jpeg"):
        raise InputError(f"--plot: expected a .png, .pdf, .svg or .jpg file, got {path!r}")


def measure_direction(option: str | None, log: str | None) -> tuple[str, str]:
    """The winding direction of a measurement and where it came from.

    Returns:
        (direction, source): ``--direction`` (``"option"``), else the ``direction`` of the log's last
        motion record that moved (``"log"``; several motors: the one way all its moving motors slid),
        else ``"wind"`` (``"default"``).
    """
    if option is not None:
        return option, "option"
    if log is not None:
        from pathlib import Path

        from cr_design.explog import read_records

        if Path(log).is_file():
            from cr_design.explog import motion_motors

            moved = []  # a record of several motors counts when the motors that moved slid the same way
            for r in read_records(log):
                if isinstance(r, dict) and r.get("type") == "motion":
                    ways = {m["direction"] for m in motion_motors(r) if m["direction"] is not None}
                    if len(ways) == 1 and next(iter(ways)) in DIRECTIONS:
                        moved.append(next(iter(ways)))
            if moved:
                return moved[-1], "log"
    return "wind", "default"


def measure(args) -> tuple[object, dict]:
    """Everything ``hw measure`` computes, before anything is written: (Measurement, record)."""
    from cr_design.io import load_design
    from cr_design.measure.pipeline import measure_pixels, read_source
    from cr_design.measure.score import target_spec_for
    from cr_design.targets import make_target

    design = load_design(args.design)
    if args.pose is not None:
        design = design.at_pose(args.pose)
    if args.winding is not None:
        design.check_winding(args.winding, field_name="--winding")
        design = design.with_winding(args.winding)
    spec, pose = target_spec_for(design, args.design, args.pose, args.target)
    target = make_target(spec, design.length_mm) if spec else None
    if args.points:
        pix, source_file = read_source(points=args.points, expect_points=args.expect_points)
    else:
        pix, source_file = read_source(photo=args.photo, expect_points=args.expect_points)
    direction, direction_source = measure_direction(args.direction, args.log)
    m = measure_pixels(design, pix, target, args.scale_mm, args.mirror, args.model, source_file, direction=direction)
    record = {**m.to_record(str(args.design), pose), "direction": direction, "direction_source": direction_source}
    return m, record


def run_measure(args) -> int:
    from cr_design.plotting import save_figure
    from cr_design.explog import append_record

    _check_plot_path(args.plot)
    m, record = measure(args)
    if args.log:
        record = append_record(args.log, record)
    d = m.design
    print(f"measured {args.design} at w = {m.winding_mm:g} mm ({record['direction']}): M = {m.points} points from {m.source} "
          f"{args.points or args.photo} (L = {d.length_mm:g} mm)")
    if m.E_target_percent is not None:
        print(f"E vs target {m.target_spec}: {m.E_target_percent:.2f} %")
    else:
        print("E vs target: - (no target known; pass --target SPEC)")
    sim = m.simulation
    if m.E_simulation_percent is not None:
        print(f"E vs simulation ({sim['model']}): {m.E_simulation_percent:.2f} %")
    else:
        print(f"E vs simulation: - ({sim.get('model', '?')} did not converge: {sim.get('message', '')})", file=sys.stderr)
    if args.log:
        print(f"logged to {args.log}")
    if args.plot:
        from cr_design.plotting.measurement import plot_measurement

        save_figure(plot_measurement(record), args.plot)
        print(f"wrote {args.plot}")
    return 0


def run_report(args) -> int:
    from cr_design.plotting import save_figure
    from cr_design.errors import InputError
    from cr_design.explog import read_records
    from cr_design.measure.report import format_table, group_records, report_rows

    _check_plot_path(args.plot)
    records = read_records(args.log)
    rows = report_rows(records)
    others = len(records) - len(rows)
    if not rows:
        if args.plot:
            raise InputError(f"log: {args.log} has no measurement records ({others} of other types); nothing to plot")
        print(f"{args.log}: no measurement records ({others} of other types)")
        return 0
    print(f"{args.log}: {len(rows)} measurements, {others} other records")
    print(format_table(rows))
    if args.plot:
        from cr_design.plotting.measurement import plot_report

        save_figure(plot_report(group_records(records)), args.plot)
        print(f"wrote {args.plot}")
    return 0
