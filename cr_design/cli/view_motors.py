"""``cr-design view`` of a design of several motors: a grid of windings, one slider per motor.

Every combination of the motors' windings (`cr_design.viewer.default_motor_grid`, 9 per motor)
is solved with the reduced model, in row-major order, each from the previous shape; the page
(`cr_design.viewer.motors_view_page`) draws the combination of the sliders. ``cr-design view``
hands a design with ``n_motors >= 2`` here.
"""

from __future__ import annotations

import sys
from pathlib import Path

from cr_design.errors import InputError

#: Windings per motor on the default grid.
PER_MOTOR = 9


def run_motors(args, design) -> int:
    """``view`` for a design of K >= 2 motors (the parsed ``view`` arguments); the exit code."""
    from cr_design.cli._common import output_path
    from cr_design.io import write_text_atomic
    from cr_design.models import get_model
    from cr_design.viewer import default_motor_grid, grid_windings, motors_view_page

    if args.sweep is not None:
        raise InputError(f"--sweep: one motor's windings; this design has {design.n_motors} motors, "
                         f"viewed on a grid of {PER_MOTOR} windings per motor")
    out = output_path("--out", args.out)
    spec = args.target or (design.poses[0].target if design.poses else None)
    target = None
    if spec is not None:
        from cr_design.targets import make_target

        target = make_target(spec, design.length_mm)
    kwargs = {"gravity": True} if args.gravity else {}
    if args.resolution is not None:
        kwargs["resolution_mm"] = args.resolution
    model = get_model("reduced", **kwargs)
    grid = default_motor_grid(design, PER_MOTOR)
    shapes, prev = [], None
    for ws in grid_windings(grid):
        s = model.solve(design.with_windings(ws), initial=prev)
        shapes.append(s)
        prev = s if s.converged else prev
    ok = [s for s in shapes if s.converged]
    if not ok:
        print(f"cr-design: view: no combination of windings converged ({shapes[0].message})", file=sys.stderr)
        return 1
    if len(ok) < len(shapes):
        print(f"cr-design: view: {len(shapes) - len(ok)} of {len(shapes)} combinations did not converge "
              "(the page says so at them)", file=sys.stderr)
    page = motors_view_page(design, shapes, grid, target, args.points, title=Path(args.design).name)
    if out.parent and not out.parent.exists():
        out.parent.mkdir(parents=True, exist_ok=True)
    write_text_atomic(out, page)
    sizes = " x ".join(str(len(g)) for g in grid)
    print(f"wrote {out}: {design.n_motors} motors, {len(ok)} of {len(shapes)} combinations ({sizes} windings)"
          + (f", target {target.spec}" if target is not None else ""))
    return 0
