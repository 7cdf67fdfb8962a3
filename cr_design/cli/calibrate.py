"""``cr-design calibrate LOG.jsonl --out calibration.json``: fit the model's friction (and more) to measurements.

Reads every ``measurement`` record of an experiment log (``hw measure``), fits mu (by default;
``--fit mu,offset,scale`` adds the winding offset and scale, ``E`` and ``mass`` need ``--gravity``)
by least squares on the measured points (`cr_design.calibration.fit`), prints each parameter
with its 95 % interval and the RMS point residual before and after, and writes the model
calibration file that ``simulate``, ``verify``, ``optimize``, ``build`` and ``hw wind`` take as
``--calibration``. A log without measurements, too few of them, or a parameter the data cannot
identify: one line, exit 2, nothing written.
"""

from __future__ import annotations

import sys

from cr_design.cli._common import positive_float
from cr_design.errors import InputError


def register(sub) -> None:
    p = sub.add_parser("calibrate", help="fit the model's friction (and winding offset/scale) to measured shapes",
                       description="Fit mu (and on request the winding offset and scale; E and the disc mass "
                                   "only with --gravity) to every measurement record of an experiment log by least "
                                   "squares on the measured points; print each parameter with its 95 %% interval and "
                                   "the RMS point residual before and after; write the model calibration file that "
                                   "simulate, verify, optimize, build and hw wind take as --calibration. Nothing is "
                                   "written when the log has no or too few measurements or a parameter cannot be "
                                   "identified (exit 2).")
    p.add_argument("log", help="experiment log (JSONL) with measurement records")
    p.add_argument("--out", required=True, metavar="FILE", help="calibration file to write (JSON)")
    p.add_argument("--fit", default="mu", metavar="LIST",
                   help="parameters to fit, comma-separated: mu, offset, scale, E, mass (default mu)")
    p.add_argument("--rigid-discs", choices=("yes", "no"),
                   help="model rigid discs in the fit (default: as each record's design says)")
    p.add_argument("--gravity", action="store_true",
                   help="the robot bent under its weight (-y in the photo); needed for E and mass")
    p.add_argument("--history", choices=("sequence", "branch"), default="sequence",
                   help="sequence (default): replay each robot's records in log order from the straight rod, so that "
                        "a measurement right after a reversal is modelled with the tendon sticking; branch: each "
                        "record alone on the slip branch of its direction")
    p.add_argument("--build-tolerance", metavar="D_MM,R_MM",
                   help="known build tolerances (+-, uniform) of every segment length and of R, mm, added to the "
                        "95 %% intervals (default: not covered; the file's fit.ci95_covers says what is)")
    p.add_argument("--resolution", type=positive_float("--resolution"), metavar="MM",
                   help="station spacing of the reduced model, mm (default: the model's)")
    p.add_argument("--json", metavar="PATH", help="write the calibration and fit statistics as JSON ('-' = stdout)")
    p.add_argument("--force", action="store_true", help="overwrite an existing --out file")
    p.set_defaults(func=run)


def run(args) -> int:
    from dataclasses import replace
    from pathlib import Path

    from cr_design.calibration.fit import FitSettings, fit_calibration, observations_from_records, parse_parameters
    from cr_design.cli._common import output_path
    from cr_design.explog import read_records
    from cr_design.progress import Progress

    names = parse_parameters(args.fit)  # the arguments' values first, then the files
    seg, rad = _tolerances(args.build_tolerance)
    out = output_path("--out", args.out)
    if out.exists() and not args.force:
        raise InputError(f"--out: {args.out!r} exists; pass --force to overwrite it")
    if args.json and args.json != "-":
        output_path("--json", args.json)
    rigid = None if args.rigid_discs is None else args.rigid_discs == "yes"
    settings = FitSettings(names, rigid_discs=rigid, gravity=args.gravity, resolution_mm=args.resolution,
                           history=args.history, segment_tolerance_mm=seg, radius_tolerance_mm=rad)
    obs = observations_from_records(read_records(args.log))
    with Progress(None, "calibrate", enabled=sys.stderr.isatty()) as bar:
        result = fit_calibration(obs, settings, on_evaluation=lambda n, rms: bar.update(1, f"RMS {rms:.3f} mm"))
    cal = result.calibration
    cal = replace(cal, fit={**cal.fit, "log": str(Path(args.log))})
    cal.save(out)
    if args.json:
        from cr_design.io import write_json

        write_json(args.json, {**cal.to_dict(), "rms_before_mm": result.rms_before_mm,
                               "rms_after_mm": result.rms_after_mm, "std": result.std})
    stream = sys.stderr if args.json == "-" else sys.stdout
    _summary(args.log, result, cal, stream)
    print(f"wrote {out}", file=stream)
    return 0


def _tolerances(text: str | None) -> tuple[float, float]:
    """(segment, R) tolerance of ``--build-tolerance D_MM,R_MM``, mm."""
    if text is None:
        return 0.0, 0.0
    parts = text.split(",")
    try:
        values = [float(v) for v in parts]
    except ValueError:
        values = []
    if len(values) != 2 or not all(0.0 <= v < 5.0 for v in values):
        raise InputError(f"--build-tolerance: expected D_MM,R_MM, two numbers in [0, 5) mm, got {text!r}")
    return values[0], values[1]


def _summary(log: str, result, cal, out) -> None:
    from cr_design.calibration import PARAMETERS

    st = cal.fit
    print(f"calibrated on {log}: {st['records']} measurements, {st['points']} points, directions "
          f"{', '.join(st['directions'])}, windings {', '.join(f'{w:g}' for w in st['windings_mm'])} mm"
          + (", rigid discs" if cal.rigid_discs else ""), file=out)
    for name in cal.fitted:
        short, unit = PARAMETERS[name]
        lo, hi = cal.ci95[name]
        u = f" {unit}" if unit else ""
        print(f"  {short:6s} = {getattr(cal, name):.4g}{u}   95 % interval [{lo:.4g}, {hi:.4g}]{u}", file=out)
    print(f"RMS point residual: {result.rms_before_mm:.3f} mm before, {result.rms_after_mm:.3f} mm after "
          f"({result.evaluations} model evaluations)", file=out)
    print(f"the intervals cover: {st.get('ci95_covers', 'residual variance')}", file=out)
