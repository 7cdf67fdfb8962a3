"""Plots of measurements: measured (orange) vs simulated vs target, as the paper's Figs. 8, 10, 12.

Reads only measurement records of the experiment log (dicts, see
[`cr_design.measure.score.Measurement.to_record`][cr_design.measure.score.Measurement.to_record]), never runs a model.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from cr_design.plotting.style import COLORS, figure, shape_axes


def _arr(rec: dict[str, Any], key: str) -> np.ndarray | None:
    v = rec.get(key)
    if v is None:
        return None
    try:
        a = np.asarray(v, dtype=float).reshape(-1, 2)
    except (TypeError, ValueError):
        return None
    return a if len(a) and np.all(np.isfinite(a)) else None


def _curve(rec: dict[str, Any], name: str) -> np.ndarray | None:
    curves = rec.get("curves")
    return _arr(curves, name) if isinstance(curves, dict) else None


def _e(v: Any) -> str:
    return f"{v:.2f} %" if isinstance(v, (int, float)) and math.isfinite(v) else "-"


def draw_measurement(ax, rec: dict[str, Any], first: bool = True, alpha: float = 1.0) -> None:
    """Draw one measurement record: target and simulation (if ``first``), measured points."""
    if first:
        t = _curve(rec, "target")
        if t is not None:
            ax.plot(t[:, 0], t[:, 1], "--", color=COLORS["target"], lw=1.5, label=f"target {rec.get('target')}")
        tp = _arr(rec, "target_points_mm")
        if tp is not None:
            ax.plot(tp[:, 0], tp[:, 1], "o", mfc="none", ms=6, color=COLORS["target"], label="target points")
        sim = rec.get("simulation") if isinstance(rec.get("simulation"), dict) else {}
        model = sim.get("model", "reduced")
        c = _curve(rec, "simulation")
        if c is not None:
            ax.plot(c[:, 0], c[:, 1], color=COLORS.get(model, COLORS["reduced"]), lw=2.0, label=f"simulation ({model})")
        sp = _arr(rec, "simulation_points_mm")
        if sp is not None:
            ax.plot(sp[:, 0], sp[:, 1], "s", ms=4, color=COLORS.get(model, COLORS["reduced"]))
        ax.plot([0], [0], "ks", ms=6)
    p = _arr(rec, "points_mm")
    if p is not None:
        ax.plot(np.r_[0.0, p[:, 0]], np.r_[0.0, p[:, 1]], "-o", color=COLORS["measured"], ms=4, lw=1.0, alpha=alpha,
                label="measured" if first else None)


def plot_measurement(rec: dict[str, Any]):
    """One measurement: measured vs simulated vs target; returns the figure."""
    fig, ax = figure(width_in=6.0, height_in=5.0)
    draw_measurement(ax, rec)
    shape_axes(ax, _title(rec))
    ax.legend(loc="best", fontsize=7)
    return fig


def _title(rec: dict[str, Any], n: int = 1) -> str:
    w = rec.get("winding_mm")
    w_txt = f"{w:g}" if isinstance(w, (int, float)) else "?"
    name = rec.get("design_name") or "design"
    rep = f", {n} measurements (latest E)" if n > 1 else ""
    return (f"{name}, w = {w_txt} mm{rep}\nE vs target {_e(rec.get('E_target_percent'))}, "
            f"vs simulation {_e(rec.get('E_simulation_percent'))}")


def plot_report(groups: dict[tuple[str, float | None], list[dict[str, Any]]]):
    """One panel per (design, winding): every measurement of it over the latest one's target and
    simulation; returns the figure."""
    n = len(groups)
    cols = min(3, n)
    rows = math.ceil(n / cols)
    fig, axes = figure(rows, cols, width_in=4.2 * cols, height_in=3.8 * rows, squeeze=False)
    for ax, (key, recs) in zip(axes.flat, groups.items()):
        latest = recs[-1]
        draw_measurement(ax, latest, first=True)
        for r in recs[:-1]:
            draw_measurement(ax, r, first=False, alpha=0.45)
        shape_axes(ax, _title(latest, len(recs)))
        ax.title.set_fontsize(8)
        ax.legend(loc="best", fontsize=6)
    for ax in list(axes.flat)[n:]:
        ax.set_visible(False)
    fig.tight_layout()
    return fig
