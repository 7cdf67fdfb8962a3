"""The pulley and encoder calibration: winding in mm to encoder counts and back.

A calibration file is JSON with a ``schema_version``; ``cr-design hw calibrate`` writes one.
Without a file the defaults hold: a 5 mm pulley radius (the paper does not state it) and the
Pololu 3078 encoder, 12 counts per motor revolution times the 248.98:1 gearbox.
"""

from __future__ import annotations

import math
import os
from dataclasses import asdict, dataclass
from numbers import Real

from cr_design.errors import InputError
from cr_design.hardware.protocol import MAX_MOTORS

SCHEMA_VERSION = 1
#: 12 counts per motor revolution (Pololu magnetic encoder, both edges of both channels) x 248.98.
DEFAULT_COUNTS_PER_REV = 12 * 248.98


@dataclass(frozen=True)
class Calibration:
    """How the pulley turns tendon length into encoder counts."""

    pulley_radius_mm: float = 5.0
    """Effective radius at which the tendon winds on the pulley, mm (tendon length per radian)."""
    counts_per_output_rev: float = DEFAULT_COUNTS_PER_REV
    """Encoder counts per revolution of the gearbox output (the pulley), counts."""
    direction: int = 1
    """+1 when positive counts wind the main tendon (w > 0), -1 when the motor is mounted the other way."""

    def __post_init__(self) -> None:
        for name in ("pulley_radius_mm", "counts_per_output_rev"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, Real) or not math.isfinite(v) or v <= 0:
                raise InputError(f"calibration.{name}: must be a finite number > 0, got {v!r}")
            object.__setattr__(self, name, float(v))
        if self.direction not in (1, -1) or isinstance(self.direction, bool):
            raise InputError(f"calibration.direction: must be +1 or -1, got {self.direction!r}")
        object.__setattr__(self, "direction", int(self.direction))

    @property
    def counts_per_mm(self) -> float:
        """Encoder counts per mm of tendon wound (without the direction sign)."""
        return self.counts_per_output_rev / (2.0 * math.pi * self.pulley_radius_mm)

    def mm_to_counts(self, winding_mm: float) -> int:
        """Encoder target for a winding, counts (nearest integer)."""
        return int(round(self.direction * winding_mm * self.counts_per_mm))

    def counts_to_mm(self, counts: int | float) -> float:
        """Winding at an encoder position, mm."""
        return self.direction * float(counts) / self.counts_per_mm

    def to_dict(self) -> dict:
        """The JSON object of a calibration file."""
        return {"schema_version": SCHEMA_VERSION, **asdict(self)}

    @classmethod
    def from_dict(cls, obj: object, where: str = "calibration") -> Calibration:
        """Build from the parsed JSON of a calibration file; unknown keys are refused."""
        if not isinstance(obj, dict):
            raise InputError(f"{where}: expected a JSON object")
        allowed = {"schema_version", "pulley_radius_mm", "counts_per_output_rev", "direction", "notes", "motor"}
        for key in obj:
            if key not in allowed:
                raise InputError(f"{where}: {key}: unknown field; allowed: {', '.join(sorted(allowed))}")
        if obj.get("schema_version", SCHEMA_VERSION) != SCHEMA_VERSION:
            raise InputError(f"{where}: schema_version must be {SCHEMA_VERSION}, got {obj['schema_version']!r}")
        kwargs = {k: obj[k] for k in ("pulley_radius_mm", "counts_per_output_rev", "direction") if k in obj}
        return cls(**kwargs)

    @classmethod
    def load(cls, path: str | os.PathLike) -> Calibration:
        """Read a calibration file (InputError naming the file and field on any problem)."""
        from cr_design.reading import read_json

        obj = read_json(path, "calibration")
        return cls.from_dict(obj, where=f"calibration {os.fspath(path)}")

    def save(self, path: str | os.PathLike, motor: int = 0) -> None:
        """Write the calibration file atomically; ``motor`` (0-based) is written when it is not 0."""
        from cr_design.io import write_json

        write_json(path, {**self.to_dict(), **({"motor": motor} if motor else {})})


def pulley_motor(obj: dict, where: str = "calibration") -> int:
    """The motor (0-based) a pulley calibration file is for: its ``"motor"`` field, 0 when absent."""
    m = obj.get("motor", 0)
    if isinstance(m, bool) or not isinstance(m, int) or not 0 <= m < MAX_MOTORS:
        raise InputError(f"{where}: motor: must be an integer in 0..{MAX_MOTORS - 1}, got {m!r}")
    return m


def load_pulley(path: str | os.PathLike | None) -> Calibration:
    """The pulley calibration in the file ``path``, or the defaults when ``path`` is None."""
    return Calibration() if path is None else Calibration.load(path)


def radius_from_measurement(measured_mm: float, turns: float) -> tuple[float, int]:
    """Pulley radius and direction from a tendon length measured after ``turns`` output turns.

    Args:
        measured_mm: tendon length wound in (> 0) or paid out (< 0) on the main tendon, mm.
        turns: output revolutions commanded (positive counts), turns.

    Returns:
        (radius_mm, direction): radius = |measured| / (2 pi turns); direction = sign(measured).
    """
    if not math.isfinite(measured_mm) or measured_mm == 0:
        raise InputError(f"--measured: must be a finite non-zero length in mm, got {measured_mm!r}")
    if not math.isfinite(turns) or turns <= 0:
        raise InputError(f"--turns: must be > 0, got {turns!r}")
    return abs(measured_mm) / (2.0 * math.pi * turns), (1 if measured_mm > 0 else -1)
