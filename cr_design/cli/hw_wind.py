"""``cr-design hw wind DESIGN [--pose K | --winding MM | --windings W0,W1,...] --port PORT``
(registered into the ``hw`` group).

A design of one motor winds it as it always did (one ``motion`` record of one winding). A design
of K motors (``tendons`` with motors 0..K-1) winds every motor to its winding of the design or
of pose K, together, on a controller with at least K motors (channel k = motor k); each motor's
winding is checked against its own limit (the path length of its tendons) and the configured
range before the port is opened, and the record holds one winding and count per motor. Pulley
calibrations are per motor (``hw calibrate --motor M`` writes the motor into the file).
"""

from __future__ import annotations

import sys

from cr_design.cli._common import finite_float, positive_int
from cr_design.errors import InputError


def register(hw_sub) -> None:
    """Add ``wind`` to the ``hw`` sub-command group."""
    from cr_design.cli.hw_common import add_motion_options, port_parser

    q = port_parser(hw_sub, "wind", "wind the tendons to a design's windings",
                    "Wind the tendon (each motor of a multi-motor design) to the design's winding (or --winding / "
                    "--windings, or pose --pose) and log the motion. A winding beyond its motor's limit (|w| < l0 "
                    "of each of its tendons) or the configured range is refused before the port is opened.")
    q.add_argument("design", help="design file (JSON)")
    q.add_argument("--winding", type=finite_float("--winding"), metavar="MM", help="winding w, mm (default: the design's)")
    q.add_argument("--windings", type=_windings, metavar="W0,W1,...",
                   help="one winding per motor, mm, of a multi-motor design (default: the design's)")
    q.add_argument("--pose", type=positive_int("--pose"), metavar="K", help="wind to pose K (1-based) of a multi-pose design")
    q.add_argument("--calibration", action="append", metavar="FILE",
                   help="calibration file: a pulley's (hw calibrate [--motor M]; default 5 mm pulley, 2987.76 counts/rev; "
                        "one per motor) and/or the model's (cr-design calibrate: the winding offset and scale turn the "
                        "design's winding into the one commanded); repeat for several")
    q.add_argument("--min-winding", type=finite_float("--min-winding"), metavar="MM", help="refuse windings below this, mm")
    q.add_argument("--max-winding", type=finite_float("--max-winding"), metavar="MM", help="refuse windings above this, mm")
    add_motion_options(q)
    q.set_defaults(func=run_wind)


def _windings(text: str) -> tuple[float, ...]:
    """An argparse type: comma-separated finite windings, mm."""
    import argparse

    parse = finite_float("--windings")
    parts = [t.strip() for t in text.split(",")]
    if not all(parts):
        raise argparse.ArgumentTypeError(f"--windings must be comma-separated windings in mm (W0,W1,...), got {text!r}")
    return tuple(parse(t) for t in parts)


def run_wind(args) -> int:
    from cr_design.io import load_design

    design = load_design(args.design)
    given = [name for name in ("pose", "winding", "windings") if getattr(args, name) is not None]
    if len(given) > 1:
        raise InputError(f"--{given[0]}: give one of --pose, --winding, --windings, not {' and '.join('--' + g for g in given)}")
    k = design.n_motors
    if k == 1 and args.windings is not None and len(args.windings) != 1:
        raise InputError(f"--windings: this design has 1 motor, got {len(args.windings)} windings (or give --winding)")
    if k > 1 and args.winding is not None:
        raise InputError(f"--winding: this design has {k} motors; give --windings W0,...,W{k - 1}")
    if args.pose is not None:
        design = design.at_pose(args.pose)
    if args.log is not None:
        from cr_design.cli._common import output_path

        output_path("--log", args.log)
    if k == 1:
        winding = args.winding if args.windings is None else args.windings[0]
        return _wind_one(args, design, winding)
    return _wind_motors(args, design)


def _wind_one(args, design, winding: float | None) -> int:
    from cr_design.calibration import load_motor_calibrations
    from cr_design.cli.hw_common import controller, fail, progress, sigterm_as_interrupt
    from cr_design.hardware.driver import HardwareError
    from cr_design.hardware.limits import WindingLimits
    from cr_design.hardware.motion import move_winding
    from cr_design.hardware.procedures import plan_wind

    (pulley,), model_cal = load_motor_calibrations(args.calibration, 1)
    plan = plan_wind(design, pulley, model_cal, winding_mm=winding, pose=args.pose,
                     limits=WindingLimits(args.min_winding, args.max_winding), design_file=str(args.design))
    try:
        with sigterm_as_interrupt(), controller(args) as ctl:
            start = ctl.status().position_counts
            bar, on_status = progress(plan.target_counts, start)
            with bar:
                res = move_winding(ctl, plan.calibration, plan.winding_mm, limits_counts=plan.limits_counts,
                                   timeout_s=args.timeout, log=args.log, record=plan.record, on_status=on_status)
    except HardwareError as exc:
        return fail(exc)
    winding, model_winding = plan.winding_mm, plan.model_winding_mm
    print(f"wound to w = {res.reached_winding_mm:.3f} mm (commanded {winding:g} mm, {res.reached_counts} of "
          f"{res.commanded_counts} counts) in {res.duration_s:.2f} s"
          + (f"; the calibrated model's winding is {model_winding:g} mm" if winding != model_winding else ""))
    return 0


def _wind_motors(args, design) -> int:
    from cr_design.calibration import load_motor_calibrations
    from cr_design.cli.hw_common import controller, fail, sigterm_as_interrupt
    from cr_design.hardware.driver import HardwareError
    from cr_design.hardware.limits import WindingLimits
    from cr_design.hardware.motion import move_windings
    from cr_design.hardware.procedures import plan_wind_motors
    from cr_design.progress import Progress

    k = design.n_motors
    if args.windings is not None and len(args.windings) != k:
        raise InputError(f"--windings: this design has {k} motors, got {len(args.windings)} windings")
    pulleys, model_cal = load_motor_calibrations(args.calibration, k)
    plan = plan_wind_motors(design, pulleys, model_cal, windings_mm=args.windings, pose=args.pose,
                            limits=WindingLimits(args.min_winding, args.max_winding), design_file=str(args.design))
    try:
        with sigterm_as_interrupt(), controller(args) as ctl:
            ctl.require_motors(k)
            starts = [ctl.status(m).position_counts for m in range(k)]
            left = [max(1, abs(t - s)) for t, s in zip(plan.target_counts, starts)]
            bar = Progress(sum(left), "wind", enabled=sys.stderr.isatty())
            done = [0] * k

            def on_status(m: int, st) -> None:
                done[m] = min(left[m], abs(st.position_counts - starts[m]))
                bar.update(sum(done) - bar.count, f"motor {m}: {st.position_counts} counts")

            with bar:
                res = move_windings(ctl, plan.calibrations, plan.windings_mm, limits_counts=plan.limits_counts,
                                    timeout_s=args.timeout, log=args.log, record=plan.record, on_status=on_status)
    except HardwareError as exc:
        return fail(exc)
    for m, (r, model_w) in enumerate(zip(res, plan.model_windings_mm)):
        print(f"motor {m}: wound to w = {r.reached_winding_mm:.3f} mm (commanded {r.commanded_winding_mm:g} mm, "
              f"{r.reached_counts} of {r.commanded_counts} counts)"
              + (f"; the calibrated model's winding is {model_w:g} mm" if model_w != r.commanded_winding_mm else ""))
    print(f"{k} motors in {res[0].duration_s:.2f} s")
    return 0
