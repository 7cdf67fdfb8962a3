"""The multi_tendon study: one body reaching the plain and penetration (i) targets (circle, two
half circles, sine) with 1, 2 and 3 motors (one tendon each; the optimizer routes every tendon:
its side, its crossing, the disc it ends at), under the penetration-1 study's grids (L = 180 mm,
N = 6, M = 9, d on 5..50/5, w on 1..75/1, up to one crossing per tendon)."""

from __future__ import annotations

import math
import time
from pathlib import Path

from cr_design.setups import Setup
from cr_design.studies.common import StudyOutput, Table, write_figure, write_output
from cr_design.studies.presets import Purpose, Settings
from cr_design.studies.records import best_run, optimized_runs

STUDY = "penetration-1"
#: The targets, in the order of the poses.
TARGETS = ("circle", "two-half-circles", "sine")
#: Motors of each body.
MOTORS = (1, 2, 3)
#: The issue's aim: two motors' worst E at most this times one motor's.
AIM_RATIO = 0.5


def _route(t) -> str:
    side = "+R" if t.offset_mm > 0 else "-R"
    cross = ",".join(map(str, t.crossings)) or "none"
    return f"m{t.motor}: {side}, j {cross}, end {t.end_disc}"


def run(out_dir: str | Path, quick: bool = False, workers: int | None = None,
        setup: Setup | None = None) -> StudyOutput:
    """Optimize one body for the three targets with 1, 2 and 3 motors; the table of E per target
    and the figure of every body at every pose."""
    from cr_design.plotting.report import ShapePanel, plot_shape_panels
    from cr_design.targets import make_target

    t0 = time.perf_counter()
    settings = Settings(quick=quick, workers=workers, setup=setup)
    rows, panels, results = [], [], {}
    for k in MOTORS:
        runs = optimized_runs(f"multi_tendon_k{k}", TARGETS, STUDY, settings, out_dir, seeds=(settings.seed,),
                              purpose=Purpose.MULTI, motors=k, crossings="free")
        best = best_run(runs, out_dir, f"multi_tendon_k{k}")
        r = best.result
        results[k] = r
        pose_E = [p.E_percent for p in r.poses]
        design = r.design
        routes = "; ".join(_route(t) for t in design.routes) if k > 1 else (
            f"one tendon, j {','.join(map(str, design.crossings)) or 'none'}")
        rows.append((k, *pose_E, max(pose_E), r.E_percent, list(design.segments_mm), routes, best.wall_s))
        for i, (p, spec) in enumerate(zip(r.poses, TARGETS)):
            w = p.windings_mm or (p.winding_mm,)
            panels.append(ShapePanel(f"{k} motor{'s' if k > 1 else ''}: {spec}",
                                     make_target(spec, design.length_mm), p.shape, None, r.problem.points,
                                     f"w = {', '.join(f'{v:.3g}' for v in w)} mm\nE {p.E_percent:.2f} %"))
    worst = {k: rows[i][4] for i, k in enumerate(MOTORS)}
    ratio = worst[2] / worst[1] if worst[1] > 0 else math.nan
    tab = Table("multi_tendon", "One body for circle, two half circles and sine with 1, 2 and 3 motors",
                ("motors", *(f"E {t} (%)" for t in TARGETS), "worst E (%)", "E all poses (%)", "d (mm)",
                 "tendons (motor: side, crossing, end disc)", "optimize wall (s)"),
                tuple(rows), ("d", ".2f", ".2f", ".2f", ".2f", ".2f", "g", "s", ".0f"),
                note=f"Study {STUDY}'s grids, one tendon per motor, sum of the poses' z; each pose one winding per "
                     f"motor. Two motors' worst E / one motor's: {ratio:.2f} (aim <= {AIM_RATIO:g}).")
    fig = plot_shape_panels(panels, ncols=len(TARGETS), title="One body, three targets, 1-3 motors")
    figs = (write_figure(fig, out_dir, "multi_tendon_poses",
                         "Each body (rows: 1, 2, 3 motors) at the windings of each target (columns), reduced "
                         "model, with the target and its representative points."),)
    notes = (f"Worst E: {', '.join(f'{k} motor(s) {worst[k]:.2f} %' for k in MOTORS)}; two motors / one: "
             f"{ratio:.2f} (aim <= {AIM_RATIO:g}, {'met' if ratio <= AIM_RATIO else 'not met'}).",)
    out = StudyOutput("multi_tendon", "Several tendons: one body, three targets, 1-3 motors", (tab,), figs, notes,
                      time.perf_counter() - t0,
                      {"worst_E_percent": {str(k): worst[k] for k in MOTORS}, "ratio_two_to_one": ratio,
                       "pose_E_percent": {str(k): [p.E_percent for p in results[k].poses] for k in MOTORS}})
    return write_output(out, out_dir)
