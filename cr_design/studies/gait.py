"""The gait study: one inchworm body that reaches all three of the paper's poses by its
winding alone, next to the paper's three separate designs; an animation of the gait; the shape
family of one design over its whole w range."""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np

from cr_design.setups import Setup
from cr_design.studies.common import Figure, StudyOutput, Table, write_figure, write_output
from cr_design.studies.paper_data import STUDY_POINTS, STUDY_W_MAX_MM, published
from cr_design.studies.presets import Purpose, Settings
from cr_design.studies.records import best_run, optimized_runs
from cr_design.studies.scoring import evaluate
from cr_design.studies.tables import target_results

STUDY = "penetration-2"
#: The paper's inchworm poses in gait order (the winding grows as the body arches).
POSES = ("inchworm:b=0.912", "inchworm:b=0.606", "inchworm:b=0.3")
#: The study's aim: every pose of the single body within this factor of the separate designs' E.
AIM_RATIO = 1.5


def _sweep(design, windings):
    from cr_design.models import ReducedModel

    return ReducedModel().sweep(design, np.asarray(windings, dtype=float))


def run(out_dir: str | Path, quick: bool = False, workers: int | None = None,
        setup: Setup | None = None) -> StudyOutput:
    """Optimize the single-body inchworm, compare it pose by pose, animate it, plot its family."""
    from cr_design.plotting.animation import animate_sweep, sweep_windings
    from cr_design.plotting.family import plot_family
    from cr_design.plotting.report import ShapePanel, plot_shape_panels
    from cr_design.targets import make_target

    t0 = time.perf_counter()
    settings = Settings(quick=quick, workers=workers, setup=setup)
    m = STUDY_POINTS[STUDY]
    runs = optimized_runs("gait", POSES, STUDY, settings, out_dir, purpose=Purpose.GAIT, monotone=True)
    single = best_run(runs, out_dir, "gait")
    design = single.design
    separate = {r.published.target: r for r in target_results(4, settings, out_dir)}
    rows, panels, shapes_at_pose = [], [], []
    targets = [make_target(spec, design.length_mm) for spec in POSES]
    for k, (spec, target) in enumerate(zip(POSES, targets), start=1):
        at = design.at_pose(k) if design.poses else design
        red = evaluate(at, spec, m, "reduced")
        exu = evaluate(at, spec, m, "exudyn")
        sep = separate[spec]
        ours_sep, paper_sep = sep.ours_reduced.E_percent, sep.paper_reduced.E_percent
        rows.append((k, spec, at.winding_mm, red.E_percent, exu.E_percent, ours_sep, paper_sep,
                     red.E_percent / ours_sep if ours_sep > 0 else math.nan,
                     red.E_percent / paper_sep if paper_sep > 0 else math.nan))
        shapes_at_pose.append(red.shape)
        panels.append(ShapePanel(f"pose {k}: {spec.replace('inchworm:', '')}, w = {at.winding_mm:g} mm", target,
                                 red.shape, exu.shape, m,
                                 f"single body E {red.E_percent:.2f} %\nseparate designs: ours {ours_sep:.2f} %, "
                                 f"paper's {paper_sep:.2f} %"))
    tab = Table("gait", "One inchworm body for all three poses vs three separate designs",
                ("pose", "target", "w (mm)", "E single body, reduced (%)", "E single body, Exudyn (%)",
                 "E our separate design (%)", "E paper's separate design, our model (%)",
                 "ratio to our separate", "ratio to paper's separate"),
                tuple(rows), ("d", "s", ".4g", ".2f", ".2f", ".2f", ".2f", ".2f", ".2f"),
                note=f"Single body: d = {list(design.segments_mm)} mm, j = {list(design.crossings)}. "
                     f"Aim: every pose within {AIM_RATIO:g} times the separate designs' E.")
    figs: list[Figure] = [write_figure(
        plot_shape_panels(panels, ncols=len(panels), title="One body, three inchworm poses"), out_dir, "gait_poses",
        "The single-body inchworm design at the winding of each pose (reduced model with discs and tendon; "
        "Exudyn dashed red), with the pose's target and representative points.")]
    # animation through the poses and back
    pose_w = [p.winding_mm for p in design.poses] or [design.winding_mm]
    frames = _sweep(design, sweep_windings(pose_w, 10 if quick else 36))
    frames = [s for s in frames if s.converged]
    gif = Path(out_dir) / "figures" / "gait.gif"
    animate_sweep(frames, targets, pose_w, gif, fps=8, title="single-body inchworm gait")
    figs.append(Figure("gait_animation", "Animation: the single body as the winding sweeps through its three "
                       "poses and back, the target poses overlaid (dashed; the nearest highlighted).",
                       "figures/gait.gif", None))
    # shape family over the whole w range of the study: the gait body and the paper's lemniscate design
    step = 5.0 if quick else 2.5
    fam_gait = _sweep(design, np.arange(0.0, STUDY_W_MAX_MM[STUDY] + 0.5 * step, step))
    lem = next(p for p in published(settings.setup) if p.key == "table2_lemniscate")
    fam_lem = _sweep(lem.design, np.arange(0.0, STUDY_W_MAX_MM["plain"] + 0.5 * step, step))
    fig = plot_family([("single-body inchworm, w = 0..75 mm", fam_gait, targets),
                       ("paper's lemniscate design, w = 0..125 mm", fam_lem,
                        [make_target("lemniscate", lem.design.length_mm)])],
                      title="Shape families: what else each robot can do")
    figs.append(write_figure(fig, out_dir, "shape_family",
                            "Shape family: the centreline at every winding of the study's w grid, coloured by w, "
                            "with the targets dashed."))
    ratios = [r[7] for r in rows]
    worst = max(ratios)
    notes = (
        f"Single-body design (monotone windings, sum of the poses' z; best of seeds "
        f"{', '.join(str(r.seed) for r in runs)}: seed {single.seed}, E per seed "
        f"{', '.join(f'{r.E_percent:.2f}' for r in runs)} %) found in {sum(r.wall_s for r in runs):.0f} s: "
        f"d = {list(design.segments_mm)} mm, "
        f"j = {list(design.crossings)}, windings {', '.join(f'{w:g}' for w in pose_w)} mm.",
        f"Worst pose ratio to our separate designs: {worst:.2f} (aim <= {AIM_RATIO:g}); "
        f"{'met' if worst <= AIM_RATIO else 'not met'}.",
    )
    out = StudyOutput("gait", "Gait: one body, many shapes", (tab,), tuple(figs), notes,
                      time.perf_counter() - t0,
                      {"pose_E_percent": [r[3] for r in rows], "separate_E_percent": [r[5] for r in rows],
                       "paper_separate_E_percent": [r[6] for r in rows], "worst_ratio": worst,
                       "animation_frames": len(frames)})
    return write_output(out, out_dir)
