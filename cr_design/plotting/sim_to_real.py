"""Figures of the sim-to-real study: shape overlays per target and the hysteresis loop."""

from __future__ import annotations

import math

import numpy as np

from cr_design.plotting.style import COLORS, figure, shape_axes


def plot_overlays(rows):
    """One panel per target: target (dashed), simulated frictionless and friction-aware shapes,
    the measured points of both designs on the synthetic prototype.

    Args:
        rows: `cr_design.studies.sim_to_real.output.TargetRow` objects.
    """
    from cr_design.targets import make_target

    n = len(rows)
    ncols = min(3, n)
    nrows = math.ceil(n / ncols)
    fig, axes = figure(nrows, ncols, width_in=3.6 * ncols, height_in=3.3 * nrows, squeeze=False)
    for ax, r in zip(axes.ravel(), rows):
        t = make_target(r.target, r.frictionless.length_mm)
        ax.plot(t.x_mm, t.y_mm, "--", color=COLORS["target"], lw=1.5, label="target")
        ax.plot(*r.sim_frictionless_curve_mm.T, color="#999999", lw=1.4, label="sim frictionless")
        ax.plot(*r.sim_aware_curve_mm.T, color=COLORS["reduced"], lw=1.6, label="sim friction-aware")
        ax.plot(*r.measured_frictionless_mm.T, "x", color=COLORS["exudyn"], ms=6,
                label=f"measured frictionless {r.E_meas_frictionless:.1f} %")
        ax.plot(*r.measured_aware_mm.T, "o", mfc="none", color=COLORS["measured"], ms=6,
                label=f"measured friction-aware {r.E_meas_aware:.1f} %")
        shape_axes(ax, r.label)
        ax.legend(loc="best", fontsize=6)
    for ax in axes.ravel()[n:]:
        ax.set_visible(False)
    fig.tight_layout()
    return fig


def plot_hysteresis(loop: dict, mu_true: float, mu_fitted: float):
    """Tip angle over a wind-release cycle: the prototype, the calibrated model, the frictionless model.

    Args:
        loop: ``w_mm``, ``prototype_deg``, ``model_deg`` (the cycle), ``w_up_mm``, ``frictionless_deg``.
        mu_true: the prototype's hidden mu (for the label).
        mu_fitted: the calibration's mu.
    """
    fig, ax = figure(width_in=5.5, height_in=4.0)
    w = np.asarray(loop["w_mm"])
    k = int(np.argmax(w)) + 1
    proto, model = np.asarray(loop["prototype_deg"]), np.asarray(loop["model_deg"])
    ax.plot(w[:k], proto[:k], "^", ms=4, color=COLORS["measured"], label=f"prototype winding (mu_true = {mu_true:.3f})")
    ax.plot(w[k - 1:], proto[k - 1:], "v", ms=4, color=COLORS["exudyn"], label="prototype releasing")
    ax.plot(w[:k], model[:k], "-", color=COLORS["reduced"], lw=1.5, label=f"calibrated model winding (mu = {mu_fitted:.3f})")
    ax.plot(w[k - 1:], model[k - 1:], "--", color=COLORS["reduced"], lw=1.5, label="calibrated model releasing")
    ax.plot(loop["w_up_mm"], loop["frictionless_deg"], ":", color=COLORS["target"], lw=1.5, label="frictionless model")
    ax.set_xlabel("winding w (mm)")
    ax.set_ylabel("tip angle (deg)")
    ax.set_title("hysteresis of the calibration design")
    ax.legend(loc="best")
    return fig
