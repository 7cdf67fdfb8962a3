"""The shape family of one design: its centreline at every winding of its range, coloured by w."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from cr_design.plotting.style import figure, shape_axes


def draw_family(ax, shapes: Sequence, cmap: str = "viridis", targets: Sequence = (), title: str | None = None):
    """Draw the converged shapes of one design on ``ax``, coloured by winding; returns the mappable.

    Args:
        ax: matplotlib axes.
        shapes: [`cr_design.shape.Shape`][cr_design.shape.Shape] objects of one design at increasing windings.
        cmap: colour map name.
        targets: optional targets ([`cr_design.targets.Target`][cr_design.targets.Target]) drawn dashed in black.
        title: axes title.
    """
    import matplotlib as mpl

    ok = [s for s in shapes if s.converged]
    w = np.array([s.winding_mm for s in ok], dtype=float)
    norm = mpl.colors.Normalize(vmin=float(w.min()) if w.size else 0.0, vmax=float(w.max()) if w.size else 1.0)
    cm = mpl.colormaps[cmap]
    for s in ok:
        ax.plot(s.x_mm, s.y_mm, color=cm(norm(s.winding_mm)), lw=1.0)
        ax.plot(s.x_mm[-1], s.y_mm[-1], ".", color=cm(norm(s.winding_mm)), ms=3)
    for t in targets:
        ax.plot(t.x_mm, t.y_mm, "k--", lw=1.0, alpha=0.7)
    ax.plot([0], [0], "ks", ms=5)
    shape_axes(ax, title)
    return mpl.cm.ScalarMappable(norm=norm, cmap=cm)


def plot_family(families: Sequence[tuple[str, Sequence, Sequence]], title: str | None = None):
    """One panel per design: (panel title, shapes over the w range, targets to overlay); a colour bar each.

    Returns:
        The figure.
    """
    n = len(families)
    fig, axes = figure(1, n, width_in=4.4 * n, height_in=4.0, squeeze=False)
    for ax, (name, shapes, targets) in zip(axes.flat, families):
        sm = draw_family(ax, shapes, targets=targets, title=name)
        failed = sum(1 for s in shapes if not s.converged)
        if failed:
            ax.text(0.02, 0.02, f"{failed} windings did not converge", transform=ax.transAxes, fontsize=7)
        fig.colorbar(sm, ax=ax, label="winding w (mm)", shrink=0.85)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    return fig
