"""One measurement from its source: pixel points (a CSV or a photo) -> clamp frame -> scored.

The steps every caller shares (``cr-design hw measure`` and [`cr_design.measure_shape`][cr_design.api.measure_shape]): read the
points, move them into the clamp frame, simulate the design at the measured winding, score.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from cr_design.design import Design
from cr_design.errors import InputError
from cr_design.measure.score import Measurement, score

if TYPE_CHECKING:  # pragma: no cover - only for the type hints
    from cr_design.measure.points import PixelPoints
    from cr_design.targets import Target


def read_source(photo: str | Path | None = None, points: str | Path | None = None,
                expect_points: int | None = None) -> tuple[PixelPoints, str | Path]:
    """The pixel points of a photo with markers or of a points CSV (exactly one of them).

    Returns:
        ([`PixelPoints`][cr_design.measure.points.PixelPoints], the file read).
    Raises:
        InputError: neither or both given, an unreadable file, markers not found.
    """
    if (photo is None) == (points is None):
        raise InputError("measure: give exactly one of photo (a photo with markers) and points (a points CSV)")
    if points is not None:
        if expect_points is not None:
            raise InputError("--expect-points: only with --photo")
        from cr_design.measure.points import read_points_csv

        return read_points_csv(points), points
    from cr_design.measure.photo import detect_photo

    return detect_photo(photo, expected_points=expect_points), photo


def measure_pixels(design: Design, pixels: PixelPoints, target: Target | None = None, scale_mm: float | None = None, mirror: bool = False,
                   model: str = "reduced", source_file: str | Path | None = None,
                   direction: str = "wind") -> Measurement:
    """Score pixel points of the prototype at ``design.winding_mm``.

    Args:
        design: the design at the measured winding.
        pixels: [`PixelPoints`][cr_design.measure.points.PixelPoints] (from a CSV or a photo).
        target: a [`Target`][cr_design.targets.Target] of length L, or None.
        scale_mm: the scale bar's length, mm (overrides the one the source states).
        mirror: flip +y (camera behind the bending plane).
        model: the model simulated for comparison (``reduced`` or ``exudyn``).
        source_file: recorded in the measurement's ``extra``.
        direction: how the tendon last slid (``wind`` or ``release``): the simulation's slip branch
            (it matters only with friction).
    """
    from cr_design.measure.points import to_clamp_frame
    from cr_design.models import simulate

    points_mm, frame = to_clamp_frame(pixels, design.length_mm, scale_mm, mirror)
    shape = simulate(design, model=model, direction=direction)  # a failed solve is a Shape, not an error
    extra = {"frame": {"origin_px": list(frame.origin_px), "angle_rad": frame.angle_rad,
                       "mm_per_px": frame.mm_per_px, "mirror": frame.mirror}}
    if source_file is not None:
        extra = {"source_file": str(Path(source_file)), **extra}
    return score(design, points_mm, target, shape, source=pixels.source, extra=extra)
