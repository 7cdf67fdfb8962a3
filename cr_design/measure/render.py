"""A synthetic photo of a shape with markers: for the tests, the demo and trying out detection.

The scene, in the clamp frame: a grey clamp block behind the base, the rod (a dark band of the
rod's diameter along the centreline), the discs (to scale, 2 x 1.3 R wide), the tendon, a blue
base marker at the origin, a green axis marker on +x beyond the rod's reach (x = 1.15 L), two
yellow scale-bar markers ``scale_mm`` apart below the robot, and a red marker at each
representative point ([`cr_design.measure.photo`][cr_design.measure.photo] names the colours). The scene is drawn with
supersampling, mapped into the image by a similarity transform (rotation, scale, optional mirror),
then blurred and given Gaussian noise. The true transform and marker positions come back with the
image, so a test can compare what detection finds with what was drawn. Truth mode
([`render_markers_at`][cr_design.measure.render.render_markers_at], used by `cr_design.hardware.synthetic_prototype.Prototype`)
photographs a built robot that differs from its design, with the markers where the design put them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from cr_design.errors import InputError
from cr_design.measure.points import ImageFrame, PixelPoints

if TYPE_CHECKING:  # pragma: no cover - only for the type hints
    from cr_design.shape import Shape

MARKER_RGB = {"point": (220, 20, 30), "base": (20, 80, 230), "axis": (20, 170, 40), "scale": (240, 210, 20)}
_ROD_RGB, _DISC_RGB, _TENDON_RGB, _CLAMP_RGB = (40, 40, 45), (125, 125, 130), (160, 160, 160), (95, 95, 95)


@dataclass(frozen=True)
class RenderSettings:
    """How the synthetic photo is taken."""

    px_per_mm: float = 3.0
    """Image scale, pixels per mm."""
    rotation_deg: float = 0.0
    """Camera roll: the clamp frame's +x appears turned this much counter-clockwise, degrees."""
    mirror: bool = False
    """Photograph from behind (+y appears clockwise from +x)."""
    blur_px: float = 1.0
    """Gaussian blur radius, px (0: none)."""
    noise_std: float = 5.0
    """Standard deviation of the Gaussian noise, 8-bit grey levels."""
    marker_diameter_mm: float = 7.0
    """Diameter of the coloured markers, mm (each has a white rim of 1 mm)."""
    scale_mm: float = 50.0
    """Length of the scale bar, mm."""
    margin_mm: float = 20.0
    """Empty border around the scene, mm."""
    supersample: int = 3
    """Drawing resolution factor (anti-aliasing)."""
    seed: int = 0
    """Seed of the noise."""
    omit: tuple[str, ...] = ()
    """Marker roles to leave out (``"base"``, ``"axis"``, ``"scale"``, ``"point"``), to test errors."""
    extra_markers: tuple[tuple[str, float, float], ...] = ()
    """Additional markers (role, x_mm, y_mm) in the clamp frame, to test ambiguity."""

    def __post_init__(self) -> None:
        for name in ("px_per_mm", "marker_diameter_mm", "scale_mm"):
            v = getattr(self, name)
            if not math.isfinite(v) or v <= 0:
                raise InputError(f"render.{name}: must be a finite number > 0, got {v!r}")
        if self.blur_px < 0 or self.noise_std < 0 or self.margin_mm < 0 or self.supersample < 1:
            raise InputError("render: blur_px, noise_std and margin_mm must be >= 0, supersample >= 1")


@dataclass(frozen=True, eq=False)
class Photo:
    """A rendered photo and the truth behind it.

    Attributes:
        image: the RGB image (``PIL.Image.Image``).
        frame: the true transform between its pixels and the clamp frame.
        points_mm: the true representative points, shape (M, 2), mm.
        markers: the true marker centres, px (ordered representative points).
        scale_mm: the scale bar's length, mm.
    """

    image: Any
    frame: ImageFrame
    points_mm: NDArray[np.float64]
    markers: PixelPoints
    scale_mm: float

    @property
    def rgb(self) -> NDArray[np.uint8]:
        """The pixels, shape (H, W, 3)."""
        return np.asarray(self.image)

    def save(self, path: str | Path, quality: int = 90) -> None:
        """Write the photo (PNG or JPEG by suffix) with ``scale_mm`` in its metadata."""
        from PIL.PngImagePlugin import PngInfo

        p = Path(path)
        p.parent.mkdir(parents=True, exist_ok=True)
        suffix = p.suffix.lower()
        if suffix == ".png":
            meta = PngInfo()
            meta.add_text("scale_mm", f"{self.scale_mm:.6g}")
            self.image.save(p, pnginfo=meta, optimize=True)
        elif suffix in (".jpg", ".jpeg"):
            self.image.save(p, quality=quality, comment=f"scale_mm={self.scale_mm:.6g}".encode())
        else:
            raise InputError(f"photo: write .png or .jpg, got {p.name!r}")


def render_shape(shape: Shape, points: int, settings: RenderSettings = RenderSettings()) -> Photo:
    """A synthetic photo of a simulated [`Shape`][cr_design.shape.Shape] with M point markers.

    Args:
        shape: the shape (centreline, discs, tendon; its design gives L, the rod and disc sizes).
        points: M, the number of representative points (markers at s_m = m L / (M + 1)).
        settings: camera and image settings.
    """
    from cr_design.metrics import representative_arclengths

    d = shape.design
    pts = shape.point_at(representative_arclengths(d.length_mm, points))
    discs = [(np.asarray(c), float(a)) for c, a in zip(shape.disc_xy_mm, shape.disc_angle_rad)]
    return render_scene(shape.xy_mm, pts, d.length_mm, settings, rod_diameter_mm=d.rod.diameter_mm,
                        discs=discs, disc_half_mm=1.3 * d.discs.radius_mm, disc_thickness_mm=d.discs.thickness_mm,
                        tendon_mm=shape.tendon_xy_mm)


def render_markers_at(shape: Shape, length_mm: float, points: int, settings: RenderSettings = RenderSettings()) -> Photo:
    """Truth mode (`cr_design.hardware.synthetic_prototype`): a photo of a built robot's
    ``shape`` whose M markers sit at the nominal arc lengths s_m = m ``length_mm`` / (M + 1) (where
    they were glued by the design's drawing), while rod, discs and tendon are drawn as built.

    Args:
        shape: the built robot's Shape (its own segment lengths, R, rigid discs).
        length_mm: the nominal rod length L, mm (also places the axis marker).
        points: M.
        settings: this shot's camera.
    """
    from cr_design.metrics import representative_arclengths

    d = shape.design
    pts = shape.point_at(representative_arclengths(length_mm, points))
    discs = [(np.asarray(c), float(a)) for c, a in zip(shape.disc_xy_mm, shape.disc_angle_rad)]
    return render_scene(shape.xy_mm, pts, length_mm, settings, rod_diameter_mm=d.rod.diameter_mm, discs=discs,
                        disc_half_mm=1.3 * d.discs.radius_mm, disc_thickness_mm=d.discs.thickness_mm,
                        tendon_mm=shape.tendon_xy_mm)


def render_scene(curve_mm: NDArray[np.float64], points_mm: NDArray[np.float64], length_mm: float,
                 settings: RenderSettings = RenderSettings(), rod_diameter_mm: float = 4.0,
                 discs: list[tuple[NDArray[np.float64], float]] | None = None, disc_half_mm: float = 13.0,
                 disc_thickness_mm: float = 3.0, tendon_mm: NDArray[np.float64] | None = None) -> Photo:
    """A synthetic photo of a centreline with markers.

    Args:
        curve_mm: the rod's centreline in the clamp frame, shape (K, 2), mm.
        points_mm: the representative points, shape (M, 2), mm.
        length_mm: rod length L (places the axis marker at 1.15 L), mm.
        settings: camera and image settings.
        rod_diameter_mm: drawn width of the rod, mm.
        discs: (centre (2,), tangent angle rad) of each disc, or ``None``.
        disc_half_mm: half the drawn disc width, mm.
        disc_thickness_mm: drawn disc thickness, mm.
        tendon_mm: the tendon path, shape (P, 2), mm, or ``None``.
    """
    from PIL import Image, ImageDraw, ImageFilter

    st = settings
    curve = np.asarray(curve_mm, dtype=float).reshape(-1, 2)
    pts = np.asarray(points_mm, dtype=float).reshape(-1, 2)
    polys = []
    for c, a in discs or []:
        t, n = np.array([math.cos(a), math.sin(a)]), np.array([-math.sin(a), math.cos(a)])
        h, w = disc_half_mm, 0.5 * disc_thickness_mm
        polys.append(np.array([c + h * n - w * t, c + h * n + w * t, c - h * n + w * t, c - h * n - w * t]))
    body = np.vstack([curve, *polys]) if polys else curve
    r = 0.5 * st.marker_diameter_mm + 1.0
    bar_y = float(body[:, 1].min()) - max(disc_half_mm, r) - 5.0
    clamp = np.array([[-25.0, -15.0], [0.0, -15.0], [0.0, 15.0], [-25.0, 15.0]])
    markers: list[tuple[str, NDArray[np.float64]]] = [("base", np.zeros(2)), ("axis", np.array([1.15 * length_mm, 0.0])),
                                                      ("scale", np.array([0.0, bar_y])), ("scale", np.array([st.scale_mm, bar_y]))]
    markers += [("point", p) for p in pts]
    shown = [(role, xy) for role, xy in markers if role not in st.omit]
    shown += [(role, np.array([x, y], dtype=float)) for role, x, y in st.extra_markers]
    scene = np.vstack([body, clamp, *[xy[None, :] for _, xy in markers + shown]])
    frame0 = ImageFrame((0.0, 0.0), -math.radians(st.rotation_deg), 1.0 / st.px_per_mm, st.mirror)
    px = frame0.to_px(scene)
    pad = (st.margin_mm + r) * st.px_per_mm
    lo = px.min(axis=0) - pad
    size = np.ceil(px.max(axis=0) + pad - lo).astype(int)
    frame = ImageFrame((float(-lo[0]), float(-lo[1])), frame0.angle_rad, frame0.mm_per_px, st.mirror)
    k = st.supersample
    hi = ImageFrame((frame.origin_px[0] * k, frame.origin_px[1] * k), frame.angle_rad, frame.mm_per_px / k, st.mirror)
    W, H = int(size[0]), int(size[1])
    yy, xx = np.mgrid[0:H, 0:W]
    shade = 205.0 - 25.0 * (((xx / W - 0.5) ** 2 + (yy / H - 0.5) ** 2))
    bg = np.stack([shade, shade - 2.0, shade - 7.0], axis=-1).clip(0, 255).astype(np.uint8)
    img = Image.fromarray(bg, "RGB").resize((W * k, H * k), Image.BILINEAR)
    draw = ImageDraw.Draw(img)
    ppm = st.px_per_mm * k

    def xy(a: NDArray[np.float64]) -> list[tuple[float, float]]:
        return [tuple(p) for p in hi.to_px(a)]

    draw.polygon(xy(clamp), fill=_CLAMP_RGB)
    draw.line(xy(curve), fill=_ROD_RGB, width=max(1, round(rod_diameter_mm * ppm)), joint="curve")
    if tendon_mm is not None and len(tendon_mm):
        draw.line(xy(np.asarray(tendon_mm, dtype=float)), fill=_TENDON_RGB, width=max(1, round(0.6 * ppm)))
    for poly in polys:
        draw.polygon(xy(poly), fill=_DISC_RGB)
    for role, c in shown:
        cx, cy = hi.to_px(c)
        for rad, col in ((r * ppm, (250, 250, 250)), (0.5 * st.marker_diameter_mm * ppm, MARKER_RGB[role])):
            draw.ellipse([cx - rad, cy - rad, cx + rad, cy + rad], fill=col)
    img = img.resize((W, H), Image.BOX)
    if st.blur_px > 0:
        img = img.filter(ImageFilter.GaussianBlur(st.blur_px))
    arr = np.asarray(img, dtype=float)
    if st.noise_std > 0:
        arr = arr + np.random.default_rng(st.seed).normal(0.0, st.noise_std, arr.shape)
    img = Image.fromarray(arr.clip(0, 255).round().astype(np.uint8), "RGB")
    truth = PixelPoints(frame.to_px(np.zeros(2)), frame.to_px(markers[1][1]),
                        frame.to_px(np.array([markers[2][1], markers[3][1]])), frame.to_px(pts),
                        scale_mm=st.scale_mm, ordered=True, source="photo")
    return Photo(img, frame, pts, truth, st.scale_mm)


def write_example(out_dir: str | Path, design_name: str = "table2_circle", points: int = 6, seed: int = 7) -> list[Path]:
    """The example files of data/measurements/: a synthetic photo of a published design simulated
    by the reduced model, and a CSV of points clicked on it (the true marker centres plus 1 px of
    clicking noise).

    Returns:
        The paths written (``<design>_photo.jpg``, ``<design>_points.csv``).
    """
    from cr_design.io import data_path, load_design, write_text_atomic
    from cr_design.measure.points import format_points_csv
    from cr_design.models import simulate

    design = load_design(data_path("designs", f"{design_name}.json"))
    shape = simulate(design)
    if not shape.converged:
        raise InputError(f"example: the reduced model did not converge for {design_name}: {shape.message}")
    photo = render_shape(shape, points, RenderSettings(px_per_mm=2.5, rotation_deg=4.0, blur_px=1.2, noise_std=4.0, seed=seed))
    out = Path(out_dir)
    jpg, csv_path = out / f"{design_name}_photo.jpg", out / f"{design_name}_points.csv"
    photo.save(jpg, quality=88)
    rng = np.random.default_rng(seed)
    t = photo.markers

    def click(a: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.round(a + rng.normal(0.0, 1.0, np.shape(a)), 1)

    clicked = PixelPoints(click(t.base_px), click(t.axis_px), click(t.scale_px), click(t.points_px), t.scale_mm)
    write_text_atomic(csv_path, f"# {design_name} at w = {design.winding_mm:g} mm, clicked on {jpg.name} "
                      f"(synthetic, reduced model)\n" + format_points_csv(clicked))
    return [jpg, csv_path]
