"""The robustness figure: a histogram of E over the robots as built and a tornado chart of the Sobol indices.

Reads only a [`RobustnessReport`][cr_design.robustness.report.RobustnessReport].
"""

from __future__ import annotations

from typing import Any

import numpy as np

from cr_design.plotting.style import COLORS, figure


def plot_robustness(report: Any, title: str | None = None):
    """Left: histogram of E (%) with the nominal E, the median and the P95; right: the total
    (bars) and first-order (dots) Sobol index of each parameter group with their 95 % intervals,
    largest on top. Returns the matplotlib figure."""
    fig, (ax, tor) = figure(1, 2, width_in=10.0, height_in=4.0)
    e = report.E_percent[np.isfinite(report.E_percent)]
    st = report.statistics
    if e.size:
        ax.hist(e, bins=min(40, max(8, int(np.sqrt(e.size)) * 2)), color=COLORS["reduced"], alpha=0.75)
    for value, label, style in ((report.nominal_E_percent, "nominal", "-"), (st.median, "median", "--"),
                                (st.p95, "P95", ":")):
        if value is not None:
            ax.axvline(value, color=COLORS["disc"], linestyle=style, label=f"{label} {value:.2f} %")
    mode = "commanded winding" if report.retune_span_mm is None else f"re-wound +-{report.retune_span_mm:g} mm"
    ax.set_xlabel("E (%)")
    ax.set_ylabel("robots")
    ax.set_title(f"{st.converged} of {st.robots} robots as built, {mode}")
    ax.legend(loc="best", fontsize=7)
    sens = sorted((s for s in report.sensitivities if s.total_order is not None), key=lambda s: s.total_order or 0.0)
    if sens:
        y = np.arange(len(sens))
        total = np.array([s.total_order for s in sens])
        tor.barh(y, total, color=COLORS["tendon"], alpha=0.8, label="total index")
        err = np.array([[t - (s.total_order_ci95 or (t, t))[0], (s.total_order_ci95 or (t, t))[1] - t]
                        for s, t in zip(sens, total)]).T
        tor.errorbar(total, y, xerr=np.clip(err, 0, None), fmt="none", ecolor=COLORS["disc"], capsize=3)
        tor.plot([s.first_order for s in sens], y, "o", color=COLORS["exudyn"], label="first-order index")
        tor.set_yticks(y, [s.name for s in sens])
        tor.set_xlim(left=min(0.0, tor.get_xlim()[0]))
        tor.legend(loc="lower right", fontsize=7)
    else:
        tor.text(0.5, 0.5, report.sensitivity_note or "no indices", ha="center", va="center", wrap=True,
                 transform=tor.transAxes, fontsize=8)
    tor.set_xlabel("Sobol index of E")
    tor.set_title(f"sensitivity ({report.sensitivity_samples} base points)")
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return fig
