"""Plots of targets and shapes (rod centreline, discs drawn to scale, tendon, points)."""

from __future__ import annotations

import numpy as np

from cr_design.plotting.style import COLORS, figure, shape_axes


def plot_target(target, s=None, xy=None):
    """The target curve with the given sample points; returns the figure."""
    fig, ax = figure()
    ax.plot(target.x_mm, target.y_mm, color=COLORS["target"], lw=2, label=target.spec)
    if xy is not None:
        ax.plot(xy[:, 0], xy[:, 1], "o", ms=4, color=COLORS["points"], label="points")
    ax.plot([0], [0], "ks", ms=6, label="clamp")
    shape_axes(ax, f"target {target.spec}, L = {target.length_mm:g} mm")
    ax.legend(loc="best")
    return fig


def draw_target(ax, target, points: int | None = None, label: str | None = None) -> None:
    """Draw a target curve (and its M representative points) on ``ax``."""
    ax.plot(target.x_mm, target.y_mm, "--", color=COLORS["target"], lw=1.5, label=label or f"target {target.spec}")
    if points:
        _, xy = target.representative_points(points)
        ax.plot(xy[:, 0], xy[:, 1], "o", mfc="none", ms=6, color=COLORS["target"], label="target points")
    infl = target.inflection_arclengths()
    if len(infl):
        p = target.points(infl)
        ax.plot(p[:, 0], p[:, 1], "D", color="#17becf", ms=5, label="target inflection")


def draw_shape(ax, shape, color: str | None = None, label: str | None = None, discs: bool = True,
               tendon: bool = True, points: int | None = None) -> None:
    """Draw a Shape on ``ax``: centreline, discs to scale (diameter 2R + margin), tendon path."""
    color = color or COLORS.get(shape.model, "k")
    ax.plot(shape.x_mm, shape.y_mm, color=color, lw=2.2, label=label or f"{shape.model} w = {shape.winding_mm:g} mm")
    d = shape.design
    if discs:
        half = d.discs.radius_mm * 1.3
        t = d.discs.thickness_mm
        for (x, y), a in zip(shape.disc_xy_mm, shape.disc_angle_rad):
            n = np.array([-np.sin(a), np.cos(a)])
            tt = np.array([np.cos(a), np.sin(a)])
            c = np.array([x, y])
            quad = np.array([c + half * n - 0.5 * t * tt, c + half * n + 0.5 * t * tt,
                             c - half * n + 0.5 * t * tt, c - half * n - 0.5 * t * tt])
            ax.fill(quad[:, 0], quad[:, 1], color=COLORS["disc"], alpha=0.35, lw=0)
    if tendon and shape.tendon_xy_mm is not None and len(shape.tendon_xy_mm):
        ax.plot(shape.tendon_xy_mm[:, 0], shape.tendon_xy_mm[:, 1], "-", color=COLORS["tendon"], lw=0.9,
                label=f"tendon T = {shape.tension_N:.3g} N")
    if tendon and shape.antagonist_xy_mm is not None and len(shape.antagonist_xy_mm):
        ax.plot(shape.antagonist_xy_mm[:, 0], shape.antagonist_xy_mm[:, 1], ":", color=COLORS["antagonist"], lw=0.8,
                label=f"antagonist T = {shape.antagonist_tension_N:.3g} N")
    if points:
        from cr_design.metrics import representative_arclengths

        p = shape.point_at(representative_arclengths(shape.length_mm, points))
        ax.plot(p[:, 0], p[:, 1], "o", ms=4, color=color, label="representative points")
