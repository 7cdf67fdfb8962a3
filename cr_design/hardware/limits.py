"""Soft limits of the winding: the design's own limit and the user's configured range.

A winding is refused (InputError, before the port is opened) when it reaches the tendon path
length l0 of the design (``Design.check_winding``) or leaves the configured range. The same range,
in encoder counts, is sent to the controller (``LIM``), which refuses targets beyond it and
stops the motor when the encoder runs past it.

With several motors each has its own limit: its winding must stay below the path length l0 of
every tendon it winds (`motor_lengths_mm`); the configured range applies to each motor.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from cr_design.design import Design
from cr_design.errors import InputError
from cr_design.hardware.pulley import Calibration
from cr_design.tendons import route_length_mm


def motor_lengths_mm(design: Design) -> tuple[float, ...]:
    """Each motor's limit l0, mm, length K: the shortest straight path length of its tendons
    (one motor without ``tendons``: the legacy tendon's l0)."""
    if not design.tendons:
        return (design.tendon_length_mm,)
    out = [math.inf] * design.n_motors
    for route in design.routes:
        out[route.motor] = min(out[route.motor], route_length_mm(design.segments_mm, route))
    return tuple(out)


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


def allowed_range_mm(design: Design, limits: WindingLimits = WindingLimits(), motor: int = 0) -> tuple[float, float]:
    """The closed winding range that may be commanded to ``motor``, mm (strictly inside (-l0, l0))."""
    l0 = motor_lengths_mm(design)[motor]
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
    design.check_windings((winding_mm,), field_name=field)  # a one-motor design with tendons: their l0
    _check_range(winding_mm, limits, field)


def check_windings(design: Design, windings_mm: tuple[float, ...], limits: WindingLimits = WindingLimits(),
                   field: str = "windings_mm") -> None:
    """Raise InputError (naming ``field[k]``) unless every motor's winding is inside its limit
    (`motor_lengths_mm`) and the configured range; one motor: `check_winding`."""
    if len(windings_mm) != design.n_motors:
        raise InputError(f"{field}: expected {design.n_motors} windings (one per motor), got {len(windings_mm)}")
    if design.n_motors == 1:
        return check_winding(design, windings_mm[0], limits, field)
    for k, w in enumerate(windings_mm):
        if not math.isfinite(w):
            raise InputError(f"{field}[{k}]: must be finite, got {w!r}")
    design.check_windings(tuple(windings_mm), field_name=field)
    for k, w in enumerate(windings_mm):
        _check_range(w, limits, f"{field}[{k}]")
    return None


def _check_range(winding_mm: float, limits: WindingLimits, field: str) -> None:
    if limits.max_mm is not None and winding_mm > limits.max_mm:
        raise InputError(f"{field}: {winding_mm:g} mm is beyond --max-winding = {limits.max_mm:g} mm")
    if limits.min_mm is not None and winding_mm < limits.min_mm:
        raise InputError(f"{field}: {winding_mm:g} mm is below --min-winding = {limits.min_mm:g} mm")


def counts_range(design: Design, calibration: Calibration,
                 limits: WindingLimits = WindingLimits(), motor: int = 0) -> tuple[int, int]:
    """The allowed range of ``motor`` in encoder counts, for the controller's ``LIM``.

    The design's limit rounds inward (the last count strictly below l0); a configured limit
    rounds like [`Calibration.mm_to_counts`][cr_design.hardware.pulley.Calibration.mm_to_counts], so that a winding equal to it is allowed.
    """
    k = calibration.counts_per_mm
    edge = math.ceil(motor_lengths_mm(design)[motor] * k) - 1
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
