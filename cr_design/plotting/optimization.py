"""Plots of an optimization: the optimized shape(s) over the target(s), and the convergence."""

from __future__ import annotations

from collections.abc import Sequence

from cr_design.plotting.shapes import draw_shape, draw_target
from cr_design.plotting.style import figure, shape_axes

_POSE_COLORS = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b")


def plot_optimized(shapes: Sequence, targets: Sequence, points: int, errors_percent: Sequence[float] | None = None,
                   title: str | None = None):
    """Target(s), simulated shape(s) with discs and tendon, and the M representative points.

    Args:
        shapes: one [`Shape`][cr_design.shape.Shape] per pose.
        targets: one [`Target`][cr_design.targets.Target] per pose.
        points: M, the number of representative points.
        errors_percent: E per pose, for the legend.
        title: figure title.
    Returns:
        The matplotlib figure.
    """
    fig, ax = figure(width_in=6.5, height_in=5.5)
    for i, (shape, target) in enumerate(zip(shapes, targets)):
        color = _POSE_COLORS[i % len(_POSE_COLORS)]
        draw_target(ax, target, points, label=f"target {target.spec}")
        e = f", E = {errors_percent[i]:.2f} %" if errors_percent is not None else ""
        draw_shape(ax, shape, color=color, label=f"w = {shape.winding_mm:.3g} mm{e}", discs=True, tendon=True,
                   points=points)
    ax.plot([0], [0], "ks", ms=6, label="clamp")
    shape_axes(ax, title)
    handles, labels = ax.get_legend_handles_labels()
    unique = dict(zip(labels, handles))
    ax.legend(unique.values(), unique.keys(), loc="best", fontsize=6)
    return fig


def plot_convergence(history_percent: Sequence[float], bound_percent: float | None = None,
                     title: str | None = None, label: str = "best E"):
    """Best E per generation (log scale), with an optional bound line.

    Args:
        history_percent: best E after each generation, shape (G,), percent.
        bound_percent: a horizontal reference line (the paper's bound), percent.
        title: axes title.
        label: legend label of the curve.
    """
    fig, ax = figure(width_in=5.0, height_in=3.2)
    gens = range(1, len(history_percent) + 1)
    ax.semilogy(list(gens), list(history_percent), "-", lw=1.6, label=label)
    if bound_percent is not None:
        ax.axhline(bound_percent, color="k", ls="--", lw=1.0, label=f"bound {bound_percent:g} %")
    ax.set_xlabel("generation")
    ax.set_ylabel("E (%)")
    if title:
        ax.set_title(title)
    ax.legend(loc="best")
    return fig
