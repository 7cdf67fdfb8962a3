"""The figure of ``cr-design simulate``: one shape (rod, discs, tendons, tension) or a family of shapes."""

from __future__ import annotations

import numpy as np

from cr_design.plotting.shapes import draw_shape
from cr_design.plotting.style import COLORS, figure, shape_axes


def plot_simulation(shapes, title: str | None = None):
    """One shape with discs, tendon and tension; or, for several, the family and tension vs winding.

    Args:
        shapes: a list of [`Shape`][cr_design.shape.Shape] (one per winding).
        title: figure title.

    Returns:
        The matplotlib figure.
    """
    shapes = list(shapes)
    if len(shapes) == 1:
        fig, ax = figure(width_in=6.0, height_in=5.0)
        s = shapes[0]
        draw_shape(ax, s, label=f"{s.model}, w = {s.winding_mm:g} mm" + ("" if s.converged else " (NOT converged)"))
        ax.plot([0], [0], "ks", ms=6)
        shape_axes(ax, f"{title}\nT = {s.tension_N:.3f} N, tip angle {np.degrees(s.disc_angle_rad[-1]):.1f} deg"
                   if title else None)
        ax.legend(loc="best", fontsize=7)
        return fig
    import matplotlib as mpl

    fig, (ax, axt) = figure(1, 2, width_in=10.0, height_in=4.5, gridspec_kw={"width_ratios": [1.4, 1.0]})
    ws = np.array([s.winding_mm for s in shapes])
    norm = mpl.colors.Normalize(vmin=ws.min(), vmax=ws.max() if ws.max() > ws.min() else ws.min() + 1)
    cmap = mpl.colormaps["viridis"]
    for s in shapes:
        ax.plot(s.x_mm, s.y_mm, color=cmap(norm(s.winding_mm)), lw=1.0 if s.converged else 0.5,
                ls="-" if s.converged else ":")
    last = shapes[-1]
    draw_shape(ax, last, color=cmap(norm(last.winding_mm)), label=f"w = {last.winding_mm:g} mm")
    ax.plot([0], [0], "ks", ms=6)
    fig.colorbar(mpl.cm.ScalarMappable(norm=norm, cmap=cmap), ax=ax, label="winding w (mm)")
    shape_axes(ax, title)
    ax.legend(loc="best", fontsize=7)
    ok = np.array([s.converged for s in shapes])
    t = np.array([s.tension_N for s in shapes])
    ta = np.array([s.antagonist_tension_N for s in shapes])
    axt.plot(ws[ok], t[ok], "-", color=COLORS["tendon"], label="main tendon")
    axt.plot(ws[ok], ta[ok], "--", color=COLORS["antagonist"], label="antagonist")
    if (~ok).any():
        axt.plot(ws[~ok], np.zeros((~ok).sum()), "rx", label="not converged")
    axt.set_xlabel("winding w (mm)")
    axt.set_ylabel("tension (N)")
    axt.legend(loc="best", fontsize=7)
    return fig
