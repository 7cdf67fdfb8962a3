"""Points measured on a photo, and their conversion from image pixels into the clamp frame in mm.

A photo of the robot from a fixed camera, square to the bending plane, shows the base of the rod
(where it leaves the clamp), a point on the straight rod's axis (any point on the line along
which the straight rod runs, on the rod's side of the base), the two ends of a scale bar of
known length, and the representative points on the rod. Their pixel coordinates (x to the right,
y down, as every image tool gives them) come from a CSV (this module) or from coloured markers
([`cr_design.measure.photo`][cr_design.measure.photo]).

The CSV (ImageJ, Click Measure or any other clicking tool, exported as text)::

    # scale_mm = 50          (optional: the scale bar's length; else --scale-mm)
    label,x,y
    base,412.0,630.5
    axis,1288.1,628.9
    scale_start,400.2,900.0
    scale_end,650.7,901.3
    p1,470.3,612.8
    p2,...

Column names are matched case-insensitively (``label``/``name``/``role``, ``x``/``x_px``,
``y``/``y_px``; further columns are ignored). The representative points are ``p1``..``pM`` from the
base toward the tip (rows in any order). Without a label column the rows are read in the fixed
order base, axis, scale_start, scale_end, then the representative points from base to tip.

The image-to-clamp transform is a similarity (rotation, uniform scale, translation): the base is
the origin, +x points from the base toward the axis point, +y is 90 degrees counter-clockwise
from +x as the image is displayed (``mirror=True`` flips it, for a camera behind the robot), and
the scale is the scale bar's length over its length in pixels.
"""

from __future__ import annotations

import csv
import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from cr_design.errors import InputError

#: Fewest representative points a measurement needs.
MIN_POINTS = 3
#: The fixed labels, in the order used when a CSV has no label column.
FIXED_LABELS = ("base", "axis", "scale_start", "scale_end")
_POINT_LABEL = re.compile(r"^p(\d+)$")
_SCALE_COMMENT = re.compile(r"scale_mm\s*[=:]\s*([^\s,;]+)", re.IGNORECASE)
_LABEL_COLS = ("label", "name", "role")
_X_COLS = ("x", "x_px", "xpx", "x (px)")
_Y_COLS = ("y", "y_px", "ypx", "y (px)")


@dataclass(frozen=True, eq=False)
class PixelPoints:
    """The measured pixel coordinates (x right, y down) of one photo.

    Attributes:
        base_px: the rod's base, shape (2,).
        axis_px: a point on the straight rod's axis, shape (2,).
        scale_px: the two ends of the scale bar, shape (2, 2).
        points_px: the representative points, shape (M, 2); ordered from base to tip when
            ``ordered`` is true (a CSV), in any order otherwise (detected markers).
        scale_mm: the scale bar's length, mm, if the source states it (else ``None``).
        ordered: whether ``points_px`` is already in order along the rod.
        source: ``"points"`` (a CSV) or ``"photo"`` (detected markers).
    """

    base_px: NDArray[np.float64]
    axis_px: NDArray[np.float64]
    scale_px: NDArray[np.float64]
    points_px: NDArray[np.float64]
    scale_mm: float | None = None
    ordered: bool = True
    source: str = "points"

    def __post_init__(self) -> None:
        for name, shape in (("base_px", (2,)), ("axis_px", (2,)), ("scale_px", (2, 2))):
            arr = np.array(getattr(self, name), dtype=float)
            if arr.shape != shape or not np.all(np.isfinite(arr)):
                raise InputError(f"{name}: expected finite pixel coordinates of shape {shape}, got {arr.shape}")
            object.__setattr__(self, name, arr)
        pts = np.array(self.points_px, dtype=float).reshape(-1, 2)
        if not np.all(np.isfinite(pts)):
            raise InputError("points: pixel coordinates must be finite")
        if len(pts) < MIN_POINTS:
            raise InputError(f"points: need at least {MIN_POINTS} representative points (p1..pM), got {len(pts)}")
        object.__setattr__(self, "points_px", pts)
        if self.scale_mm is not None:
            object.__setattr__(self, "scale_mm", check_scale_mm(self.scale_mm))


def check_scale_mm(value: object, option: str = "scale_mm") -> float:
    """A scale-bar length: a finite number > 0 mm."""
    try:
        v = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise InputError(f"{option}: the scale bar's length must be a number in mm, got {value!r}") from None
    if not math.isfinite(v) or v <= 0.0:
        raise InputError(f"{option}: the scale bar's length must be a finite number > 0 mm, got {value!r}")
    return v


@dataclass(frozen=True)
class ImageFrame:
    """The similarity transform between image pixels and the clamp frame.

    Attributes:
        origin_px: the base in the image, shape (2,), px.
        angle_rad: direction of the clamp frame's +x in the image (atan2 of the image vector), rad.
        mm_per_px: scale, mm per pixel.
        mirror: whether +y is clockwise (instead of counter-clockwise) from +x as displayed.
    """

    origin_px: tuple[float, float]
    angle_rad: float
    mm_per_px: float
    mirror: bool = False

    def _axes(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        ex = np.array([math.cos(self.angle_rad), math.sin(self.angle_rad)])
        ey = np.array([ex[1], -ex[0]])  # counter-clockwise on screen (image y points down)
        return ex, (-ey if self.mirror else ey)

    def to_mm(self, px: NDArray[np.float64]) -> NDArray[np.float64]:
        """Pixel coordinates, shape (..., 2), to clamp-frame mm, shape (..., 2)."""
        ex, ey = self._axes()
        d = np.asarray(px, dtype=float) - np.asarray(self.origin_px)
        return self.mm_per_px * np.stack([d @ ex, d @ ey], axis=-1)

    def to_px(self, mm: NDArray[np.float64]) -> NDArray[np.float64]:
        """Clamp-frame mm, shape (..., 2), to pixel coordinates, shape (..., 2)."""
        ex, ey = self._axes()
        m = np.asarray(mm, dtype=float) / self.mm_per_px
        return np.asarray(self.origin_px) + m[..., :1] * ex + m[..., 1:2] * ey


def image_frame(points: PixelPoints, scale_mm: float | None = None, mirror: bool = False) -> ImageFrame:
    """The transform defined by the base, the axis point and the scale bar.

    Args:
        points: the measured pixel points.
        scale_mm: the scale bar's length, mm; overrides ``points.scale_mm``.
        mirror: flip +y (camera behind the bending plane).

    Raises:
        InputError: no scale length, a scale bar or base-to-axis distance of (nearly) zero pixels.
    """
    if scale_mm is not None:
        length = check_scale_mm(scale_mm, "--scale-mm")
    elif points.scale_mm is not None:
        length = points.scale_mm
    else:
        raise InputError("--scale-mm: the scale bar's length is not stated (pass --scale-mm MM or '# scale_mm = MM' in the CSV)")
    bar_px = float(np.hypot(*(points.scale_px[1] - points.scale_px[0])))
    if bar_px < 1.0:
        raise InputError(f"scale: the scale bar's ends are {bar_px:.3g} px apart; a scale bar of zero length cannot set the scale")
    d = points.axis_px - points.base_px
    if float(np.hypot(*d)) < 1.0:
        raise InputError("axis: the axis point coincides with the base; it must lie on the straight rod's axis, away from the base")
    return ImageFrame((float(points.base_px[0]), float(points.base_px[1])), math.atan2(d[1], d[0]), length / bar_px, bool(mirror))


# ---------------------------------------------------------------------------------------------
def _find(header: list[str], names: tuple[str, ...]) -> int | None:
    low = [h.strip().lower() for h in header]
    for n in names:
        if n in low:
            return low.index(n)
    return None


def _number(text: str, where: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise InputError(f"{where}: expected a pixel coordinate, got {text!r}") from None
    if not math.isfinite(v):
        raise InputError(f"{where}: pixel coordinates must be finite, got {text!r}")
    return v


def parse_points_csv(text: str, name: str = "points CSV") -> PixelPoints:
    """Parse the text of a points CSV (see the module docstring).

    Raises:
        InputError: missing labels (base, axis, scale_start, scale_end), fewer than
            `MIN_POINTS` representative points, gaps or duplicates in p1..pM, bad numbers.
    """
    scale_mm = None
    rows: list[tuple[int, list[str]]] = []
    for i, line in enumerate(text.splitlines(), start=1):
        stripped = line.strip()
        if stripped.startswith("#"):
            m = _SCALE_COMMENT.search(stripped)
            if m:
                scale_mm = check_scale_mm(m.group(1), f"{name}: scale_mm")
            continue
        if stripped:
            rows.append((i, next(csv.reader([line]))))
    if not rows:
        raise InputError(f"{name}: no points; expected rows label,x,y with base, axis, scale_start, scale_end, p1..pM")
    header = rows[0][1]
    ix, iy, il = _find(header, _X_COLS), _find(header, _Y_COLS), _find(header, _LABEL_COLS)
    if ix is None or iy is None:  # no header: label,x,y if the first cell is not a number, else x,y
        try:
            float(header[0])
            il, ix, iy = None, 0, 1
        except (ValueError, IndexError):
            il, ix, iy = 0, 1, 2
    else:
        rows = rows[1:]
    labelled: dict[str, NDArray[np.float64]] = {}
    ordered: list[NDArray[np.float64]] = []
    for lineno, row in rows:
        where = f"{name}: line {lineno}"
        if len(row) <= max(ix, iy, il if il is not None else 0):
            raise InputError(f"{where}: expected {'label,x,y' if il is not None else 'x,y'}, got {','.join(row)!r}")
        xy = np.array([_number(row[ix].strip(), where), _number(row[iy].strip(), where)])
        if il is None:
            ordered.append(xy)
            continue
        label = row[il].strip().lower()
        if label in labelled:
            raise InputError(f"{where}: label {label!r} appears twice")
        if label not in FIXED_LABELS and not _POINT_LABEL.match(label):
            raise InputError(f"{where}: unknown label {label!r}; allowed: {', '.join(FIXED_LABELS)}, p1..pM")
        labelled[label] = xy
    if il is None:
        if len(ordered) < len(FIXED_LABELS):
            raise InputError(f"{name}: an unlabelled CSV needs rows base, axis, scale_start, scale_end, p1..pM; got {len(ordered)} rows")
        labelled = dict(zip(FIXED_LABELS, ordered))
        labelled.update({f"p{m}": xy for m, xy in enumerate(ordered[len(FIXED_LABELS):], start=1)})
    missing = [lab for lab in FIXED_LABELS if lab not in labelled]
    if missing:
        raise InputError(f"{name}: missing label(s) {', '.join(missing)}; needed: {', '.join(FIXED_LABELS)} and p1..pM")
    idx = sorted(int(_POINT_LABEL.match(k).group(1)) for k in labelled if _POINT_LABEL.match(k))
    if idx != list(range(1, len(idx) + 1)):
        gaps = sorted(set(range(1, (max(idx) if idx else 0) + 1)) - set(idx))
        raise InputError(f"{name}: representative points must be p1..pM without gaps; missing {', '.join(f'p{g}' for g in gaps)}")
    if len(idx) < MIN_POINTS:
        raise InputError(f"{name}: need at least {MIN_POINTS} representative points (p1..pM), got {len(idx)}")
    return PixelPoints(
        base_px=labelled["base"],
        axis_px=labelled["axis"],
        scale_px=np.array([labelled["scale_start"], labelled["scale_end"]]),
        points_px=np.array([labelled[f"p{m}"] for m in idx]),
        scale_mm=scale_mm,
        ordered=True,
        source="points",
    )


def read_points_csv(path: str | Path) -> PixelPoints:
    """Read a points CSV file (see [`parse_points_csv`][cr_design.measure.points.parse_points_csv])."""
    from cr_design.reading import read_text

    p = Path(path)
    text = read_text(p, "--points")
    return parse_points_csv(text, f"--points {p.name}")


def format_points_csv(points: PixelPoints) -> str:
    """The CSV text of ``points`` (labelled; the inverse of [`parse_points_csv`][cr_design.measure.points.parse_points_csv])."""
    lines = []
    if points.scale_mm is not None:
        lines.append(f"# scale_mm = {points.scale_mm:.6g}")
    lines.append("label,x,y")
    fixed = (points.base_px, points.axis_px, points.scale_px[0], points.scale_px[1])
    for lab, xy in zip(FIXED_LABELS, fixed):
        lines.append(f"{lab},{xy[0]:.3f},{xy[1]:.3f}")
    for m, xy in enumerate(points.points_px, start=1):
        lines.append(f"p{m},{xy[0]:.3f},{xy[1]:.3f}")
    return "\n".join(lines) + "\n"


def to_clamp_frame(points: PixelPoints, length_mm: float, scale_mm: float | None = None,
                   mirror: bool = False) -> tuple[NDArray[np.float64], ImageFrame]:
    """The representative points in the clamp frame, ordered base to tip, and the transform used.

    Unordered points (detected markers) are put in order along the rod
    (`cr_design.measure.order.order_along_rod`); every order is checked against the rod's
    arc spacing L / (M + 1) (`cr_design.measure.order.check_spacing`).

    Args:
        points: the pixel points.
        length_mm: rod length L, mm.
        scale_mm: the scale bar's length, mm (overrides the one the source states).
        mirror: flip +y (camera behind the bending plane).

    Returns:
        (points, shape (M, 2), mm; the image frame).
    """
    from cr_design.measure.order import check_spacing, order_along_rod

    frame = image_frame(points, scale_mm, mirror)
    mm = frame.to_mm(points.points_px)
    if not points.ordered:
        mm = mm[order_along_rod(mm)]
    check_spacing(mm, length_mm, "photo markers" if points.source == "photo" else "points")
    return mm, frame
