"""Figures 7, 9 and 11 (shapes per target) and Figures 8, 10 and 12 (E per target as bars)."""

from __future__ import annotations

import time
from pathlib import Path

from cr_design.setups import Setup
from cr_design.studies.common import Figure, StudyOutput, write_figure, write_output
from cr_design.studies.paper_data import STUDY_LABEL, TABLE_FIGURES, TABLE_STUDY
from cr_design.studies.presets import Settings
from cr_design.studies.tables import TargetResult, target_results


def fmt_E(e: float) -> str:
    return "n/a" if e != e else f"{e:.2f} %"


def design_text(d) -> str:
    j = ",".join(str(v) for v in d.crossings) or "-"
    return f"d = {' '.join(f'{v:g}' for v in d.segments_mm)}, j = {j}, w = {d.winding_mm:.4g} (mm)"


def shape_figure(table: int, results: list[TargetResult], out_dir: str | Path) -> Figure:
    """Fig. 7, 9 or 11: per target, our design (top row) and the paper's design (bottom row)."""
    from cr_design.plotting.report import ShapePanel, plot_shape_panels
    from cr_design.targets import make_target

    top, bottom = [], []
    for r in results:
        target = make_target(r.published.target, r.ours.design.length_mm)
        m = r.published.points
        d = r.ours.design
        top.append(ShapePanel(
            f"{r.published.label}: ours", target, r.ours_reduced.shape, r.ours_exudyn.shape, m,
            f"E {fmt_E(r.ours_reduced.E_percent)} (Exudyn {fmt_E(r.ours_exudyn.E_percent)})\n{design_text(d)}"))
        p = r.published.design
        bottom.append(ShapePanel(
            f"{r.published.label}: paper's design", make_target(r.published.target, p.length_mm),
            r.paper_reduced.shape, r.paper_exudyn.shape, m,
            f"E {fmt_E(r.paper_reduced.E_percent)} (Exudyn {fmt_E(r.paper_exudyn.E_percent)})\n{design_text(p)}"))
    fig_no = TABLE_FIGURES[table][0]
    study = STUDY_LABEL[TABLE_STUDY[table]]
    fig = plot_shape_panels(top + bottom, ncols=len(results), title=f"Fig. {fig_no}: {study} study, simulated shapes")
    caption = (f"Fig. {fig_no} ({study} study). Top: our optimized designs; bottom: the paper's designs (Table "
               f"{table}) under our models. Target dashed with its representative points (open circles), reduced "
               f"model with discs and tendon to scale, Exudyn centreline dashed red; diamonds mark inflection points.")
    return write_figure(fig, out_dir, f"fig{fig_no}", caption)


def bar_figure(table: int, results: list[TargetResult], out_dir: str | Path) -> Figure:
    """Fig. 8, 10 or 12: E per target for our design (both models), the paper's design, the bound."""
    from cr_design.plotting.report import plot_error_bars

    labels = [r.published.label for r in results]
    series = {
        "ours, reduced": [r.ours_reduced.E_percent for r in results],
        "ours, Exudyn": [r.ours_exudyn.E_percent for r in results],
        "paper's design, our model": [r.paper_reduced.E_percent for r in results],
    }
    bounds = [r.published.sim_bound_E_percent for r in results]
    fig_no = TABLE_FIGURES[table][1]
    study = STUDY_LABEL[TABLE_STUDY[table]]
    fig = plot_error_bars(labels, series, bounds, title=f"Fig. {fig_no}: {study} study, shape error")
    caption = (f"Fig. {fig_no} ({study} study). Shape error E (Eq. 6) per target: our optimized design under the "
               f"reduced and the Exudyn model, the paper's design under our reduced model, and the paper's "
               f"reported bound (black line).")
    return write_figure(fig, out_dir, f"fig{fig_no}", caption)


def run_shapes(out_dir: str | Path, quick: bool = False, workers: int | None = None,
        setup: Setup | None = None) -> StudyOutput:
    """Figures 7, 9 and 11."""
    return _run(shape_figure, "fig7_9_11", "Figures 7, 9, 11: simulated shapes", out_dir, quick, workers, setup)


def run_bars(out_dir: str | Path, quick: bool = False, workers: int | None = None,
        setup: Setup | None = None) -> StudyOutput:
    """Figures 8, 10 and 12."""
    return _run(bar_figure, "fig8_10_12", "Figures 8, 10, 12: shape error per target", out_dir, quick, workers, setup)


def _run(draw, name: str, title: str, out_dir: str | Path, quick: bool, workers: int | None,
         setup: Setup | None) -> StudyOutput:
    """One figure per paper table (2, 3, 4) drawn by ``draw(table, results, out_dir)``, as study ``name``."""
    t0 = time.perf_counter()
    settings = Settings(quick=quick, workers=workers, setup=setup)
    figs = tuple(draw(t, target_results(t, settings, out_dir), out_dir) for t in (2, 3, 4))
    return write_output(StudyOutput(name, title, (), figs, (), time.perf_counter() - t0), out_dir)
