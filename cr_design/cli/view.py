"""``cr-design view DESIGN.json --out view.html``: an interactive page with a winding slider."""

from __future__ import annotations

import sys
from pathlib import Path

from cr_design.cli._common import output_path, positive_float, positive_int
from cr_design.cli.simulate import parse_sweeps, sweeps_values
from cr_design.errors import InputError


def register(sub) -> None:
    p = sub.add_parser(
        "view", help="interactive HTML page: the shape over a winding sweep, with a slider",
        description="Solve a sweep of windings with the reduced model and write one self-contained HTML "
                    "page (no network access: data and script inline) with a winding slider: rod, discs "
                    "and tendon to scale, the target, E and the tension at each winding.")
    p.add_argument("design", help="design file (JSON)")
    p.add_argument("--out", required=True, metavar="HTML", help="the page to write")
    p.add_argument("--target", metavar="SPEC",
                   help="target to draw and score (E of Eq. 6); default: the first pose's target, if any")
    p.add_argument("--sweep", type=parse_sweeps, metavar="START:STOP:STEP[,...]",
                   help="windings, mm (default: 0 to 1.25 x the design's winding in round steps); several "
                        "runs are a path that the slider walks in order, e.g. 0:40:1,40:0:-1 winds and "
                        "releases (with friction: the hysteresis loop, each piece's tension shown)")
    p.add_argument("--points", type=positive_int("--points"), default=6, metavar="M",
                   help="representative points M for E (default 6)")
    p.add_argument("--resolution", type=positive_float("--resolution"), metavar="MM",
                   help="station spacing of the reduced model, mm (default: the model's)")
    p.add_argument("--gravity", action="store_true", help="include the weight of the rod and the discs (-y)")
    p.set_defaults(func=run)


def _windings(design, sweep):
    """(windings, path): one run ordered from the winding nearest 0 outwards (continuation order);
    several runs in their order, a path."""
    from cr_design.viewer import default_windings

    if sweep is None:
        return default_windings(design), False
    ws = sweeps_values(sweep)
    for w in ws:
        design.check_winding(float(w), field_name="--sweep")
    if len(sweep) > 1:
        return ws, True
    return (ws if abs(ws[0]) <= abs(ws[-1]) else ws[::-1].copy()), False


def run(args) -> int:
    from cr_design.io import load_design, write_text_atomic
    from cr_design.models import get_model
    from cr_design.viewer import view_page

    design = load_design(args.design)
    if design.n_motors > 1:  # one slider per motor over a grid
        from cr_design.cli.view_motors import run_motors

        return run_motors(args, design)
    out = output_path("--out", args.out)
    spec = args.target or (design.poses[0].target if design.poses else None)
    target = None
    if spec is not None:
        from cr_design.targets import make_target

        target = make_target(spec, design.length_mm)
    ws, path = _windings(design, args.sweep)
    kwargs = {"gravity": True} if args.gravity else {}
    if args.resolution is not None:
        kwargs["resolution_mm"] = args.resolution
    from cr_design.models.batch.shapes import sweep_or_model

    shapes = sweep_or_model(get_model("reduced", **kwargs), design, ws)  # batched where it applies
    bad = [s for s in shapes if not s.converged]
    if len(bad) == len(shapes):
        print(f"cr-design: view: no winding converged ({bad[0].message})", file=sys.stderr)
        return 1
    if bad:
        print(f"cr-design: view: left out {len(bad)} of {len(shapes)} windings that did not converge "
              f"(w = {bad[0].winding_mm:g} mm: {bad[0].message})", file=sys.stderr)
    page = view_page(design, shapes, target, args.points, title=Path(args.design).name, path=path)
    if out.parent and not out.parent.exists():
        out.parent.mkdir(parents=True, exist_ok=True)
    write_text_atomic(out, page)
    ok = [s for s in shapes if s.converged]
    print(f"wrote {out}: {len(ok)} windings {min(s.winding_mm for s in ok):g}..{max(s.winding_mm for s in ok):g} mm"
          + (" along the path" if path else "")
          + (f", target {spec}" if spec else "") + f", {len(page) / 1024:.0f} KiB")
    return 0


__all__ = ["register", "run"]
