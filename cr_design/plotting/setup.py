"""The fit of the paper's setup: the objective's profile over the guide offset R."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from cr_design.plotting.style import COLORS, figure


def plot_radius_profile(radii_mm: Sequence[float], objective: Sequence[float], best_mm: float, sigma_mm: float):
    """sum_i E_i^2 (%^2) over R (mm) with the inferred R and its one-sigma band.

    Args:
        radii_mm: R of each profile point, shape (P,), mm.
        objective: the fit objective at each R (families refitted), shape (P,), %^2.
        best_mm: the inferred R, mm.
        sigma_mm: its one-sigma uncertainty, mm (NaN: none drawn).
    """
    fig, ax = figure(width_in=5.0, height_in=3.2)
    r = np.asarray(radii_mm, dtype=float)
    order = np.argsort(r)
    ax.plot(r[order], np.asarray(objective, dtype=float)[order], "o-", color=COLORS["reduced"], ms=3,
            label="families refitted at each R")
    ax.axvline(best_mm, color=COLORS["exudyn"], lw=1.2, label=f"inferred R = {best_mm:.2f} mm")
    if math.isfinite(sigma_mm):
        ax.axvspan(best_mm - sigma_mm, best_mm + sigma_mm, color=COLORS["exudyn"], alpha=0.15, label="one sigma")
    ax.axvline(10.0, color=COLORS["target"], lw=1.0, ls="--", label="default R = 10 mm")
    ax.set_xlabel("guide offset R (mm)")
    ax.set_ylabel("sum of E_i^2 over the nine designs (%^2)")
    ax.legend(fontsize=7)
    fig.tight_layout()
    return fig
