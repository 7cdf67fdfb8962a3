"""The data of the design viewer: one frame per winding of a sweep, in plain JSON-ready numbers.

Pure functions: shapes (and a target) in, a dict out. [`cr_design.viewer.page`][cr_design.viewer.page] turns the
dict into the HTML page; nothing here reads or writes files.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from cr_design.design import Design
from cr_design.metrics import representative_arclengths, target_error
from cr_design.shape import Shape

if TYPE_CHECKING:  # pragma: no cover - only for the type hints
    from cr_design.targets import Target

#: Decimal places kept for coordinates in the page (0.001 mm, far below what a screen shows).
COORD_DECIMALS = 3
#: Half-length of a drawn disc across the rod, as a multiple of the guide-hole offset R (as in
#: `cr_design.plotting.shapes.draw_shape`).
DISC_HALF_LENGTH_PER_R = 1.3


def default_windings(design: Design, frames: int = 60) -> NDArray[np.float64]:
    """The windings the viewer shows when none are given, mm.

    From 0 to 1.25 times the largest winding of the design (its own and its poses'; a quarter
    of L for a design at w = 0), in round steps of 0.5, 1, 2 or 5 mm (about ``frames`` of them),
    with the design's and the poses' windings added exactly. Every value is below l0 in size.
    Ordered from 0 outwards, the order a continuation sweep needs.
    """
    ws = [design.winding_mm, *(p.winding_mm for p in design.poses)]
    w_max = max(ws, key=abs)
    if w_max == 0.0:
        w_max = 0.25 * design.length_mm
    sign = 1.0 if w_max > 0 else -1.0
    stop = min(1.25 * abs(w_max), 0.98 * design.tendon_length_mm)
    step = next((s for s in (0.5, 1.0, 2.0, 5.0) if stop / s <= frames), 10.0)
    grid = np.arange(0.0, stop + 1e-9, step)
    extra = [abs(w) for w in ws if np.sign(w) in (0.0, sign)]
    values = np.unique(np.round(np.concatenate([grid, extra]), 9))
    return sign * values


def _xy(a: NDArray[np.float64]) -> list[list[float]]:
    return np.round(np.asarray(a, dtype=float).reshape(-1, 2), COORD_DECIMALS).tolist()


def frame(shape: Shape, target: Target | None = None, points: int = 6) -> dict[str, Any]:
    """One frame of the viewer: the shape at one winding, with its E against ``target``.

    Args:
        shape: a converged [`Shape`][cr_design.shape.Shape].
        target: a [`Target`][cr_design.targets.Target] of the rod's length, or None.
        points: M, the representative points for E.
    Returns:
        ``w`` (mm), ``T`` and ``Ta`` (N), ``rod`` (K x 2 mm), ``discs`` (N + 1 of [x, y, angle rad]),
        ``tendon``/``antagonist`` (P x 2 mm), ``rep`` (M x 2 mm), ``E`` (percent or None), ``z`` (mm^2);
        with friction also ``pieces`` (the taut tendon's piece tensions, base to tip, N), ``dir``
        (the slip branch, ``"wind"`` or ``"release"``) and ``stuck`` (the guides where it sticks,
        1-based).
    """
    err = target_error(shape, target, points) if target is not None else None
    angles = np.round(np.asarray(shape.disc_angle_rad, dtype=float), 6)
    discs = [[*xy, float(a)] for xy, a in zip(_xy(shape.disc_xy_mm), angles)]
    rep = shape.point_at(representative_arclengths(shape.length_mm, points))
    return {**_friction(shape),
        "w": float(shape.winding_mm),
        "T": round(float(shape.tension_N), 6),
        "Ta": round(float(shape.antagonist_tension_N), 6),
        "rod": _xy(shape.xy_mm),
        "discs": discs,
        "tendon": _xy(shape.tendon_xy_mm),
        "antagonist": [] if shape.antagonist_xy_mm is None else _xy(shape.antagonist_xy_mm),
        "rep": _xy(rep),
        "E": None if err is None else err.E_percent,
        "z": None if err is None else err.z_mm2,
    }


def _friction(shape: Shape) -> dict[str, Any]:
    """The frame's friction read-out: the taut tendon's piece tensions, the branch, the stuck guides."""
    if shape.design.tendon.friction_coefficient <= 0.0:
        return {}
    pieces = shape.segment_tensions_N if shape.winding_mm >= 0 else shape.info.get("antagonist_segment_tensions_N")
    return {"pieces": [] if pieces is None else [round(float(v), 6) for v in pieces],
            "dir": str(shape.info.get("direction", "wind")),
            "stuck": [int(g) for g in shape.info.get("stuck_guides", [])]}


def bounds(frames: list[dict[str, Any]], target_xy: list[list[float]], margin_mm: float) -> list[float]:
    """[xmin, ymin, xmax, ymax] over the frames' rod and tendons and the target, mm, with a margin."""
    pts = [p for f in frames for key in ("rod", "tendon", "antagonist") for p in f[key]] + target_xy
    pts += [p for f in frames for t in f.get("tendons", []) for p in t]
    arr = np.asarray(pts, dtype=float).reshape(-1, 2)
    lo, hi = arr.min(axis=0) - margin_mm, arr.max(axis=0) + margin_mm
    return [float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1])]


def target_data(target: Target | None, points: int = 6) -> dict[str, Any] | None:
    """The page's target: its spec, dense polyline (400 x 2 mm) and M points (M x 2 mm), or None."""
    if target is None:
        return None
    _, dense = target.samples(400)
    _, rep = target.representative_points(points)
    return {"spec": target.spec, "xy": _xy(dense), "rep": _xy(rep)}


def view_data(design: Design, shapes: list[Shape], target: Target | None = None, points: int = 6,
              title: str = "design", path: bool = False) -> dict[str, Any]:
    """Everything the viewer page draws, for the converged shapes of a sweep.

    Args:
        design: the design (its winding selects the frame shown first).
        shapes: the sweep's shapes, any order (``path``: in the order of the path, e.g. wind then
            release, which the slider then walks); those not converged are left out.
        target: a [`Target`][cr_design.targets.Target] of the rod's length, or None.
        points: M, the representative points for E.
        title: the page's title (the design file's name).
        path: keep the shapes' order (a wind-and-release path) instead of sorting them by w.
    Returns:
        A JSON-ready dict: ``title``, ``design`` (segments, crossings, rod diameter, R, disc
        thickness and drawn half-length, L, l0), ``target`` (spec, dense polyline and M points, or
        None), ``frames`` (ascending in w, or in path order), ``path``, ``mu`` (the friction
        coefficient), ``start`` (index of the frame nearest the design's
        winding), ``bounds`` ([xmin, ymin, xmax, ymax] over every frame and the target, mm).
    Raises:
        ValueError: no shape converged.
    """
    ok = [s for s in shapes if s.converged]
    if not path:
        ok.sort(key=lambda s: s.winding_mm)
    if not ok:
        raise ValueError("no converged shape to show")
    frames = [frame(s, target, points) for s in ok]
    ws = np.array([f["w"] for f in frames])
    tgt = target_data(target, points)
    half = DISC_HALF_LENGTH_PER_R * design.discs.radius_mm
    return {
        "title": title,
        "points": points,
        "path": bool(path),
        "mu": design.tendon.friction_coefficient,
        "design": {
            "segments_mm": list(design.segments_mm),
            "crossings": list(design.crossings),
            "rod_diameter_mm": design.rod.diameter_mm,
            "disc_radius_mm": design.discs.radius_mm,
            "disc_thickness_mm": design.discs.thickness_mm,
            "disc_half_length_mm": half,
            "length_mm": design.length_mm,
            "tendon_length_mm": round(design.tendon_length_mm, 6),
        },
        "target": tgt,
        "frames": frames,
        "start": int(np.argmin(np.abs(ws - design.winding_mm))),
        "bounds": bounds(frames, tgt["xy"] if tgt else [], half + design.rod.diameter_mm),
    }

