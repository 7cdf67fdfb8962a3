"""One figure style for every plot of the package and the studies."""

from __future__ import annotations

import matplotlib

_BACKEND = matplotlib.get_backend().lower()
# Files only (no GUI window from a script or a test), but a notebook's backend ("inline",
# "module://matplotlib_inline...", ipympl's "widget") is kept, so that figures show in Jupyter.
_KEEP = ("agg", "pdf", "svg", "cairo", "inline", "nbagg", "widget", "ipympl")
if not _BACKEND.startswith("module://") and _BACKEND not in _KEEP:
    matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402

COLORS = {
    "target": "#7f7f7f",
    "reduced": "#1f77b4",
    "exudyn": "#d62728",
    "measured": "#ff7f0e",
    "tendon": "#2ca02c",
    "antagonist": "#9467bd",
    "disc": "#333333",
    "points": "#e377c2",
}

RC = {
    "figure.dpi": 110,
    "savefig.dpi": 200,
    "font.size": 9,
    "axes.titlesize": 10,
    "axes.labelsize": 9,
    "legend.fontsize": 8,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "pdf.fonttype": 42,
    "svg.fonttype": "none",
}


def figure(nrows: int = 1, ncols: int = 1, width_in: float = 5.0, height_in: float = 4.0, **kw):
    """A new figure and axes in the package style."""
    with plt.rc_context(RC):
        fig, ax = plt.subplots(nrows, ncols, figsize=(width_in, height_in), **kw)
    return fig, ax


def shape_axes(ax, title: str | None = None) -> None:
    """Equal aspect, labelled axes in mm, for plots of shapes in the clamp frame."""
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.grid(True, alpha=0.3)
    if title:
        ax.set_title(title)
