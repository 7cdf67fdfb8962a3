"""An animation of the rod as the winding sweeps through a design's poses (GIF, PillowWriter)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from cr_design.plotting.shapes import draw_shape
from cr_design.plotting.style import COLORS, figure, shape_axes

_POSE_COLORS = ("#17becf", "#bcbd22", "#e377c2", "#8c564b", "#7f7f7f", "#9467bd")


def _limits(shapes, targets, margin_mm: float):
    xs = [np.asarray(s.x_mm) for s in shapes] + [np.asarray(t.x_mm) for t in targets]
    ys = [np.asarray(s.y_mm) for s in shapes] + [np.asarray(t.y_mm) for t in targets]
    x = np.concatenate(xs)
    y = np.concatenate(ys)
    return (x.min() - margin_mm, x.max() + margin_mm), (y.min() - margin_mm, y.max() + margin_mm)


def animate_sweep(shapes: Sequence, targets: Sequence, pose_windings_mm: Sequence[float], path: str | Path,
                  fps: int = 8, title: str = "") -> Path:
    """Write a GIF of ``shapes`` (one frame each, in order) with every target pose overlaid.

    The target of the pose whose winding is nearest to the frame's winding is highlighted.

    Args:
        shapes: converged [`cr_design.shape.Shape`][cr_design.shape.Shape] objects of one design, one per frame.
        targets: the pose targets ([`cr_design.targets.Target`][cr_design.targets.Target]), length P.
        pose_windings_mm: the winding of each pose, length P, mm.
        path: the ``.gif`` file to write.
        fps: frames per second.
        title: figure title.

    Returns:
        The path written.
    """
    from matplotlib.animation import FuncAnimation, PillowWriter

    if not shapes:
        raise ValueError("animate_sweep: no shapes to animate")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig, ax = figure(width_in=5.5, height_in=4.2)
    margin = shapes[0].design.discs.radius_mm * 1.5
    xlim, ylim = _limits(shapes, targets, margin)
    windings = np.asarray(pose_windings_mm, dtype=float)

    def draw(i: int):
        ax.clear()
        sh = shapes[i]
        near = int(np.argmin(np.abs(windings - sh.winding_mm))) if len(windings) else -1
        for k, (t, w) in enumerate(zip(targets, windings)):
            hi = k == near and abs(w - sh.winding_mm) < 3.0
            ax.plot(t.x_mm, t.y_mm, "--", color=_POSE_COLORS[k % len(_POSE_COLORS)], lw=2.2 if hi else 1.0,
                    alpha=1.0 if hi else 0.6, label=f"pose {k + 1}: {t.spec} (w = {w:.1f} mm)")
        draw_shape(ax, sh, color=COLORS["reduced"], label=f"rod, w = {sh.winding_mm:.1f} mm")
        ax.plot([0], [0], "ks", ms=5)
        shape_axes(ax, title or None)
        ax.set_xlim(*xlim)
        ax.set_ylim(*ylim)
        ax.set_aspect("equal", adjustable="box")
        ax.legend(loc="upper right", fontsize=6)
        return []

    anim = FuncAnimation(fig, draw, frames=len(shapes), blit=False)
    try:
        anim.save(str(path), writer=PillowWriter(fps=fps), dpi=110)
    finally:
        import matplotlib.pyplot as plt

        plt.close(fig)
    return path


def sweep_windings(pose_windings_mm: Sequence[float], frames: int, back: bool = True) -> np.ndarray:
    """Windings of an animation: from 0 through every pose to the last one (and back), shape (F,), mm.

    The poses themselves are always frames, so that each pose is shown exactly.
    """
    w_max = max(float(max(pose_windings_mm)), 1.0)
    forward = np.union1d(np.linspace(0.0, w_max, max(frames, 2)), np.asarray(pose_windings_mm, dtype=float))
    return np.concatenate([forward, forward[-2:0:-1]]) if back else forward
