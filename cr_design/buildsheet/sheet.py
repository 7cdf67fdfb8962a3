"""The build sheet of a design: what to cut, mark, drill and wind, as numbers and as Markdown.

Quantities (mm unless said otherwise):

- Rod: cut L plus the length the clamp grips (``clamp_mm``); s = 0 is the clamp face.
- Discs: N + 1 discs, disc k's mid-plane at s_k = d_1 + ... + d_k from the base (disc 0 at the
  clamp face, disc N at the tip); each is ``thickness_mm`` thick with guide holes at +-R.
- Crossing holes: in each crossing segment j, a hole through the rod across the bending plane at
  the segment's midpoint, where the tendon passes from one side to the other.
- Tendons: both run l0 (the tendon path from the base guide hole to the tip anchor on the straight
  rod; the antagonist is the mirror image, of the same length) plus the lead from the base disc to
  the pulley, the anchoring allowance (knot at the tip disc, tie at the pulley) and ``wraps`` turns
  kept on the pulley. The tendon that is paid out while the other is wound also starts with that
  length pre-wound on its half of the pulley: the antagonist the largest winding w > 0, the main
  tendon the largest |w| of a winding w < 0.
- Motor: a winding w is w / (2 pi r) pulley turns and ``Calibration.mm_to_counts(w)`` encoder
  counts (r and counts per turn from the calibration; defaults 5 mm and 2987.76 counts).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Callable

import numpy as np
from numpy.typing import NDArray

from cr_design.design import Design
from cr_design.cad.fit import fit_to_dict
from cr_design.errors import InputError

if TYPE_CHECKING:  # pragma: no cover - only for the type hints
    from cr_design.hardware.pulley import Calibration


@dataclass(frozen=True)
class BuildSettings:
    """Allowances the design does not fix; every one is stated on the sheet."""

    lead_mm: float = 150.0
    """Tendon from the base disc's guide hole to the pulley, mm."""
    anchor_mm: float = 30.0
    """Tendon for the knot at the tip disc and the tie at the pulley, mm."""
    wraps: float = 2.0
    """Turns of tendon that stay on the pulley at the extreme winding, turns."""
    clamp_mm: float = 15.0
    """Rod length held inside the clamp, behind s = 0, mm."""
    hole_diameter_mm: float = 1.0
    """Diameter of the guide holes and crossing holes, mm."""

    def __post_init__(self) -> None:
        for name in ("lead_mm", "anchor_mm", "wraps", "clamp_mm"):
            v = getattr(self, name)
            if not math.isfinite(v) or v < 0:
                raise InputError(f"build.{name}: must be a finite number >= 0, got {v!r}")
        if not math.isfinite(self.hole_diameter_mm) or self.hole_diameter_mm <= 0:
            raise InputError(f"build.hole_diameter_mm: must be > 0, got {self.hole_diameter_mm!r}")


@dataclass(frozen=True)
class WindingRow:
    """One winding of the design: the motor's target for it."""

    label: str
    """``"design"`` or ``"pose K"``."""
    target: str | None
    """Target spec of the pose, if any."""
    winding_mm: float
    """w, mm."""
    turns: float
    """Pulley turns, w / (2 pi r)."""
    counts: int
    """Encoder counts from the straight state."""


@dataclass(frozen=True, eq=False)
class BuildSheet:
    """Everything the sheet states, as numbers (the Markdown and the drawing read only this)."""

    design: Design
    name: str
    settings: BuildSettings
    pulley_radius_mm: float
    counts_per_output_rev: float
    calibration_source: str
    windings: tuple[WindingRow, ...]
    disc_positions_mm: NDArray[np.float64] = field(repr=False)
    crossing_positions_mm: NDArray[np.float64] = field(repr=False)
    tendon_sides: NDArray[np.float64] = field(repr=False)
    parts: tuple = field(default=(), repr=False)
    """The printed parts' files (`cr_design.cad.export.PartFiles`), when ``--cad`` wrote them."""
    tolerances: object = field(default=None, repr=False)
    """The tolerances that matter ([`ToleranceAdvice`][cr_design.buildsheet.tolerances.ToleranceAdvice]),
    when ``build`` was given an uncertainty; None: the sheet has no such section."""
    tolerance_source: str = ""
    """Where that uncertainty came from (its flags or file), as the sheet names it."""
    command: Callable[[float], float] = field(default=lambda w: w, repr=False)
    """Design winding -> winding to command, mm -> mm (a model calibration's map)."""
    counter: Callable[[float], int] = field(default=lambda w: 0, repr=False)
    """Winding to command -> encoder counts (the calibration's ``mm_to_counts``)."""
    pose: int | None = None
    """Only this pose (1-based), or None: every pose."""

    @property
    def l0_mm(self) -> float:
        """Tendon path on the straight rod, base guide hole to tip anchor, mm."""
        return self.design.tendon_length_mm

    @property
    def rod_cut_mm(self) -> float:
        """Rod cut length: L plus the clamp allowance, mm."""
        return self.design.length_mm + self.settings.clamp_mm

    @property
    def margin_mm(self) -> float:
        """Allowance added to l0 on both tendons: lead + anchor + wraps on the pulley, mm."""
        st = self.settings
        return st.lead_mm + st.anchor_mm + st.wraps * 2.0 * math.pi * self.pulley_radius_mm

    @property
    def max_wind_mm(self) -> float:
        """Largest winding of the main tendon (w > 0), mm (0 if none)."""
        return max([0.0, *(r.winding_mm for r in self.windings)])

    @property
    def max_unwind_mm(self) -> float:
        """Largest winding of the antagonist (|w| of w < 0), mm (0 if none)."""
        return max([0.0, *(-r.winding_mm for r in self.windings)])

    @property
    def main_cut_mm(self) -> float:
        """Main tendon cut length, mm."""
        return self.l0_mm + self.margin_mm + self.max_unwind_mm

    @property
    def antagonist_cut_mm(self) -> float:
        """Antagonistic tendon cut length, mm."""
        return self.l0_mm + self.margin_mm + self.max_wind_mm


def _calibration(calibration) -> tuple[float, float, str, object]:
    from cr_design.hardware.pulley import Calibration

    if calibration is None:
        cal = Calibration()
        return cal.pulley_radius_mm, cal.counts_per_output_rev, "defaults (no calibration file)", cal
    return calibration.pulley_radius_mm, calibration.counts_per_output_rev, "calibration file", calibration


def build_sheet(design: Design, name: str = "design", settings: BuildSettings = BuildSettings(),
                calibration: Calibration | None = None, pose: int | None = None, calibration_source: str | None = None,
                target: str | None = None, command: Callable[[float], float] | None = None) -> BuildSheet:
    """The build sheet of ``design``.

    Args:
        design: the design.
        name: its name (the design file's stem).
        settings: allowances.
        calibration: a [`Calibration`][cr_design.hardware.pulley.Calibration], or ``None`` (defaults).
        pose: only this pose (1-based) of a multi-pose design; ``None``: every pose.
        calibration_source: how to name the calibration on the sheet (e.g. its file).
        target: the target of a single-shape design (shown beside its winding), if known.
        command: maps a design winding to the winding to command on the prototype, mm -> mm (a
            model calibration's winding offset and scale); ``None``: the identity.
    """
    r, cpr, source, cal = _calibration(calibration)
    cmd = command or (lambda w: w)
    if pose is not None:
        design.at_pose(pose)  # validates the pose number
    rows = []
    if design.poses:  # (several motors: the first motor's; the sheet's Motors section has every motor's)
        for k, p in enumerate(design.poses, start=1):
            if pose is None or k == pose:
                w = cmd(p.winding_mm)
                rows.append(WindingRow(f"pose {k}", p.target, w, w / (2 * math.pi * r), cal.mm_to_counts(w)))
    else:
        w = cmd(design.winding_mm)
        rows.append(WindingRow("design", target, w, w / (2 * math.pi * r), cal.mm_to_counts(w)))
    from cr_design.cad.holes import crossing_positions_mm

    crossings = np.array(crossing_positions_mm(design)) if design.tendons else design.crossing_positions_mm
    return BuildSheet(design, name, settings, r, cpr, calibration_source or source, tuple(rows),
                      design.disc_positions_mm, crossings, design.tendon_sides(),
                      command=cmd, counter=cal.mm_to_counts, pose=pose)


def _side(v: float) -> str:
    return "+y" if v > 0 else "-y"


def to_markdown(sheet: BuildSheet) -> str:
    """The sheet as Markdown text."""
    d, st = sheet.design, sheet.settings
    rod = d.rod
    lines = [f"# Build sheet: {sheet.name}", ""]
    crossings = (f"{len(d.tendons)} tendons on {d.n_motors} motor(s) (routes below)" if d.tendons else
                 f"crossings: {', '.join(f'j = {j}' for j in d.crossings) or 'none'}")
    lines += [f"L = {d.length_mm:g} mm, N = {d.n_segments} segments ({', '.join(f'{v:g}' for v in d.segments_mm)} mm), "
              f"{d.n_segments + 1} discs, {crossings}.",
              "All lengths in mm, measured along the straight rod from the base (s = 0, the clamp face). "
              "Print rod.svg or rod.pdf at 100 % (no fit to page) and check its 100 mm scale bar with a ruler.", ""]
    lines += ["## Rod", "",
              f"- Material: TPU, E = {rod.youngs_modulus_MPa:g} MPa, diameter {rod.diameter_mm:g} mm"
              + (f", groove {rod.groove.width_mm:g} x {rod.groove.depth_mm:g} mm" if rod.groove else "") + ".",
              f"- Cut length: {sheet.rod_cut_mm:.1f} mm = L {d.length_mm:g} + {st.clamp_mm:g} held in the clamp "
              "(mark s = 0 where the rod leaves the clamp).", ""]
    if d.tendons:
        from cr_design.buildsheet.routing import markdown

        lines += markdown(sheet)
    else:
        lines += _one_tendon_markdown(sheet)
    if sheet.tolerances is not None:
        from cr_design.buildsheet.tolerances import markdown as tolerance_markdown

        lines += tolerance_markdown(sheet.tolerances, sheet.tolerance_source)
    lines += _parts_markdown(sheet)
    return "\n".join(lines) + "\n"


def _one_tendon_markdown(sheet: BuildSheet) -> list[str]:
    """The Discs, Crossing holes, Tendons and Motor sections of a design with one tendon and its antagonist."""
    d, st = sheet.design, sheet.settings
    rod = d.rod
    lines = ["## Discs", "",
              f"{d.n_segments + 1} discs, {d.discs.thickness_mm:g} mm thick, "
              + ("rod hole and fit as under Printed parts below, " if sheet.parts else f"rod hole {rod.diameter_mm:g} mm, ")
              + f"two guide holes of {st.hole_diameter_mm:g} mm at +-R = +-{d.discs.radius_mm:g} mm from the rod's axis, "
              "in the bending plane. "
              + ("Press each printed disc into its groove on the rod, its mid-plane at s." if sheet.parts else
                 "Glue each disc square to the rod with its mid-plane at s."), "",
              "| disc | s from base (mm) | segment before (mm) | main tendon | antagonist |",
              "|---:|---:|---:|:---:|:---:|"]
    for k, s in enumerate(sheet.disc_positions_mm):
        seg = f"{d.segments_mm[k - 1]:g}" if k else "-"
        where = " (base, clamp face)" if k == 0 else (" (tip, tendons anchored)" if k == d.n_segments else "")
        lines.append(f"| {k}{where} | {s:.1f} | {seg} | {_side(sheet.tendon_sides[k])} | {_side(-sheet.tendon_sides[k])} |")
    lines += ["", "## Crossing holes", ""]
    if len(sheet.crossing_positions_mm):
        lines += [f"Drill a {st.hole_diameter_mm:g} mm hole through the rod, across it in the bending plane (along y), "
                  "at the midpoint of each crossing segment; both tendons pass through it to the other side.", "",
                  "| segment j | between discs | s from base (mm) |", "|---:|:---:|---:|"]
        for j, s in zip(d.crossings, sheet.crossing_positions_mm):
            lines.append(f"| {j} | {j - 1} and {j} | {s:.1f} |")
    else:
        lines.append("None: both tendons stay on their side of the rod.")
    r = sheet.pulley_radius_mm
    lines += ["", "## Tendons", "",
              f"Path on the straight rod, base guide hole to tip anchor: l0 = {sheet.l0_mm:.1f} mm (both tendons).",
              f"Margin on each: lead to the pulley {st.lead_mm:g} + anchoring {st.anchor_mm:g} + {st.wraps:g} turns on the "
              f"pulley {st.wraps * 2 * math.pi * r:.1f} = {sheet.margin_mm:.1f} mm.", "",
              "| tendon | side at the base | cut length (mm) | made of |", "|---|:---:|---:|---|",
              f"| main (wound for w > 0) | +y | {sheet.main_cut_mm:.1f} | l0 + margin"
              + (f" + {sheet.max_unwind_mm:.1f} pre-wound (paid out for w < 0)" if sheet.max_unwind_mm else "") + " |",
              f"| antagonist (paid out for w > 0) | -y | {sheet.antagonist_cut_mm:.1f} | l0 + margin"
              + (f" + {sheet.max_wind_mm:.1f} pre-wound on its half of the pulley" if sheet.max_wind_mm else "") + " |", ""]
    lines += ["## Motor", "",
              f"Pulley radius r = {r:g} mm, {sheet.counts_per_output_rev:g} encoder counts per pulley turn "
              f"({sheet.calibration_source}). Turns = w / (2 pi r); counts from the straight state (w = 0).", "",
              "| winding | target | w (mm) | pulley turns | encoder counts |", "|---|---|---:|---:|---:|"]
    for row in sheet.windings:
        lines.append(f"| {row.label} | {row.target or '-'} | {row.winding_mm:.3f} | {row.turns:.4f} | {row.counts} |")
    if len(sheet.windings) > 1:
        lines += ["", "Moves between poses:", "", "| move | dw (mm) | turns | counts |", "|---|---:|---:|---:|"]
        for a, b in zip(sheet.windings, sheet.windings[1:]):
            dw = b.winding_mm - a.winding_mm
            lines.append(f"| {a.label} -> {b.label} | {dw:.3f} | {dw / (2 * math.pi * r):.4f} | {b.counts - a.counts} |")
    return lines


def _parts_markdown(sheet: BuildSheet) -> list[str]:
    """The printed parts: files, copies, material, print orientation, and the fits they were made with."""
    if not sheet.parts:
        return []
    d, fit = sheet.design, sheet.design.build
    t = d.discs.thickness_mm
    lines = ["", "## Printed parts", "",
             "Each part's STEP and STL are in its print orientation (on the bed, z up; the rod's x is s); "
             "plate.3mf holds every copy on one plate (print the TPU rod on its own); assembly.png shows the robot straight.", "",
             "| part | copies | material | print orientation | files |", "|---|---:|---|---|---|"]
    for row in sheet.parts:
        lines.append(f"| {row.name} | {row.quantity} | {row.material} | {row.orientation} | {', '.join(row.files)} |")
    key = (f"its key in the rod's {d.rod.groove.width_mm:g} x {d.rod.groove.depth_mm:g} mm axial groove" if d.rod.groove
           else "no key: the design's rod has no axial groove (rod.groove), so glue each disc against turning")
    source = ("the design file's `build` section" if fit_to_dict(fit) else
              "the defaults; set them in the design file's `build` section")
    lines += ["", f"Fits ({source}): hole clearance {fit.hole_clearance_mm:g} mm, disc hole "
              f"{fit.rod_fit_mm:+g} mm over the groove bottom, disc grooves {t + fit.hole_clearance_mm:g} mm wide and "
              f"{fit.disc_groove_depth_mm:g} mm deep, tendon {fit.tendon_diameter_mm:g} mm in holes of {fit.tendon_hole_mm:g} mm, "
              f"motor shaft {fit.motor_shaft_diameter_mm:g} mm (D flat {fit.motor_shaft_flat_mm:g} mm) in a bore "
              f"{fit.shaft_fit_mm:+g} mm over it.", "",
              f"Assembly: press each disc over the rod into its groove ({key}); the base fixture's face touches the "
              f"base disc (at s = -{t / 2:g}); an M3 set screw holds the rod; the gearmotor slides into the pocket from below "
              f"(an M3 set screw in the side holds it) and the pulley onto its shaft, the main tendon in the upper groove, the antagonist below the partition; "
              f"both tendons end in the tip fixture (knots in its counterbores), glued into the tip disc. The pulley's "
              f"winding radius at the tendon's centre is r = {sheet.pulley_radius_mm:g} mm, as for the turns above."]
    return lines
