"""The uncertainty model: how a robot as built may differ from its design (NOTES.md, "As built").

Every uncertain quantity is uniform on an interval:

- the tendon's friction coefficient mu on ``[low, high]`` (a range before calibration, or the 95 %
  interval of a model calibration file, `FrictionRange.from_calibration`); without a range mu is
  the design's own value;
- each segment length d_n +- ``segment_mm`` (independently), the guide offset R +- ``radius_mm``,
  the disc thickness +- ``thickness_mm`` (all mm, additive);
- the rod's modulus E and the disc mass by a factor 1 +- ``modulus_fraction`` / ``mass_fraction``;
- the winding: the robot's winding is ``offset + scale * w`` for a commanded w, offset uniform on
  +- ``winding_offset_mm`` and scale on 1 +- ``winding_scale_fraction``.

Whether the discs are rigid (``discs.rigid``) is a property of the design, never sampled.

The uncertainty file (``--uncertainty FILE``, docs/how-to/robustness.md)::

    {"schema_version": 1, "kind": "uncertainty",
     "friction": {"low": 0.19, "high": 0.21},
     "tolerances": {"d_mm": 0.3, "R_mm": 0.2, "E_fraction": 0.1, "thickness_mm": 0.0,
                    "mass_fraction": 0.0, "winding_offset_mm": 0.0, "winding_scale_fraction": 0.0}}

``friction`` may instead be ``{"calibration": "cal.json"}`` (a path relative to the file) or
``null`` (mu fixed at the design's value); an absent tolerance is 0.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from cr_design.design import MAX_FRICTION_COEFFICIENT, MIN_SEGMENT_MM, Design
from cr_design.errors import InputError

SCHEMA_VERSION = 1
KIND = "uncertainty"

#: ``--tolerance`` key -> (Tolerances field, the file's key under "tolerances", unit, allowed upper bound).
TOLERANCE_KEYS: dict[str, tuple[str, str, str, float]] = {
    "d": ("segment_mm", "d_mm", "mm", math.inf),
    "R": ("radius_mm", "R_mm", "mm", math.inf),
    "E": ("modulus_fraction", "E_fraction", "fraction", 1.0),
    "t": ("thickness_mm", "thickness_mm", "mm", math.inf),
    "mass": ("mass_fraction", "mass_fraction", "fraction", 1.0),
    "offset": ("winding_offset_mm", "winding_offset_mm", "mm", math.inf),
    "scale": ("winding_scale_fraction", "winding_scale_fraction", "fraction", 1.0),
}
_FILE_KEYS = {v[1]: v[0] for v in TOLERANCE_KEYS.values()}


def _value(name: str, value: object, high: float = math.inf) -> float:
    """A finite number in [0, high) (``high`` infinite: any >= 0)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise InputError(f"{name}: expected a finite number >= 0, got {value!r}")
    v = float(value)
    if v < 0 or v >= high:
        allowed = ">= 0" if math.isinf(high) else f"in 0..{high:g} (below {high:g})"
        raise InputError(f"{name}: must be {allowed}, got {v:g}")
    return v


@dataclass(frozen=True)
class FrictionRange:
    """The friction coefficient mu, uniform on [low, high]; ``nominal`` is the design's mu for the nominal E."""

    low: float
    """Smallest mu (0..1)."""
    high: float
    """Largest mu (low..1)."""
    nominal: float | None = None
    """mu of the nominal robot (a calibration's estimate); None: the range's midpoint."""
    source: str = "range"
    """Where the range comes from: ``"range"`` or ``"calibration FILE"``."""

    def __post_init__(self) -> None:
        for name in ("low", "high"):
            v = _value(f"friction.{name}", getattr(self, name), math.inf)
            if v > MAX_FRICTION_COEFFICIENT:
                raise InputError(f"friction.{name}: must be in 0..{MAX_FRICTION_COEFFICIENT:g}, got {v:g}")
            object.__setattr__(self, name, v)
        if self.low > self.high:
            raise InputError(f"friction: LO must be <= HI, got {self.low:g} > {self.high:g}")
        if self.nominal is not None:
            object.__setattr__(self, "nominal", _value("friction.nominal", self.nominal, math.inf))

    @property
    def centre(self) -> float:
        """mu of the nominal robot."""
        return 0.5 * (self.low + self.high) if self.nominal is None else self.nominal

    @classmethod
    def parse(cls, text: str, option: str = "--friction-range") -> FrictionRange:
        """``LO:HI`` (two numbers in 0..1, LO <= HI)."""
        parts = str(text).split(":")
        try:
            low, high = (float(p) for p in parts)
        except ValueError:
            raise InputError(f"{option}: expected LO:HI (two numbers in 0..1), got {text!r}") from None
        try:
            return cls(low, high)
        except InputError as exc:
            raise InputError(f"{option}: {exc}") from None

    @classmethod
    def from_calibration(cls, path: str | os.PathLike) -> FrictionRange:
        """mu from a model calibration file: uniform on its 95 % interval, nominal at its estimate
        (a calibration without an interval for mu gives the range [estimate, estimate])."""
        from cr_design.calibration import ModelCalibration

        cal = ModelCalibration.load(path)
        mu = cal.friction_coefficient
        low, high = cal.ci95.get("friction_coefficient", (mu, mu))
        return cls(max(0.0, low), min(MAX_FRICTION_COEFFICIENT, high), mu, f"calibration {os.fspath(path)}")


@dataclass(frozen=True)
class Tolerances:
    """Uniform +- tolerances of the build (module docstring); 0 is exact."""

    segment_mm: float = 0.0
    """+- of each segment length d_n, mm."""
    radius_mm: float = 0.0
    """+- of the guide offset R, mm."""
    modulus_fraction: float = 0.0
    """+- of the rod's Young's modulus, a fraction of it (0..1)."""
    thickness_mm: float = 0.0
    """+- of the disc thickness, mm."""
    mass_fraction: float = 0.0
    """+- of the disc mass, a fraction of it (0..1)."""
    winding_offset_mm: float = 0.0
    """+- of the winding's offset, mm."""
    winding_scale_fraction: float = 0.0
    """+- of the winding's scale around 1 (0..1)."""

    def __post_init__(self) -> None:
        for key, (name, _, _, high) in TOLERANCE_KEYS.items():
            object.__setattr__(self, name, _value(f"tolerance {key}", getattr(self, name), high))

    @classmethod
    def parse(cls, text: str, base: Tolerances | None = None, option: str = "--tolerance") -> Tolerances:
        """``d=0.3,R=0.2,E=0.1`` (keys of `TOLERANCE_KEYS`), on top of ``base``."""
        values: dict[str, float] = {}
        for part in str(text).split(","):
            key, sep, raw = part.strip().partition("=")
            if not sep or key.strip() not in TOLERANCE_KEYS:
                raise InputError(f"{option}: expected KEY=VALUE with KEY one of {', '.join(TOLERANCE_KEYS)}, "
                                 f"got {part.strip()!r}")
            try:
                values[TOLERANCE_KEYS[key.strip()][0]] = float(raw)
            except ValueError:
                raise InputError(f"{option}: {key.strip()}: expected a number, got {raw!r}") from None
        try:
            return replace(base or cls(), **values)
        except InputError as exc:
            raise InputError(f"{option}: {exc}") from None


@dataclass(frozen=True)
class Uncertainty:
    """What is uncertain about a robot as built: its friction and its tolerances."""

    friction: FrictionRange | None = None
    """The friction coefficient's range; None: mu is the design's own value."""
    tolerances: Tolerances = field(default_factory=Tolerances)
    """The build tolerances."""

    def __post_init__(self) -> None:
        if self.friction is not None and not isinstance(self.friction, FrictionRange):
            raise InputError("friction: expected a FrictionRange or None")
        if not isinstance(self.tolerances, Tolerances):
            raise InputError("tolerances: expected a Tolerances")

    def check(self, design: Design) -> None:
        """Raise InputError unless every robot this allows can be built from ``design``."""
        tol = self.tolerances
        shortest = min(design.segments_mm)
        if shortest - tol.segment_mm < MIN_SEGMENT_MM:
            raise InputError(f"tolerance d: must leave every segment >= {MIN_SEGMENT_MM:g} mm (shortest "
                             f"{shortest:g} mm): at most {shortest - MIN_SEGMENT_MM:g}, got {tol.segment_mm:g}")
        room = design.discs.radius_mm - design.rod.diameter_mm / 2
        if tol.radius_mm >= room:
            raise InputError(f"tolerance R: must be < R - rod radius = {room:g} mm, got {tol.radius_mm:g}")
        if tol.thickness_mm >= design.discs.thickness_mm:
            raise InputError(f"tolerance t: must be < the disc thickness {design.discs.thickness_mm:g} mm, "
                             f"got {tol.thickness_mm:g}")

    @property
    def exact(self) -> bool:
        """Whether every robot is the nominal one (no tolerance, mu fixed)."""
        fixed = self.friction is None or self.friction.low == self.friction.high
        return fixed and all(getattr(self.tolerances, v[0]) == 0.0 for v in TOLERANCE_KEYS.values())

    def to_dict(self) -> dict[str, Any]:
        """The JSON object of an uncertainty file."""
        f = self.friction
        friction = None if f is None else {"low": f.low, "high": f.high, "nominal": f.nominal, "source": f.source}
        return {"schema_version": SCHEMA_VERSION, "kind": KIND, "friction": friction,
                "tolerances": {v[1]: getattr(self.tolerances, v[0]) for v in TOLERANCE_KEYS.values()}}

    @classmethod
    def from_dict(cls, obj: object, where: str = "uncertainty", folder: Path | None = None) -> Uncertainty:
        """Build from the parsed JSON of an uncertainty file (module docstring); unknown keys are refused."""
        if not isinstance(obj, dict):
            raise InputError(f"{where}: expected a JSON object")
        for key in obj:
            if key not in ("schema_version", "kind", "friction", "tolerances", "notes"):
                raise InputError(f"{where}: {key}: unknown field; allowed: schema_version, kind, friction, tolerances, notes")
        if obj.get("schema_version") != SCHEMA_VERSION:
            raise InputError(f"{where}: schema_version must be {SCHEMA_VERSION}, got {obj.get('schema_version')!r}")
        if obj.get("kind", KIND) != KIND:
            raise InputError(f"{where}: kind must be {KIND!r}, got {obj.get('kind')!r}")
        try:
            return cls(_friction(obj.get("friction"), folder), _tolerances(obj.get("tolerances", {})))
        except InputError as exc:
            raise InputError(f"{where}: {exc}") from None

    @classmethod
    def load(cls, path: str | os.PathLike) -> Uncertainty:
        """Read and validate an uncertainty file (InputError naming the file and the field)."""
        from cr_design.reading import read_json

        p = Path(path)
        return cls.from_dict(read_json(p, "uncertainty"), where=f"uncertainty {os.fspath(path)}", folder=p.parent)


def _friction(raw: object, folder: Path | None) -> FrictionRange | None:
    if raw is None:
        return None
    if not isinstance(raw, dict):
        raise InputError(f"friction: expected {{\"low\": LO, \"high\": HI}}, {{\"calibration\": FILE}} or null, got {raw!r}")
    if "calibration" in raw:
        if set(raw) != {"calibration"} or not isinstance(raw["calibration"], str):
            raise InputError("friction: {\"calibration\": FILE} takes only a file name")
        path = Path(raw["calibration"])
        return FrictionRange.from_calibration(path if path.is_absolute() or folder is None else folder / path)
    extra = set(raw) - {"low", "high", "nominal", "source"}
    if extra or not {"low", "high"} <= set(raw):
        raise InputError(f"friction: expected the fields low and high (and optionally nominal), got {sorted(raw)}")
    return FrictionRange(raw["low"], raw["high"], raw.get("nominal"), str(raw.get("source", "range")))


def _tolerances(raw: object) -> Tolerances:
    if not isinstance(raw, dict):
        raise InputError(f"tolerances: expected an object, got {raw!r}")
    for key in raw:
        if key not in _FILE_KEYS:
            raise InputError(f"tolerances: {key}: unknown field; allowed: {', '.join(_FILE_KEYS)}")
    return Tolerances(**{_FILE_KEYS[k]: v for k, v in raw.items()})
