"""The model calibration file (``cr-design calibrate`` writes it) and the one helper that applies it.

A model calibration says how the real prototype differs from the nominal model: its tendon
friction coefficient mu, optionally a winding offset and scale (the effective winding of the
prototype is ``w_model = offset + scale * w_commanded``), the rod's Young's modulus and the disc
mass (identifiable only with gravity), and whether the fit modelled rigid discs. JSON::

    {"schema_version": 1, "kind": "model_calibration",
     "friction_coefficient": 0.21, "friction_coefficient_ci95": [0.19, 0.23],
     "winding_offset_mm": 0.0, "winding_scale": 1.0,
     "youngs_modulus_MPa": null, "disc_mass_g": null, "rigid_discs": true,
     "fitted": ["friction_coefficient"], "fit": {...}}

``null`` (or absent) for E, the disc mass or ``rigid_discs`` keeps the design's own value.
``*_ci95`` is the 95 % interval of a fitted parameter. ``fit`` holds the fit's statistics
(records, points, RMS residual before and after); it is informative and not validated beyond
being an object.

The pulley calibration of ``cr-design hw calibrate`` ([`cr_design.hardware.pulley`][cr_design.hardware.pulley]) is a
different file; `load_calibration_files` tells the two apart, so that ``hw wind`` and
``build`` take either or both through ``--calibration``.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field, replace
from numbers import Real
from typing import Any

from cr_design.design import MAX_FRICTION_COEFFICIENT, Design
from cr_design.errors import InputError

SCHEMA_VERSION = 1
KIND = "model_calibration"

#: The parameters a calibration can fit: file field -> (short name for ``--fit``, unit).
PARAMETERS: dict[str, tuple[str, str]] = {
    "friction_coefficient": ("mu", ""),
    "winding_offset_mm": ("offset", "mm"),
    "winding_scale": ("scale", ""),
    "youngs_modulus_MPa": ("E", "MPa"),
    "disc_mass_g": ("mass", "g"),
}
_ALLOWED = {"schema_version", "kind", "rigid_discs", "fitted", "fit", "notes", *PARAMETERS,
            *(f"{p}_ci95" for p in PARAMETERS)}


def _number(where: str, value: object, low: float | None = None, high: float | None = None,
            strict_low: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, Real) or not math.isfinite(value):
        raise InputError(f"{where}: expected a finite number, got {value!r}")
    v = float(value)
    if low is not None and (v < low or (strict_low and v == low)):
        raise InputError(f"{where}: must be {'>' if strict_low else '>='} {low:g}, got {v:g}")
    if high is not None and v > high:
        raise InputError(f"{where}: must be <= {high:g}, got {v:g}")
    return v


@dataclass(frozen=True)
class ModelCalibration:
    """How the real prototype differs from the nominal model, fitted to measurements."""

    friction_coefficient: float = 0.0
    """Tendon friction coefficient mu (0..1)."""
    winding_offset_mm: float = 0.0
    """Effective winding at a commanded winding of 0, mm (slack or pre-tension of the tendon)."""
    winding_scale: float = 1.0
    """Effective winding per commanded winding (pulley radius error, tendon stretch); > 0."""
    youngs_modulus_MPa: float | None = None
    """Rod modulus, MPa; None keeps the design's."""
    disc_mass_g: float | None = None
    """Mass of one disc, g; None keeps the design's."""
    rigid_discs: bool | None = None
    """Whether the calibrated model has rigid discs; None keeps the design's."""
    ci95: dict[str, tuple[float, float]] = field(default_factory=dict)
    """95 % interval of each fitted parameter (file field name -> (low, high))."""
    fitted: tuple[str, ...] = ()
    """File field names of the fitted parameters."""
    fit: dict[str, Any] = field(default_factory=dict)
    """Statistics of the fit (records, points, RMS residual before and after, log file)."""

    def __post_init__(self) -> None:
        _number("friction_coefficient", self.friction_coefficient, 0.0, MAX_FRICTION_COEFFICIENT)
        _number("winding_offset_mm", self.winding_offset_mm)
        _number("winding_scale", self.winding_scale, 0.0, strict_low=True)
        if self.youngs_modulus_MPa is not None:
            _number("youngs_modulus_MPa", self.youngs_modulus_MPa, 0.0, strict_low=True)
        if self.disc_mass_g is not None:
            _number("disc_mass_g", self.disc_mass_g, 0.0)
        if self.rigid_discs is not None and not isinstance(self.rigid_discs, bool):
            raise InputError(f"rigid_discs: expected true, false or null, got {self.rigid_discs!r}")
        for name in self.fitted:
            if name not in PARAMETERS:
                raise InputError(f"fitted: unknown parameter {name!r}; allowed: {', '.join(PARAMETERS)}")
        for name, ci in self.ci95.items():
            if name not in PARAMETERS or len(ci) != 2:
                raise InputError(f"{name}_ci95: expected a two-element list for a known parameter")
            lo, hi = (_number(f"{name}_ci95", v) for v in ci)
            if lo > hi:
                raise InputError(f"{name}_ci95: low {lo:g} > high {hi:g}")

    # -- the winding map -------------------------------------------------------------------
    def effective_winding_mm(self, commanded_mm: float) -> float:
        """The prototype's winding (the model's w) at a commanded winding, mm."""
        return self.winding_offset_mm + self.winding_scale * commanded_mm

    def commanded_winding_mm(self, effective_mm: float) -> float:
        """The winding to command so that the prototype reaches the model's winding ``effective_mm``, mm."""
        return (effective_mm - self.winding_offset_mm) / self.winding_scale

    @property
    def maps_winding(self) -> bool:
        """Whether the winding map is not the identity."""
        return self.winding_offset_mm != 0.0 or self.winding_scale != 1.0

    # -- file ------------------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        """The JSON object of a calibration file."""
        out: dict[str, Any] = {"schema_version": SCHEMA_VERSION, "kind": KIND}
        for name in PARAMETERS:
            out[name] = getattr(self, name)
            if name in self.ci95:
                out[f"{name}_ci95"] = list(self.ci95[name])
        out["rigid_discs"] = self.rigid_discs
        out["fitted"] = list(self.fitted)
        out["fit"] = dict(self.fit)
        return out

    @classmethod
    def from_dict(cls, obj: object, where: str = "calibration") -> ModelCalibration:
        """Build from the parsed JSON of a model calibration file; unknown keys are refused."""
        if not isinstance(obj, dict):
            raise InputError(f"{where}: expected a JSON object")
        for key in obj:
            if key not in _ALLOWED:
                raise InputError(f"{where}: {key}: unknown field; allowed: {', '.join(sorted(_ALLOWED))}")
        if obj.get("kind") != KIND:
            raise InputError(f"{where}: kind must be {KIND!r}, got {obj.get('kind')!r}")
        if obj.get("schema_version", SCHEMA_VERSION) != SCHEMA_VERSION:
            raise InputError(f"{where}: schema_version must be {SCHEMA_VERSION}, got {obj['schema_version']!r}")
        kwargs: dict[str, Any] = {k: obj[k] for k in (*PARAMETERS, "rigid_discs") if obj.get(k) is not None}
        ci = {}
        for name in PARAMETERS:
            raw = obj.get(f"{name}_ci95")
            if raw is None:
                continue
            if not isinstance(raw, list) or len(raw) != 2:
                raise InputError(f"{where}: {name}_ci95: expected a two-element list [low, high], got {raw!r}")
            ci[name] = (raw[0], raw[1])
        fitted = obj.get("fitted", [])
        if not isinstance(fitted, list) or not all(isinstance(f, str) for f in fitted):
            raise InputError(f"{where}: fitted: expected a list of parameter names")
        fit = obj.get("fit", {})
        if not isinstance(fit, dict):
            raise InputError(f"{where}: fit: expected an object")
        try:
            cal = cls(**kwargs, ci95=ci, fitted=tuple(fitted), fit=fit)
        except InputError as exc:
            raise InputError(f"{where}: {exc}") from None
        return replace(cal, ci95={k: (float(a), float(b)) for k, (a, b) in ci.items()})

    @classmethod
    def load(cls, path: str | os.PathLike) -> ModelCalibration:
        """Read and validate a model calibration file (InputError naming the file and field)."""
        from cr_design.reading import read_json

        return cls.from_dict(read_json(path, "calibration"), where=f"calibration {os.fspath(path)}")

    def save(self, path: str | os.PathLike) -> None:
        """Write the file atomically."""
        from cr_design.io import write_json

        write_json(path, self.to_dict())


def apply_calibration(design: Design, calibration: ModelCalibration | None) -> Design:
    """The design as the calibrated model sees it: the calibration's mu, and its E, disc mass and
    rigid discs where it states them. The winding (the model's w) is unchanged; what to command on
    the prototype for it is `ModelCalibration.commanded_winding_mm`.
    """
    if calibration is None:
        return design
    c = calibration
    rod = design.rod if c.youngs_modulus_MPa is None else replace(design.rod, youngs_modulus_MPa=c.youngs_modulus_MPa)
    discs = design.discs
    if c.disc_mass_g is not None:
        discs = replace(discs, mass_g=c.disc_mass_g)
    if c.rigid_discs is not None:
        discs = replace(discs, rigid=c.rigid_discs)
    # several tendons: the calibration's mu is every tendon's (a tendon's own friction is replaced too)
    tendons = tuple(replace(t, friction_coefficient=None) for t in design.tendons)
    return replace(design, rod=rod, discs=discs, tendons=tendons,
                   tendon=replace(design.tendon, friction_coefficient=c.friction_coefficient))


def commanded_design(design: Design, calibration: ModelCalibration | None) -> Design:
    """The design with its winding and its poses' windings replaced by what to command on the
    prototype (`ModelCalibration.commanded_winding_mm`), for the build sheet and ``hw wind``."""
    if calibration is None or not calibration.maps_winding:
        return design
    c = calibration
    if design.n_motors > 1:  # every motor's winding through the same map
        poses = tuple(replace(p, windings_mm=tuple(c.commanded_winding_mm(w) for w in p.windings_mm))
                      for p in design.poses)
        return replace(design, windings_mm=tuple(c.commanded_winding_mm(w) for w in design.windings_mm), poses=poses)
    poses = tuple(replace(p, winding_mm=c.commanded_winding_mm(p.winding_mm)) for p in design.poses)
    return replace(design, winding_mm=c.commanded_winding_mm(design.winding_mm), poses=poses)


def load_calibration_files(paths: list[str] | str | None, *, pulley: bool = True, model: bool = True,
                           option: str = "--calibration") -> tuple[Any, ModelCalibration | None]:
    """Read ``--calibration`` files, each a pulley calibration or a model calibration (by ``kind``).

    Args:
        paths: the files given (one option value, or a list when it may be repeated), or None.
        pulley: whether a pulley calibration (``hw calibrate``) is accepted here.
        model: whether a model calibration (``cr-design calibrate``) is accepted here.
        option: the option's name for messages.

    Returns:
        (pulley Calibration or None, ModelCalibration or None).
    """
    pulleys, cal = _read_calibration_files(paths, pulley, model, option)
    if len(pulleys) > 1:
        raise InputError(f"{option}: two pulley files given; give at most one of each")
    return next((c for c, _ in pulleys.values()), None), cal


def load_motor_calibrations(paths: list[str] | str | None, n_motors: int,
                            option: str = "--calibration") -> tuple[tuple[Any, ...], ModelCalibration | None]:
    """`load_calibration_files` for K motors: at most one pulley file per motor (its ``"motor"``
    field, written by ``hw calibrate --motor M``; absent: motor 0) and one model calibration.

    Returns:
        (one pulley Calibration or None per motor, length ``n_motors``; ModelCalibration or None).
    """
    pulleys, cal = _read_calibration_files(paths, True, True, option)
    for motor, path in ((m, p) for m, (_, p) in pulleys.items()):
        if motor >= n_motors:
            raise InputError(f"{option}: {path} calibrates motor {motor}; the design has {n_motors} motor(s) (0..{n_motors - 1})")
    return tuple(pulleys[m][0] if m in pulleys else None for m in range(n_motors)), cal


def _read_calibration_files(paths, pulley: bool, model: bool, option: str) -> tuple[dict[int, Any], ModelCalibration | None]:
    """The pulley calibrations by motor ({motor: (Calibration, path)}) and the model calibration."""
    from cr_design.hardware.pulley import Calibration, pulley_motor
    from cr_design.reading import read_json

    if paths is None:
        return {}, None
    paths = [paths] if isinstance(paths, str) else list(paths)
    pulleys: dict[int, Any] = {}
    found: ModelCalibration | None = None
    for path in paths:
        obj = read_json(path, "calibration")
        kind = obj.get("kind", "pulley") if isinstance(obj, dict) else None
        if kind == "pulley" and not {"pulley_radius_mm", "counts_per_output_rev"} & set(obj):
            what = "a design file" if "segments_mm" in obj else "not a calibration file"
            raise InputError(f"{option}: {path} is {what}; expected a model calibration (cr-design calibrate)"
                             f"{' or a pulley calibration (cr-design hw calibrate)' if pulley else ''}")
        if kind == KIND:
            if not model:
                raise InputError(f"{option}: {path} is a model calibration (cr-design calibrate); here only a pulley "
                                 "calibration (cr-design hw calibrate) applies")
            if found is not None:
                raise InputError(f"{option}: two model calibration files given; give at most one of each")
            found = ModelCalibration.from_dict(obj, where=f"calibration {path}")
        elif kind == "pulley" and isinstance(obj, dict):
            if not pulley:
                raise InputError(f"{option}: {path} is a pulley calibration (cr-design hw calibrate); expected a "
                                 "model calibration (cr-design calibrate)")
            where = f"calibration {path}"
            motor = pulley_motor(obj, where)
            if motor in pulleys:
                raise InputError(f"{option}: two pulley files for motor {motor} given ({pulleys[motor][1]}, {path})")
            pulleys[motor] = (Calibration.from_dict({k: v for k, v in obj.items() if k != "kind"}, where=where), path)
        else:
            raise InputError(f"calibration {path}: kind must be 'pulley' or {KIND!r}, got {kind!r}")
    return pulleys, found
