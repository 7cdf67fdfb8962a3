"""The figure of ``cr-design verify``: both models' shapes overlaid, and their distance along s."""

from __future__ import annotations

from cr_design.plotting.shapes import draw_shape
from cr_design.plotting.style import COLORS, figure, shape_axes


def plot_verification(comparison, title: str | None = None):
    """Left: the reduced and the Exudyn shape (centreline, discs, tendons); right: their distance
    at equal arc length in % of L with the tolerance.

    Args:
        comparison: a [`Comparison`][cr_design.verify.Comparison].
        title: figure title (for example the design file).

    Returns:
        The matplotlib figure.
    """
    c = comparison
    fig, (ax, axd) = figure(1, 2, width_in=10.0, height_in=4.5, gridspec_kw={"width_ratios": [1.4, 1.0]})
    for sh in (c.reference, c.other):
        state = "" if sh.converged else " (NOT converged)"
        draw_shape(ax, sh, color=COLORS.get(sh.model), label=f"{sh.model}, T = {sh.tension_N:.4f} N{state}",
                   tendon=True)
    ax.plot([0], [0], "ks", ms=6)
    head = f"{title}: " if title else ""
    shape_axes(ax, f"{head}w = {c.reference.winding_mm:g} mm")
    ax.legend(loc="best", fontsize=7)

    length = c.reference.length_mm
    axd.plot(c.s_mm, 100.0 * c.distance_mm / length, color=COLORS["exudyn"], lw=1.5, label="distance")
    axd.axhline(c.tolerance_percent, color="k", ls="--", lw=1.0, label=f"tolerance {c.tolerance_percent:g} %")
    axd.plot([c.at_s_mm], [c.max_distance_percent], "o", color=COLORS["exudyn"], ms=5,
             label=f"max {c.max_distance_percent:.4f} % at s = {c.at_s_mm:.1f} mm")
    for s in c.reference.design.disc_positions_mm:
        axd.axvline(s, color=COLORS["disc"], lw=0.5, alpha=0.3)
    axd.set_xlabel("arc length s (mm)")
    axd.set_ylabel("centreline distance (% of L)")
    axd.set_xlim(0.0, length)
    axd.set_ylim(bottom=0.0)
    axd.set_title(c.verdict.split(":")[0])
    axd.legend(loc="best", fontsize=7)
    return fig
