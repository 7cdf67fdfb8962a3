"""The viewer of a design of several motors: one slider per motor over a grid of windings.

A design of K >= 2 motors bends under K windings at once, so the page precomputes a grid: motor
k's windings ``grid[k]`` (`default_motor_grid`), every combination in row-major order (motor
0's index varies slowest), one frame each. The page shows one slider per motor and draws the
frame of the sliders' combination; a combination that did not converge is shown as such. A
one-motor design keeps its one slider over a sweep ([`view_data`][cr_design.viewer.frames.view_data]).
"""

from __future__ import annotations

import itertools
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from cr_design.design import Design
from cr_design.shape import Shape
from cr_design.tendons import route_length_mm
from cr_design.viewer.frames import COORD_DECIMALS, DISC_HALF_LENGTH_PER_R, bounds, frame, target_data

if TYPE_CHECKING:  # pragma: no cover - only for the type hints
    from cr_design.targets import Target

#: Most frames of a grid (the page holds every one of them).
MAX_GRID_FRAMES = 2500


def motor_limits_mm(design: Design) -> tuple[float, ...]:
    """Each motor's limit l0, mm: the shortest straight path of the tendons it winds, length K."""
    out = [np.inf] * design.n_motors
    for r in design.routes:
        out[r.motor] = min(out[r.motor], route_length_mm(design.segments_mm, r))
    return tuple(float(v) for v in out)


def default_motor_grid(design: Design, per_motor: int = 9) -> tuple[NDArray[np.float64], ...]:
    """Each motor's windings on the grid, mm: ``per_motor`` values from 0 to 1.25 times the
    largest |winding| of that motor (its design's and poses'; a quarter of L when they are all 0),
    on its sign's side, below 0.98 of its l0, with those windings added exactly."""
    grids = []
    for k, l0 in enumerate(motor_limits_mm(design)):
        ws = [design.windings_mm[k], *(p.windings_mm[k] for p in design.poses)]
        w_max = max(ws, key=abs)
        if w_max == 0.0:
            w_max = 0.25 * design.length_mm
        sign = 1.0 if w_max > 0 else -1.0
        stop = min(1.25 * abs(w_max), 0.98 * l0)
        extra = [abs(w) for w in ws if np.sign(w) in (0.0, sign) and abs(w) <= stop]
        values = np.unique(np.round(np.concatenate([np.linspace(0.0, stop, per_motor), extra]), 9))
        grids.append(sign * values)
    return tuple(grids)


def grid_windings(grid: tuple[NDArray[np.float64], ...] | list[list[float]]) -> list[tuple[float, ...]]:
    """Every combination of the motors' windings, row-major (motor 0 slowest), mm."""
    return [tuple(float(w) for w in combo) for combo in itertools.product(*grid)]


def motor_frame(shape: Shape, windings_mm: tuple[float, ...], target: Target | None = None,
                points: int = 6) -> dict[str, Any]:
    """One frame of a K-motor page: [`frame`][cr_design.viewer.frames.frame] with ``ws`` (the K windings,
    mm), ``tendons`` (each route's path, P_t x 2 mm) and ``Ts`` (each route's tension, N)."""
    paths = shape.tendon_vertices_mm if shape.tendon_vertices_mm is not None else (shape.tendon_xy_mm,)
    return {**frame(shape, target, points), "ws": [float(w) for w in windings_mm],
            "tendons": [_xy(v) for v in paths], "Ts": [round(float(t), 6) for t in shape.tensions_N]}


def _xy(a) -> list[list[float]]:
    return np.round(np.asarray(a, dtype=float).reshape(-1, 2), COORD_DECIMALS).tolist()


def motors_view_data(design: Design, shapes: list[Shape], grid: tuple[NDArray[np.float64], ...] | list[list[float]],
                     target: Target | None = None, points: int = 6, title: str = "design") -> dict[str, Any]:
    """Everything the viewer page draws for a design of K motors, one slider each.

    Args:
        design: the design (its windings select the frame shown first).
        shapes: one shape per combination of `grid_windings` (``grid``), in that order; those not
            converged become ``null`` frames.
        grid: each motor's windings, mm, length K.
        target: a target of the rod's length, or None.
        points: M, the representative points for E.
        title: the page's title.
    Returns:
        The dict of [`view_data`][cr_design.viewer.frames.view_data] with ``frames`` in grid order
        (``null`` where not converged; each with ``ws``, its K windings), and ``motors`` (per motor
        its ``windings`` and ``l0``), ``start`` the frame nearest the design's windings.
    Raises:
        ValueError: the grid does not fit the design or the shapes, or no shape converged.
    """
    k = design.n_motors
    grid = [list(map(float, g)) for g in grid]
    if len(grid) != k or not all(grid):
        raise ValueError(f"grid: expected {k} non-empty lists of windings (one per motor), got {len(grid)}")
    combos = grid_windings(grid)
    if len(combos) > MAX_GRID_FRAMES:
        raise ValueError(f"grid: {len(combos)} combinations, at most {MAX_GRID_FRAMES} fit in one page")
    if len(shapes) != len(combos):
        raise ValueError(f"shapes: expected {len(combos)} (one per grid combination), got {len(shapes)}")
    frames: list[dict[str, Any] | None] = []
    for combo, s in zip(combos, shapes):
        frames.append(motor_frame(s, combo, target, points) if s.converged else None)
    ok = [f for f in frames if f is not None]
    if not ok:
        raise ValueError("no converged shape to show")
    tgt = target_data(target, points)
    half = DISC_HALF_LENGTH_PER_R * design.discs.radius_mm
    dist = [np.inf if f is None else float(np.sum((np.array(c) - np.array(design.windings_mm)) ** 2))
            for c, f in zip(combos, frames)]
    return {
        "title": title, "points": points, "path": False, "mu": design.tendon.friction_coefficient,
        "design": {
            "segments_mm": list(design.segments_mm),
            "crossings": sorted({j for r in design.routes for j in r.crossings}),
            "rod_diameter_mm": design.rod.diameter_mm, "disc_radius_mm": design.discs.radius_mm,
            "disc_thickness_mm": design.discs.thickness_mm, "disc_half_length_mm": half,
            "length_mm": design.length_mm, "tendon_length_mm": round(min(motor_limits_mm(design)), 6),
        },
        "motors": [{"windings": g, "l0": round(l0, 6)} for g, l0 in zip(grid, motor_limits_mm(design))],
        "routes": [{"motor": r.motor, "end_disc": r.end_disc, "offset_mm": r.offset_mm} for r in design.routes],
        "target": tgt,
        "frames": frames,
        "start": int(np.argmin(dist)),
        "bounds": bounds(ok, tgt["xy"] if tgt else [], half + design.rod.diameter_mm),
    }
