"""``cr-design verify DESIGN.json``: check the reduced model's shape with the Exudyn model."""

from __future__ import annotations

import math
import sys

from cr_design.cli._common import (add_calibration_argument, finite_float, load_run_design, positive_float,
                                   positive_int)
from cr_design.design import DIRECTIONS
from cr_design.models.exudyn.config import STARTS


def register(sub) -> None:
    p = sub.add_parser(
        "verify", help="compare the reduced model with the high-fidelity Exudyn model",
        description="Solve DESIGN.json with the reduced model and with the Exudyn ANCF model (warm-started "
                    "from it, or with --start straight from the straight rod, independently of it); print the "
                    "largest centreline distance at equal arc length (% of L), the tip distance, the tension "
                    "difference and the verdict. Exit code 1 when they disagree beyond the tolerance or a "
                    "model fails.")
    p.add_argument("design", help="design file (JSON)")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--winding", type=finite_float("--winding"), metavar="MM", help="winding w in mm (default: the design's)")
    g.add_argument("--pose", type=positive_int("--pose"), metavar="K", help="use the winding of pose K (1-based)")
    p.add_argument("--tolerance", type=positive_float("--tolerance"), default=0.5, metavar="PCT",
                   help="largest allowed centreline distance, %% of L (default 0.5)")
    p.add_argument("--gravity", action="store_true", help="include the weight of the rod and the discs (-y)")
    p.add_argument("--direction", choices=DIRECTIONS, default="wind",
                   help="with friction (the design's tendon.friction_coefficient): the slip branch, wind "
                        "(tendon slides toward the motor, default) or release (toward the tip)")
    p.add_argument("--resolution", type=positive_float("--resolution"), metavar="MM",
                   help="station spacing of the reduced model, mm (default: the model's)")
    p.add_argument("--element-length", type=positive_float("--element-length"), metavar="MM",
                   help="largest ANCF element length of the Exudyn model, mm (default 5)")
    p.add_argument("--start", choices=STARTS, default="reduced",
                   help="where the Exudyn solve starts: reduced (warm from the reduced shape, default) or "
                        "straight (load steps from the straight rod, nothing taken from the reduced model)")
    p.add_argument("--plot", metavar="PNG", help="overlay both shapes with discs and tendon, and the distance along s")
    p.add_argument("--json", metavar="PATH", help="write the comparison and both shapes as JSON ('-' = stdout)")
    add_calibration_argument(p)
    p.set_defaults(func=run)


def run(args) -> int:
    from cr_design.io import write_json
    from cr_design.verify import comparison_to_dict, verify

    design = load_run_design(args)
    reduced = {"resolution_mm": args.resolution} if args.resolution is not None else {}
    exudyn = {"element_length_mm": args.element_length} if args.element_length is not None else {}
    c = verify(design, args.tolerance, gravity=args.gravity, reduced_options=reduced, exudyn_options=exudyn,
               direction=args.direction, start=args.start)
    if args.json:
        doc = comparison_to_dict(c)
        doc["design"] = args.design
        write_json(args.json, doc)
    if args.plot:
        from cr_design.cli._common import save_figure
        from cr_design.plotting.verify import plot_verification

        save_figure(plot_verification(c, title=args.design), args.plot)
    out = sys.stderr if args.json == "-" else sys.stdout
    _summary(args.design, c, out)
    return 0 if c.agree else 1


def _summary(name: str, c, out) -> None:
    r, e = c.reference, c.other
    print(f"design        {name}", file=out)
    ws = tuple(r.design.windings_mm)
    if len(ws) > 1:  # several motors: every motor's winding
        print(f"winding       {' '.join(f'{w:g}' for w in ws)} mm (one per motor), L = {r.length_mm:g} mm", file=out)
    else:
        print(f"winding       {r.winding_mm:g} mm, L = {r.length_mm:g} mm", file=out)
    for sh in (r, e):
        print(f"{sh.model:13s} {'converged' if sh.converged else 'FAILED'} ({sh.message}), T = {sh.tension_N:.4f} N, "
              f"tip ({sh.tip_mm[0]:.3f}, {sh.tip_mm[1]:.3f}) mm, {math.degrees(sh.disc_angle_rad[-1]):.2f} deg, "
              f"{sh.solve_ms:.1f} ms", file=out)
    print(f"max distance  {c.max_distance_percent:.4f} % of L ({c.max_distance_mm:.4f} mm at s = {c.at_s_mm:.2f} mm)",
          file=out)
    print(f"tip distance  {c.tip_distance_mm:.4f} mm", file=out)
    print(f"tension diff  {c.tension_difference_N:+.5f} N (exudyn - reduced)", file=out)
    mu = r.design.tendon.friction_coefficient
    if mu > 0:
        print(f"friction      mu = {mu:g}, {c.info.get('direction', 'wind')}; piece tensions (N, base to tip):",
              file=out)
        for sh in (r, e):
            print(f"  {sh.model:11s} " + " ".join(f"{t:.4f}" for t in sh.piece_tensions_N), file=out)
        print(f"piece diff    {c.piece_tension_difference_percent:.3f} % of the largest piece tension", file=out)
    print(f"verdict       {c.verdict}", file=out)
