"""Soft limits of the winding: the design's own limit and the user's configured range.

A winding is refused (InputError, before the port is opened) when it reaches the tendon path
length l0 of the design (``Design.check_winding``) or leaves the configured range. The same range,
in encoder counts, is sent to the controller (``LIM``), which refuses targets beyond it and
stops the motor when the encoder runs past it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from cr_design.design import Design
from cr_design.errors import InputError
from cr_design.hardware.pulley import Calibration


@dataclass(frozen=True)
class WindingLimits:
    """A configured winding range, mm; ``None`` leaves that side to the design's limit."""

    min_mm: float | None = None
    """Smallest winding allowed (negative winds the antagonist), mm."""
    max_mm: float | None = None
    """Largest winding allowed, mm."""

    def __post_init__(self) -> None:
        for name in ("min_mm", "max_mm"):
            v = getattr(self, name)
            if v is not None and not math.isfinite(v):
                raise InputError(f"--{name.replace('_mm', '')}-winding: must be finite, got {v!r}")
        if self.min_mm is not None and self.max_mm is not None and self.min_mm >= self.max_mm:
            raise InputError(f"--min-winding: must be < --max-winding = {self.max_mm:g}, got {self.min_mm:g}")


def allowed_range_mm(design: Design, limits: WindingLimits = WindingLimits()) -> tuple[float, float]:
    """The closed winding range that may be commanded, mm (strictly inside (-l0, l0))."""
    l0 = design.tendon_length_mm
    # strictly below l0: one micrometre of margin keeps the closed range inside the open one
    lo, hi = -(l0 - 1e-3), l0 - 1e-3
    if limits.min_mm is not None:
        lo = max(lo, limits.min_mm)
    if limits.max_mm is not None:
        hi = min(hi, limits.max_mm)
    if lo > hi:
        raise InputError(f"--min-winding/--max-winding: empty range [{lo:g}, {hi:g}] mm for this design")
    return lo, hi


def check_winding(design: Design, winding_mm: float, limits: WindingLimits = WindingLimits(),
                  field: str = "--winding") -> None:
    """Raise InputError unless the winding is inside the design's limit and the configured range."""
    if not math.isfinite(winding_mm):
        raise InputError(f"{field}: must be finite, got {winding_mm!r}")
    design.check_winding(winding_mm, field_name=field)
    if limits.max_mm is not None and winding_mm > limits.max_mm:
        raise InputError(f"{field}: {winding_mm:g} mm is beyond --max-winding = {limits.max_mm:g} mm")
    if limits.min_mm is not None and winding_mm < limits.min_mm:
        raise InputError(f"{field}: {winding_mm:g} mm is below --min-winding = {limits.min_mm:g} mm")


def counts_range(design: Design, calibration: Calibration,
                 limits: WindingLimits = WindingLimits()) -> tuple[int, int]:
    """The allowed range in encoder counts, for the controller's ``LIM``.

    The design's limit rounds inward (the last count strictly below l0); a configured limit
    rounds like [`Calibration.mm_to_counts`][cr_design.hardware.pulley.Calibration.mm_to_counts], so that a winding equal to it is allowed.
    """
    k = calibration.counts_per_mm
    edge = math.ceil(design.tendon_length_mm * k) - 1
    w_lo, w_hi = -edge, edge
    if limits.min_mm is not None:
        w_lo = max(w_lo, int(round(limits.min_mm * k)))
    if limits.max_mm is not None:
        w_hi = min(w_hi, int(round(limits.max_mm * k)))
    if w_lo >= w_hi:
        raise InputError("--min-winding/--max-winding: range is narrower than one encoder count")
    if calibration.direction > 0:
        return w_lo, w_hi
    return -w_hi, -w_lo
