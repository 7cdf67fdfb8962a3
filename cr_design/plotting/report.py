"""Figures of the reproduction report: shape panels (Figs. 7, 9, 11), error bars (Figs. 8, 10,
12), model agreement, optimizer convergence.

Every function takes plain data (targets, shapes, numbers) and returns a matplotlib figure; the
studies save it. One style for all (`cr_design.plotting.style`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from cr_design.plotting.shapes import draw_shape, draw_target
from cr_design.plotting.style import COLORS, figure, shape_axes

#: Colours of the bar charts' series.
SERIES_COLORS = {"ours_reduced": COLORS["reduced"], "ours_exudyn": COLORS["exudyn"],
                 "paper_reduced": "#8c564b", "bound": "#000000"}


class ShapePanel(NamedTuple):
    """One panel of a shape figure."""

    title: str
    """Panel title (target and which design)."""
    target: Any
    """The [`cr_design.targets.Target`][cr_design.targets.Target]."""
    reduced: Any
    """The reduced model's [`cr_design.shape.Shape`][cr_design.shape.Shape] (drawn with discs and tendon), or None."""
    exudyn: Any
    """The Exudyn model's Shape (centreline overlaid), or None."""
    points: int
    """M, the number of representative points."""
    text: str = ""
    """Lines of numbers shown under the title (design, E values)."""


def shape_inflections(shape) -> NDArray[np.float64]:
    """Arc lengths where the simulated centreline's curvature changes sign, shape (k,), mm."""
    from cr_design.targets import Target

    return Target("shape", shape.length_mm, shape.s_mm, shape.x_mm, shape.y_mm).inflection_arclengths()


def draw_panel(ax, panel: ShapePanel) -> None:
    """Target, shapes, discs and tendon to scale, representative and inflection points, on ``ax``."""
    draw_target(ax, panel.target, panel.points, label="target")
    if panel.reduced is not None and panel.reduced.converged:
        draw_shape(ax, panel.reduced, label="reduced model", points=panel.points)
        infl = shape_inflections(panel.reduced)
        if len(infl):
            p = panel.reduced.point_at(infl)
            ax.plot(p[:, 0], p[:, 1], "D", mfc="none", mec=COLORS["reduced"], ms=7, mew=1.2,
                    label="shape inflection")
    if panel.exudyn is not None and panel.exudyn.converged:
        ax.plot(panel.exudyn.x_mm, panel.exudyn.y_mm, "--", color=COLORS["exudyn"], lw=1.2, label="Exudyn model")
    ax.plot([0], [0], "ks", ms=5)
    shape_axes(ax)
    ax.set_title(panel.title + (f"\n{panel.text}" if panel.text else ""), fontsize=8)


def plot_shape_panels(panels: Sequence[ShapePanel], ncols: int, title: str | None = None):
    """A grid of shape panels (rows of ``ncols``) with one shared legend; returns the figure."""
    n = len(panels)
    nrows = max(1, math.ceil(n / ncols))
    fig, axes = figure(nrows, ncols, width_in=3.4 * ncols, height_in=3.3 * nrows + 0.6, squeeze=False)
    for ax, panel in zip(axes.flat, panels):
        draw_panel(ax, panel)
    for ax in list(axes.flat)[n:]:
        ax.set_visible(False)
    handles, labels = {}, []
    for ax in axes.flat[:n]:
        for h, lab in zip(*ax.get_legend_handles_labels()):
            key = lab.split(" T = ")[0]
            if key.startswith("target ") and key != "target points" and key != "target inflection":
                continue
            if key not in handles:
                handles[key] = h
                labels.append(key)
    fig.legend([handles[k] for k in labels], labels, loc="lower center", ncol=min(len(labels), 5), fontsize=7,
               bbox_to_anchor=(0.5, -0.01))
    if title:
        fig.suptitle(title)
    fig.tight_layout(rect=(0, 0.06, 1, 1))
    return fig


def plot_error_bars(labels: Sequence[str], series: dict[str, Sequence[float]], bounds: Sequence[float | None],
                    title: str | None = None):
    """Grouped bars of E per target; the paper's bound as a black bar-wide line.

    Args:
        labels: target labels, length T.
        series: legend label -> E per target in %, each of length T (NaN: not available).
        bounds: the paper's bound per target in % (None: not stated), length T.
    """
    fig, ax = figure(width_in=1.6 * len(labels) + 2.2, height_in=3.4)
    x = np.arange(len(labels), dtype=float)
    k = len(series)
    width = 0.8 / max(k, 1)
    colors = [COLORS["reduced"], COLORS["exudyn"], SERIES_COLORS["paper_reduced"], "#bcbd22", "#17becf"]
    for i, (name, values) in enumerate(series.items()):
        v = np.array([np.nan if val is None else float(val) for val in values])
        pos = x - 0.4 + width * (i + 0.5)
        bars = ax.bar(pos, np.nan_to_num(v, nan=0.0), width * 0.92, label=name, color=colors[i % len(colors)])
        for b, val in zip(bars, v):
            txt = "n/a" if not np.isfinite(val) else f"{val:.1f}"
            ax.annotate(txt, (b.get_x() + b.get_width() / 2, b.get_height()), ha="center", va="bottom",
                        fontsize=6, xytext=(0, 1), textcoords="offset points")
    first = True
    for xi, bnd in zip(x, bounds):
        if bnd is None:
            continue
        ax.plot([xi - 0.45, xi + 0.45], [bnd, bnd], color=SERIES_COLORS["bound"], lw=1.6,
                label="paper's bound" if first else None)
        first = False
    ax.set_xticks(x)
    ax.set_xticklabels(labels)
    ax.set_ylabel("shape error E (%)")
    top = [float(v) for vals in series.values() for v in vals if v is not None and np.isfinite(float(v))]
    top += [float(b) for b in bounds if b is not None]
    ax.set_ylim(0.0, 1.3 * max(top) if top else 1.0)
    ax.grid(True, axis="y", alpha=0.3)
    ax.grid(False, axis="x")
    ax.legend(loc="upper left", fontsize=7, ncol=2)
    if title:
        ax.set_title(title)
    fig.tight_layout()
    return fig


def plot_agreement(labels: Sequence[str], max_dist_percent: Sequence[float], tip_dist_percent: Sequence[float],
                   tolerance_percent: float, title: str | None = None):
    """Reduced vs Exudyn: largest centreline distance and tip distance per design, % of L (log scale)."""
    fig, ax = figure(width_in=max(5.0, 0.55 * len(labels) + 2.0), height_in=3.4)
    x = np.arange(len(labels), dtype=float)
    md = np.array(max_dist_percent, dtype=float)
    td = np.array(tip_dist_percent, dtype=float)
    floor = 1e-5
    ax.bar(x - 0.2, np.where(np.isfinite(md), np.maximum(md, floor), np.nan), 0.38, color=COLORS["reduced"],
           label="largest centreline distance")
    ax.bar(x + 0.2, np.where(np.isfinite(td), np.maximum(td, floor), np.nan), 0.38, color=COLORS["exudyn"],
           label="tip distance")
    ax.axhline(tolerance_percent, color="k", lw=1.2, ls="--", label=f"tolerance {tolerance_percent:g} % of L")
    ax.set_yscale("log")
    ax.set_xticks(x)
    ax.set_xticklabels(labels, rotation=60, ha="right", fontsize=7)
    ax.set_ylabel("distance (% of L)")
    ax.grid(True, axis="y", alpha=0.3, which="both")
    ax.grid(False, axis="x")
    ax.legend(loc="upper left", fontsize=7)
    if title:
        ax.set_title(title)
    fig.tight_layout()
    return fig


def plot_convergence(histories: dict[str, dict[str, Sequence[float]]], bounds: dict[str, float | None] | None = None,
                     title: str | None = None):
    """Best E per generation, one panel per target, one line per seed (log scale).

    Args:
        histories: panel title -> (line label, e.g. ``seed 0``) -> best E per generation in %.
        bounds: panel title -> the paper's bound in % (a dashed line), optional.
    """
    from matplotlib.ticker import FuncFormatter, LogLocator, MaxNLocator, NullFormatter

    n = len(histories)
    ncols = 2 if n == 4 else min(n, 3)
    nrows = max(1, math.ceil(n / ncols))
    fig, axes = figure(nrows, ncols, width_in=3.8 * ncols, height_in=2.9 * nrows + 0.3, squeeze=False)
    plain = FuncFormatter(lambda v, _: f"{v:g}")
    for ax, (name, lines) in zip(axes.flat, histories.items()):
        for label, hist in lines.items():
            h = np.array(hist, dtype=float)
            if h.size:
                ax.plot(np.arange(1, h.size + 1), h, marker="." if h.size < 30 else None, lw=1.2, label=label)
        bnd = (bounds or {}).get(name)
        if bnd is not None:
            ax.axhline(bnd, color="k", ls="--", lw=1.0, label="paper's bound")
        ax.set_yscale("log")
        ax.yaxis.set_major_locator(LogLocator(subs=(1.0, 2.0, 5.0)))
        ax.yaxis.set_major_formatter(plain)
        ax.yaxis.set_minor_formatter(NullFormatter())
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))
        longest = max((len(h) for h in lines.values()), default=1)
        ax.set_xlim(0.5, max(longest, 2) + 0.5)
        ax.set_xlabel("generation")
        ax.set_ylabel("best E (%)")
        ax.set_title(name)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=6, ncol=2 if len(lines) > 4 else 1)
    for ax in list(axes.flat)[n:]:
        ax.set_visible(False)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    return fig
