"""Automatic detection of coloured markers in a photo (Pillow reads the image, scipy.ndimage labels the
markers, numpy does the rest).

Four marker colours, told apart by hue (HSV), each a round sticker (best with a thin white rim):

============  =======  ================================================================
role          colour   where
============  =======  ================================================================
``point``     red      on the rod at each representative point s_m = m L / (M + 1)
``base``      blue     on the rod at its base (the clamp face), exactly one
``axis``      green    on the straight rod's axis, on the rod's side of the base, one
``scale``     yellow   the two ends of the scale bar, exactly two
============  =======  ================================================================

A pixel belongs to a role when its hue is within ``hue_tol_deg`` of the role's hue and its
saturation and value pass the thresholds; 8-connected pixels form a blob; blobs smaller than
``min_area_px`` (noise) or than ``min_area_ratio`` times the largest blob are dropped; the
centre of a marker is its blob's centroid (pixel (i, j) covers [i, i + 1) x [j, j + 1), so its
centre is at i + 0.5, j + 0.5). The scale bar's length comes from ``--scale-mm`` or from the
image's metadata (a PNG text field or a JPEG comment ``scale_mm=50``).
"""

from __future__ import annotations

import io
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from cr_design.errors import InputError
from cr_design.measure.points import MIN_POINTS, PixelPoints, check_scale_mm

#: Largest photo file read, bytes.
MAX_PHOTO_BYTES = 64 * 2**20
#: Largest photo read, pixels (50 megapixels; phone cameras take 12-50).
MAX_PHOTO_PIXELS = 50_000_000
ROLES = ("point", "base", "axis", "scale")
_COUNTS = {"base": 1, "axis": 1, "scale": 2}
_SCALE_META = re.compile(r"scale_mm\s*[=:]\s*([0-9.eE+-]+)")


@dataclass(frozen=True)
class MarkerColors:
    """Marker hues and the thresholds that pick them out of a photo."""

    point_hue_deg: float = 0.0
    """Hue of the representative-point markers (red), degrees."""
    base_hue_deg: float = 220.0
    """Hue of the base marker (blue), degrees."""
    axis_hue_deg: float = 120.0
    """Hue of the axis marker (green), degrees."""
    scale_hue_deg: float = 55.0
    """Hue of the two scale-bar markers (yellow), degrees."""
    hue_tol_deg: float = 22.0
    """Half-width of each hue window, degrees."""
    min_saturation: float = 0.45
    """Smallest saturation (0..1) of a marker pixel."""
    min_value: float = 0.30
    """Smallest value (brightness, 0..1) of a marker pixel."""
    min_area_px: int = 8
    """Blobs of fewer pixels are noise."""
    min_area_ratio: float = 0.15
    """Blobs smaller than this fraction of the largest blob are noise."""

    def __post_init__(self) -> None:
        hues = [self.point_hue_deg, self.base_hue_deg, self.axis_hue_deg, self.scale_hue_deg]
        for i, a in enumerate(hues):
            for b in hues[i + 1:]:
                gap = abs((a - b + 180.0) % 360.0 - 180.0)
                if gap < 2 * self.hue_tol_deg:
                    raise InputError(f"marker colours: hues {a:g} and {b:g} deg are closer than 2 x hue_tol_deg = {2 * self.hue_tol_deg:g} deg")
        if not 0.0 <= self.min_saturation < 1.0 or not 0.0 <= self.min_value < 1.0:
            raise InputError("marker colours: min_saturation and min_value must be in [0, 1)")

    def hue_deg(self, role: str) -> float:
        """The hue of ``role`` (one of `ROLES`), degrees."""
        return {"point": self.point_hue_deg, "base": self.base_hue_deg,
                "axis": self.axis_hue_deg, "scale": self.scale_hue_deg}[role]


@dataclass(frozen=True)
class Blob:
    """One connected patch of marker colour."""

    role: str
    """Which marker colour."""
    center_px: tuple[float, float]
    """Centroid (x right, y down), px."""
    area_px: int
    """Number of pixels."""


def hsv(rgb: NDArray) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Hue (degrees, 0..360), saturation and value (0..1) of an RGB image of shape (H, W, 3), 0..255."""
    a = np.asarray(rgb, dtype=float) / 255.0
    r, g, b = a[..., 0], a[..., 1], a[..., 2]
    mx, mn = a.max(axis=-1), a.min(axis=-1)
    c = mx - mn
    safe = np.where(c > 0, c, 1.0)
    h = np.where(mx == r, ((g - b) / safe) % 6.0, np.where(mx == g, (b - r) / safe + 2.0, (r - g) / safe + 4.0))
    h = np.where(c > 0, 60.0 * h, 0.0)
    s = np.where(mx > 0, c / np.where(mx > 0, mx, 1.0), 0.0)
    return h, s, mx


def label_components(mask: NDArray[np.bool_]) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.int64]]:
    """8-connected components of a boolean image (``scipy.ndimage.label``).

    Args:
        mask: shape (H, W).

    Returns:
        (rows, cols, component) of every mask pixel in raster order, each of shape (P,);
        components are 0..C-1, numbered in the raster order of their first pixel.
    """
    from scipy import ndimage

    mask = np.asarray(mask, dtype=bool)
    labels, _ = ndimage.label(mask, structure=np.ones((3, 3), dtype=bool))
    ys, xs = np.nonzero(mask)
    return ys.astype(np.int64), xs.astype(np.int64), labels[ys, xs].astype(np.int64) - 1


def find_blobs(rgb: NDArray, colors: MarkerColors = MarkerColors()) -> dict[str, list[Blob]]:
    """All marker blobs of every role in an RGB image, shape (H, W, 3), values 0..255."""
    hue, sat, val = hsv(rgb)
    good = (sat >= colors.min_saturation) & (val >= colors.min_value)
    found: dict[str, list[Blob]] = {}
    for role in ROLES:
        gap = np.abs((hue - colors.hue_deg(role) + 180.0) % 360.0 - 180.0)
        ys, xs, comp = label_components(good & (gap <= colors.hue_tol_deg))
        if len(comp) == 0:
            found[role] = []
            continue
        area = np.bincount(comp)
        cx = np.bincount(comp, weights=xs + 0.5) / area
        cy = np.bincount(comp, weights=ys + 0.5) / area
        found[role] = [Blob(role, (float(cx[i]), float(cy[i])), int(area[i])) for i in range(len(area))]
    largest = max((b.area_px for blobs in found.values() for b in blobs), default=0)
    floor = max(colors.min_area_px, colors.min_area_ratio * largest)
    return {role: [b for b in blobs if b.area_px >= floor] for role, blobs in found.items()}


def _names(role: str, colors: MarkerColors) -> str:
    return {"base": "base marker (blue)", "axis": "axis marker (green)", "scale": "scale-bar markers (yellow)",
            "point": "point markers (red)"}[role] if colors == MarkerColors() else f"{role} markers (hue {colors.hue_deg(role):g} deg)"


def detect_markers(rgb: NDArray, colors: MarkerColors = MarkerColors(), expected_points: int | None = None,
                   scale_mm: float | None = None, name: str = "photo") -> PixelPoints:
    """Detect the markers of one photo.

    Args:
        rgb: the image, shape (H, W, 3), values 0..255.
        colors: marker hues and thresholds.
        expected_points: M, if known; a different count of point markers is an error.
        scale_mm: the scale bar's length, mm, if the image states it.
        name: the photo's name, for messages.

    Returns:
        The pixel points; the representative points are unordered (``ordered=False``).

    Raises:
        InputError: a marker missing, too many of one kind (ambiguous), too few point markers.
    """
    blobs = find_blobs(rgb, colors)
    for role, count in _COUNTS.items():
        got = len(blobs[role])
        if got != count:
            what = "missing" if got < count else "ambiguous"
            raise InputError(f"{name}: expected {count} {_names(role, colors)}, found {got} ({what})")
    pts = blobs["point"]
    if expected_points is not None and len(pts) != expected_points:
        what = "missing" if len(pts) < expected_points else "extra"
        raise InputError(f"{name}: expected {expected_points} {_names('point', colors)}, found {len(pts)} ({what})")
    if len(pts) < MIN_POINTS:
        raise InputError(f"{name}: found {len(pts)} {_names('point', colors)}; need at least {MIN_POINTS}")
    return PixelPoints(
        base_px=blobs["base"][0].center_px,
        axis_px=blobs["axis"][0].center_px,
        scale_px=np.array([b.center_px for b in blobs["scale"]]),
        points_px=np.array([b.center_px for b in pts]),
        scale_mm=scale_mm,
        ordered=False,
        source="photo",
    )


def read_photo(path: str | Path) -> tuple[NDArray[np.uint8], float | None]:
    """Read a photo into an RGB array of shape (H, W, 3) and the scale length its metadata states.

    The image is turned as its EXIF orientation says, so that "counter-clockwise as displayed"
    (the clamp frame's +y, [`cr_design.measure.points`][cr_design.measure.points]) means what the user sees.
    """
    from PIL import Image, ImageOps, UnidentifiedImageError

    from cr_design.reading import read_bytes

    p = Path(path)
    data = read_bytes(p, "--photo", MAX_PHOTO_BYTES)
    try:
        with Image.open(io.BytesIO(data)) as img:
            if img.width * img.height > MAX_PHOTO_PIXELS:
                raise InputError(f"--photo: {str(p)!r} is {img.width} x {img.height} pixels; at most"
                                 f" {MAX_PHOTO_PIXELS / 1e6:g} megapixels are allowed")
            info = dict(img.info)
            rgb = np.asarray(ImageOps.exif_transpose(img).convert("RGB"))  # as displayed (EXIF orientation)
    except (UnidentifiedImageError, OSError, ValueError, SyntaxError, Image.DecompressionBombError) as exc:
        if isinstance(exc, InputError):
            raise
        raise InputError(f"--photo: cannot read {str(p)!r} as an image: {str(exc).splitlines()[0] if str(exc) else type(exc).__name__}") from None
    scale = None
    for key in ("scale_mm", "comment", "Comment", "Description"):
        value = info.get(key)
        if isinstance(value, bytes):
            value = value.decode("utf-8", "replace")
        if key == "scale_mm" and value is not None:
            scale = check_scale_mm(value, f"--photo {p.name}: scale_mm")
            break
        m = _SCALE_META.search(value) if isinstance(value, str) else None
        if m:
            scale = check_scale_mm(m.group(1), f"--photo {p.name}: scale_mm")
            break
    return rgb, scale


def detect_photo(path: str | Path, colors: MarkerColors = MarkerColors(), expected_points: int | None = None) -> PixelPoints:
    """Read a photo and detect its markers (see [`detect_markers`][cr_design.measure.photo.detect_markers])."""
    rgb, scale = read_photo(path)
    return detect_markers(rgb, colors, expected_points, scale, name=f"--photo {Path(path).name}")
