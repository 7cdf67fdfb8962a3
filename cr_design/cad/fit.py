"""Fit and clearance of the printed parts: the design file's optional ``build`` section.

Every default prints on an ordinary FDM printer (0.4 mm nozzle, 0.2 mm layers). A bad value is an
[`InputError`][cr_design.errors.InputError] that names the field and its allowed range
(``build.hole_clearance_mm: must be in 0..1 mm, got -1``). This module imports nothing heavy: the
design reads it; the CAD library is needed only to make the parts (`cr_design.cad.parts`).
"""

from __future__ import annotations

from dataclasses import dataclass, fields

from cr_design.errors import InputError
from cr_design.validate import number

#: Allowed range of each field, mm (inclusive).
RANGES_MM = {
    "hole_clearance_mm": (0.0, 1.0),
    "rod_fit_mm": (-0.5, 0.5),
    "disc_groove_depth_mm": (0.1, 1.5),
    "tendon_diameter_mm": (0.1, 2.0),
    "tendon_clearance_mm": (0.0, 2.0),
    "motor_shaft_diameter_mm": (1.0, 8.0),
    "motor_shaft_flat_mm": (0.0, 2.0),
    "shaft_fit_mm": (-0.2, 0.5),
}


@dataclass(frozen=True)
class BuildFit:
    """Fits and clearances of the printed parts (diametral unless said otherwise), mm."""

    hole_clearance_mm: float = 0.2
    """Clearance of a printed hole around a solid part: the rod in the base fixture's bore, the
    motor in its pocket, the tip fixture's plug; also the axial play of a disc in its groove."""
    rod_fit_mm: float = 0.1
    """Disc centre hole minus the diameter of the rod's groove bottom (< 0: an interference fit)."""
    disc_groove_depth_mm: float = 0.3
    """Depth of the rod's circumferential groove where each disc sits (radial)."""
    tendon_diameter_mm: float = 0.5
    """Tendon diameter (braided fishing line)."""
    tendon_clearance_mm: float = 0.5
    """Guide, crossing and anchor holes are the tendon diameter plus this."""
    motor_shaft_diameter_mm: float = 3.0
    """Motor output shaft (Pololu micro metal gearmotor: 3 mm D shaft)."""
    motor_shaft_flat_mm: float = 0.5
    """Depth of the shaft's D flat (0: a round shaft)."""
    shaft_fit_mm: float = 0.1
    """Pulley bore minus the shaft diameter (and at the flat)."""

    def __post_init__(self) -> None:
        for f in fields(self):
            low, high = RANGES_MM[f.name]
            v = number(f"build.{f.name}", getattr(self, f.name))
            if not low <= v <= high:
                raise InputError(f"build.{f.name}: must be in {low:g}..{high:g} mm, got {v:g}")
            object.__setattr__(self, f.name, v)
        if self.motor_shaft_flat_mm >= self.motor_shaft_diameter_mm / 2:
            raise InputError(f"build.motor_shaft_flat_mm: must be < half the shaft diameter "
                             f"({self.motor_shaft_diameter_mm / 2:g} mm), got {self.motor_shaft_flat_mm:g}")

    @property
    def tendon_hole_mm(self) -> float:
        """Diameter of the guide holes, the crossing holes and the anchor holes, mm."""
        return self.tendon_diameter_mm + self.tendon_clearance_mm


def check_fit(fit: BuildFit, rod_diameter_mm: float, axial_groove_depth_mm: float) -> None:
    """Raise InputError unless the fit leaves the rod a core: groove depths < 0.6 x the rod radius."""
    r = rod_diameter_mm / 2
    room = 0.6 * r - axial_groove_depth_mm
    if fit.disc_groove_depth_mm >= room:
        raise InputError(f"build.disc_groove_depth_mm: must be < {room:g} mm for a rod of {rod_diameter_mm:g} mm "
                         f"(with its axial groove, 0.6 x its radius), got {fit.disc_groove_depth_mm:g}")
    if fit.tendon_hole_mm >= 0.5 * rod_diameter_mm:
        raise InputError(f"build.tendon_clearance_mm: the crossing hole (tendon + clearance = {fit.tendon_hole_mm:g} mm) "
                         f"must be < half the rod diameter ({rod_diameter_mm / 2:g} mm)")


def fit_to_dict(fit: BuildFit) -> dict[str, float]:
    """The ``build`` section of a design file: only the fields that differ from the defaults."""
    default = BuildFit()
    return {f.name: getattr(fit, f.name) for f in fields(fit) if getattr(fit, f.name) != getattr(default, f.name)}
