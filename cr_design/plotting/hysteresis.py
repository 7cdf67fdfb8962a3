"""The hysteresis loop of a reversing sweep with friction: tip angle and tendon tensions vs winding."""

from __future__ import annotations

import numpy as np

from cr_design.plotting.shapes import draw_shape
from cr_design.plotting.style import COLORS, figure, shape_axes

_DIRECTION_COLORS = {"wind": COLORS["reduced"], "release": COLORS["exudyn"]}


def _runs(shapes) -> list[tuple[str, list[int]]]:
    """Consecutive converged steps of one direction, each run sharing its first point with the last."""
    runs: list[tuple[str, list[int]]] = []
    for i, s in enumerate(shapes):
        if not s.converged:
            continue
        d = s.info.get("direction") or (runs[-1][0] if runs else "wind")
        if runs and runs[-1][0] == d:
            runs[-1][1].append(i)
        else:
            runs.append((d, ([runs[-1][1][-1]] if runs else []) + [i]))
    return runs


def plot_hysteresis(shapes, title: str | None = None):
    """Tip angle vs winding (wind and release runs coloured, steps where the tendon sticks marked),
    the first and last pieces' tensions vs winding, and the shapes at the largest winding.

    Args:
        shapes: the Shapes of a sweep in order (with ``info["direction"]`` and ``info["stuck_guides"]``).
        title: figure title.

    Returns:
        The matplotlib figure.
    """
    shapes = list(shapes)
    fig, (axa, axt, axs) = figure(1, 3, width_in=14.0, height_in=4.5)
    ws = np.array([s.winding_mm for s in shapes])
    tip = np.degrees([s.disc_angle_rad[-1] for s in shapes])
    first = np.array([s.piece_tensions_N[0] for s in shapes])
    last = np.array([s.piece_tensions_N[-1] for s in shapes])
    seen = set()
    for d, idx in _runs(shapes):
        label = None if d in seen else d
        seen.add(d)
        c = _DIRECTION_COLORS.get(d, "k")
        axa.plot(ws[idx], tip[idx], "-o", ms=2.5, color=c, label=label)
        axt.plot(ws[idx], first[idx], "-", color=c, label=None if label is None else f"first piece (motor), {d}")
        axt.plot(ws[idx], last[idx], "--", color=c, label=None if label is None else f"last piece (tip), {d}")
    stuck = [i for i, s in enumerate(shapes) if s.converged and s.info.get("stuck_guides")]
    if stuck:
        axa.plot(ws[stuck], tip[stuck], "ks", ms=4, mfc="none", label="tendon sticks at a guide")
    bad = [i for i, s in enumerate(shapes) if not s.converged]
    if bad:
        axa.plot(ws[bad], np.zeros(len(bad)), "rx", label="not converged")
    mu = shapes[0].design.tendon.friction_coefficient if shapes else 0.0
    axa.set_xlabel("winding w (mm)")
    axa.set_ylabel("tip angle (deg)")
    axa.set_title(f"hysteresis, mu = {mu:g}")
    axa.legend(loc="best", fontsize=7)
    axt.set_xlabel("winding w (mm)")
    axt.set_ylabel("tension (N)")
    axt.legend(loc="best", fontsize=7)
    top = max(range(len(shapes)), key=lambda i: (shapes[i].converged, ws[i]), default=None)
    if top is not None:
        same = [i for i, s in enumerate(shapes) if s.converged and abs(ws[i] - ws[top]) < 1e-9]
        for i in same[:1]:
            draw_shape(axs, shapes[i], color=_DIRECTION_COLORS["wind"], label=f"w = {ws[i]:g} mm")
    mid = ws.min() + 0.5 * (ws.max() - ws.min()) if len(ws) else 0.0
    for d in ("wind", "release"):
        pick = [i for i, s in enumerate(shapes) if s.converged and s.info.get("direction") == d]
        if pick:
            i = min(pick, key=lambda k: abs(ws[k] - mid))
            axs.plot(shapes[i].x_mm, shapes[i].y_mm, color=_DIRECTION_COLORS[d], lw=1.2,
                     label=f"w = {ws[i]:g} mm, {d}")
    axs.plot([0], [0], "ks", ms=6)
    shape_axes(axs, title)
    axs.legend(loc="best", fontsize=7)
    return fig
