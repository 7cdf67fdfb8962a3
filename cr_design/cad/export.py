"""Writing the parts: a STEP and an STL per distinct part, one 3MF print plate, the PNGs.

Every file is written to a temporary name in its folder and renamed into place, so an interrupted
run never leaves half a file and never destroys an earlier one. STL and 3MF are meshed to
`STL_TOLERANCE_MM` (chordal) and `ANGULAR_TOLERANCE_RAD`; their volume is that of the
exact solid to about 0.05 %.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

from cr_design.cad.parts import Part
from cr_design.errors import InputError
from cr_design.io import write_file_atomic

#: File formats a build can write (PNGs are always written).
FORMATS = ("step", "stl", "3mf")
#: Mesh tolerances of the STL and 3MF files: chordal deviation, mm, and angle, rad.
STL_TOLERANCE_MM = 0.005
ANGULAR_TOLERANCE_RAD = 0.1
#: Gap between parts on the print plate, mm; the plate is at least this wide (a 220 mm bed).
PLATE_GAP_MM = 5.0
PLATE_WIDTH_MM = 220.0
#: A fixed STEP header time, so that the same design gives the same files.
STEP_TIMESTAMP = "2000-01-01T00:00:00"


def parse_formats(text: str) -> tuple[str, ...]:
    """``"step,stl"`` -> ``("step", "stl")``; an unknown or empty list is an InputError naming ``--format``."""
    items = [v.strip().lower() for v in text.split(",") if v.strip()]
    bad = [v for v in items if v not in FORMATS]
    if not items or bad:
        raise InputError(f"--format: expected a comma-separated list of {', '.join(FORMATS)}, got {text!r}")
    return tuple(dict.fromkeys(items))


@dataclass(frozen=True)
class PartFiles:
    """What the build sheet says about one part (plain data: the sheet does not import build123d)."""

    name: str
    quantity: int
    material: str
    orientation: str
    files: tuple[str, ...]
    """Paths relative to the build folder."""
    volume_mm3: float


def plate_layout(parts: Sequence[Part]) -> list[tuple[Part, float, float]]:
    """Every copy of every part on one print plate: (part, x, y) offsets of its print-frame solid.

    Rows of copies, largest first, left to right, a new row when the plate's width is used up;
    the plate is at least `PLATE_WIDTH_MM` wide, wider for a longer rod.
    """
    boxes = []
    for p in parts:
        bb = p.solid.bounding_box()
        boxes += [(p, bb.min.X, bb.min.Y, bb.size.X, bb.size.Y)] * p.quantity
    boxes.sort(key=lambda b: -b[3] * b[4])
    width = max(PLATE_WIDTH_MM, max(b[3] for b in boxes) + 2 * PLATE_GAP_MM)
    out, x, y, row_h = [], PLATE_GAP_MM, PLATE_GAP_MM, 0.0
    for p, x0, y0, sx, sy in boxes:
        if x + sx > width - PLATE_GAP_MM and x > PLATE_GAP_MM:
            x, y, row_h = PLATE_GAP_MM, y + row_h + PLATE_GAP_MM, 0.0
        out.append((p, x - x0, y - y0))
        x += sx + PLATE_GAP_MM
        row_h = max(row_h, sy)
    return out


def write_parts(parts: Sequence[Part], out: str | os.PathLike, formats: Sequence[str] = FORMATS,
                folder: str = "cad", on_file: Callable[[Part | None, list[Path]], None] | None = None,
                assembly_extras: Sequence[tuple] = ()) -> list[PartFiles]:
    """Write each part's STEP, STL and PNG, the print plate (3MF) and the assembly's PNG.

    Args:
        parts: from `cr_design.cad.parts.make_parts`.
        out: the build folder; the files go into ``out/folder``.
        formats: a subset of `FORMATS`.
        folder: sub-folder name.
        on_file: called after each part with the part (``None`` for the plate and the assembly) and
            the paths just written (progress).
        assembly_extras: polylines drawn into the assembly picture (see `cr_design.cad.render.assembly_png`).

    Returns:
        One `PartFiles` per part, then one for the plate and the assembly picture (name ``plate``).
    """
    from build123d import Mesher, Pos, export_step, export_stl

    from cr_design.cad.render import assembly_png, part_png

    root = Path(out)
    d = root / folder
    d.mkdir(parents=True, exist_ok=True)
    rows = []
    for p in parts:
        written = []
        if "step" in formats:
            written.append(d / f"{p.name}.step")
            write_file_atomic(written[-1], lambda tmp, p=p: export_step(p.solid, tmp, timestamp=STEP_TIMESTAMP))
        if "stl" in formats:
            written.append(d / f"{p.name}.stl")
            write_file_atomic(written[-1], lambda tmp, p=p: export_stl(p.solid, tmp, tolerance=STL_TOLERANCE_MM,
                                                               angular_tolerance=ANGULAR_TOLERANCE_RAD))
        written.append(d / f"{p.name}.png")
        write_file_atomic(written[-1], lambda tmp, p=p: part_png(p, tmp))
        rows.append(PartFiles(p.name, p.quantity, p.material, p.orientation,
                              tuple(str(w.relative_to(root)) for w in written), float(p.solid.volume)))
        if on_file is not None:
            on_file(p, written)
    written = []
    if "3mf" in formats:
        written.append(d / "plate.3mf")

        def plate(tmp: str) -> None:
            import locale

            saved = locale.setlocale(locale.LC_ALL)  # lib3mf sets the process' locale to "C" (ASCII text I/O)
            try:
                mesher = Mesher()
                for k, (p, x, y) in enumerate(plate_layout(parts), start=1):
                    placed = Pos(x, y, 0) * p.solid
                    placed.label = f"{p.name} {k}"  # the object's name in the slicer
                    mesher.add_shape(placed, linear_deflection=STL_TOLERANCE_MM,
                                     angular_deflection=ANGULAR_TOLERANCE_RAD, part_number=f"{p.name}-{k}")
                mesher.write(tmp)
            finally:
                locale.setlocale(locale.LC_ALL, saved)

        write_file_atomic(written[-1], plate)
    written.append(d / "assembly.png")
    write_file_atomic(written[-1], lambda tmp: assembly_png(parts, tmp, extras=assembly_extras))
    rows.append(PartFiles("plate", sum(p.quantity for p in parts), "-", "every copy of every part, as printed",
                          tuple(str(w.relative_to(root)) for w in written), sum(p.quantity * r.volume_mm3
                                                                                for p, r in zip(parts, rows))))
    if on_file is not None:
        on_file(None, written)
    return rows
