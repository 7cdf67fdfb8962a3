"""``cr-design build DESIGN.json --out DIR [--cad]``: the build sheet (Markdown), the 1:1 drawing (SVG, PDF)
and, with ``--cad``, the printable parts (STEP, STL, a 3MF plate, PNGs; the ``cad`` extra)."""

from __future__ import annotations

from cr_design.cli._common import add_calibration_argument, non_negative_float, positive_int
from cr_design.cli.robustness import add_uncertainty_arguments


def register(sub) -> None:
    p = sub.add_parser(
        "build", help="write the build sheet and the 1:1 drawing of a design",
        description="Write DIR/build_sheet.md (disc positions, crossing holes, tendon cut lengths, pulley turns and "
                    "encoder counts), DIR/rod.svg and DIR/rod.pdf (1:1 drawing with a 100 mm scale bar) and "
                    "DIR/design.json. With --cad also DIR/cad/: a STEP and an STL per printed part (rod, disc, tip "
                    "fixture, base fixture, pulley), one 3MF print plate and isometric PNGs (needs the cad extra). "
                    "A non-empty DIR is refused unless --force.")
    p.add_argument("design", help="design file (JSON)")
    p.add_argument("--out", required=True, metavar="DIR", help="output folder")
    p.add_argument("--pose", type=positive_int("--pose"), metavar="K", help="only pose K of a multi-pose design (default: all)")
    p.add_argument("--force", action="store_true", help="overwrite the build files in a non-empty DIR")
    p.add_argument("--cad", action="store_true",
                   help="also write the printable parts into DIR/cad (pip install 'cr-design[cad]')")
    p.add_argument("--format", metavar="LIST", help="with --cad: which of step,stl,3mf to write (default: all three)")
    add_calibration_argument(p, pulley=True)
    p.add_argument("--lead-mm", type=non_negative_float("--lead-mm"), default=150.0, metavar="MM",
                   help="tendon from the base disc to the pulley (default 150)")
    p.add_argument("--anchor-mm", type=non_negative_float("--anchor-mm"), default=30.0, metavar="MM",
                   help="tendon for the knots at tip and pulley (default 30)")
    p.add_argument("--target", metavar="SPEC",
                   help="with an uncertainty: the target of the tolerance section (default: the published design's)")
    add_uncertainty_arguments(p, samples=False)
    p.add_argument("--clamp-mm", type=non_negative_float("--clamp-mm"), default=15.0, metavar="MM",
                   help="rod length held in the clamp (default 15)")
    p.set_defaults(func=run)


def run(args) -> int:
    from dataclasses import replace
    from pathlib import Path

    from cr_design.buildsheet import CONTENTS, BuildSettings, build_sheet, write_build
    from cr_design.errors import InputError
    from cr_design.io import check_out_dir, load_design
    from cr_design.measure.score import published_target

    from cr_design.calibration import apply_calibration, load_calibration_files

    formats = None
    if args.format is not None and not args.cad:
        raise InputError("--format: needs --cad")
    if args.cad:
        from cr_design.cad import require
        from cr_design.cad.export import parse_formats

        formats = parse_formats(args.format if args.format is not None else "step,stl,3mf")
        require()
    design = load_design(args.design)
    check_out_dir(args.out, args.force, CONTENTS)
    cal, model_cal = load_calibration_files(args.calibration)
    target = None if design.poses else published_target(design, args.design)
    source = None
    if args.calibration:
        source = "calibration " + ", ".join(args.calibration)
        if cal is None:
            source += " (pulley defaults)"
    if model_cal is not None and model_cal.maps_winding:
        source += (f"; windings are the commanded ones, w = (w_model - {model_cal.winding_offset_mm:g}) / "
                   f"{model_cal.winding_scale:g}")
    design = apply_calibration(design, model_cal)
    command = model_cal.commanded_winding_mm if model_cal is not None else None
    settings = BuildSettings(lead_mm=args.lead_mm, anchor_mm=args.anchor_mm, clamp_mm=args.clamp_mm,
                             hole_diameter_mm=design.build.tendon_hole_mm)
    sheet = build_sheet(design, Path(args.design).stem, settings, cal, args.pose, calibration_source=source,
                        target=target, command=command)
    if args.uncertainty or args.tolerance or args.friction_range:
        sheet = _with_tolerances(sheet, design, args, target)
    cad_paths: list = []
    if args.cad:
        rows = _write_cad(design, sheet, args.out, formats, cad_paths)
        sheet = replace(sheet, parts=tuple(rows))
    paths = write_build(sheet, args.out, force=True) + cad_paths  # the folder was checked above
    print(f"build sheet of {args.design}: L = {design.length_mm:g} mm, {design.n_segments + 1} discs, "
          f"tendons {sheet.main_cut_mm:.0f} / {sheet.antagonist_cut_mm:.0f} mm")
    for row in sheet.windings:
        print(f"  {row.label}: w = {row.winding_mm:.3f} mm = {row.turns:.4f} turns = {row.counts} counts")
    if sheet.tolerances is not None:
        a = sheet.tolerances
        what = ("no ranking: " + a.note) if a.parameter is None else (
            f"most important {a.parameter} (given {a.given:g}; " +
            (a.note if a.needed is None else f"loosest that keeps P95 <= 1.5 x nominal E: {a.needed:.3g}") + ")")
        print(f"  tolerances: {what}")
    for p in paths:
        print(f"wrote {p}")
    return 0


def _with_tolerances(sheet, design, args, published):
    """The sheet with its section "Tolerances that matter" (``--tolerance``, ``--uncertainty``)."""
    from dataclasses import replace

    from cr_design.buildsheet.tolerances import tolerance_advice
    from cr_design.cli.robustness import uncertainty_from_args
    from cr_design.errors import InputError
    from cr_design.targets import make_target

    spec = args.target or published
    if spec is None:
        raise InputError("--target: the tolerance section needs the design's target (this design is not a published one)")
    if design.poses:
        raise InputError("--tolerance/--uncertainty: a multi-pose design; give one pose's design")
    unc = uncertainty_from_args(args, design)
    given = [f"--{k.replace('_', '-')} {v}" for k, v in (("uncertainty", args.uncertainty),
                                                       ("friction_range", args.friction_range),
                                                       ("tolerance", args.tolerance)) if v]
    advice = tolerance_advice(design, make_target(spec, design.length_mm), unc, seed=args.seed)
    return replace(sheet, tolerances=advice, tolerance_source=f"{' '.join(given)} (target {spec})")


def _write_cad(design, sheet, out, formats, written: list) -> list:
    """Make and write the printed parts, one progress line per part on stderr; returns the sheet's rows."""
    import sys
    import time

    from cr_design.cad.export import write_parts
    from cr_design.cad.parts import make_parts, tendon_paths

    clamp, radius = sheet.settings.clamp_mm, sheet.pulley_radius_mm
    t0 = time.perf_counter()
    parts = make_parts(design, clamp_mm=clamp, pulley_radius_mm=radius)
    made = time.perf_counter() - t0

    def progress(part, paths) -> None:
        nonlocal t0
        what = f"{part.name} x {part.quantity}" if part is not None else "print plate and assembly"
        names = ", ".join(p.name for p in paths)
        print(f"cad: {what}: {names} ({made + time.perf_counter() - t0:.1f} s)", file=sys.stderr, flush=True)
        written.extend(paths)

    paths = tendon_paths(design, clamp, radius)  # main and antagonist; several tendons: one per route
    t0 = time.perf_counter()
    return write_parts(parts, out, formats, on_file=progress,
                       assembly_extras=list(zip(paths, ("#1f77b4", "#9467bd", "#ff7f0e", "#17becf"))))
