"""A setup: the values the paper leaves unstated (guide offset R, target constants), as one object.

The project's defaults (NOTES.md) are one setup (`DEFAULT`: R = 10 mm, every target family
at its library defaults). ``data/setups/paper_inferred.json`` is another, inferred from the
paper's nine published designs (study ``paper_setup``). ``optimize``, ``simulate`` and
``reproduce`` take ``--setup FILE``; a setup changes

- the disc offset R of a design ([`Setup.apply`][cr_design.setups.Setup.apply]; the winding keeps its value in the paper's
  convention, w L / l0, so a published design stays at the paper's winding), and
- the parameters of a library target that its spec leaves out ([`Setup.target_spec`][cr_design.setups.Setup.target_spec];
  ``circle`` becomes ``circle:turn_deg=...``; a parameter written in the spec wins).

This module does no I/O: [`cr_design.io.load_setup`][cr_design.io.load_setup] reads a setup file.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from numbers import Real
from typing import Any

from cr_design.design import Design, Pose
from cr_design.errors import InputError

SETUP_SCHEMA = 1
_KEYS = {"schema_version", "name", "note", "radius_mm", "targets", "uncertainty"}

Params = tuple[tuple[str, tuple[tuple[str, float], ...]], ...]


def _finite(where: str, value: object) -> float:
    if isinstance(value, bool) or not isinstance(value, Real) or not math.isfinite(float(value)):
        raise InputError(f"{where}: expected a finite number, got {value!r}")
    return float(value)


@dataclass(frozen=True)
class Setup:
    """R and the target families' parameters under which designs are simulated and scored.

    Build one with [`create`][cr_design.setups.Setup.create] (from plain dicts); fields hold sorted tuples so that a setup
    is hashable.
    """

    name: str = "defaults"
    """A short name for reports (``defaults``, ``paper_inferred``)."""
    radius_mm: float = 10.0
    """Lateral offset R of the guide holes, mm (> 0)."""
    targets: Params = ()
    """Per library family the parameters it sets: ``(("circle", (("turn_deg", 197.0),)), ...)``."""
    uncertainty: tuple[tuple[str, float], ...] = ()
    """One-sigma uncertainty of each inferred value (``radius_mm``, ``circle.turn_deg``), same units."""
    note: str = ""
    """Where the values come from."""

    def __post_init__(self) -> None:
        from cr_design.targets import FAMILIES

        if not isinstance(self.name, str) or not self.name.strip():
            raise InputError("setup name: expected a non-empty string")
        r = _finite("setup radius_mm", self.radius_mm)
        if r <= 0:
            raise InputError(f"setup radius_mm: must be > 0 mm, got {r:g}")
        object.__setattr__(self, "radius_mm", r)
        fams = []
        for fam, params in self.targets:
            if fam not in FAMILIES:
                raise InputError(f"setup targets: unknown family {fam!r}; known: {', '.join(FAMILIES)}")
            spec = FAMILIES[fam]
            checked = []
            for key, value in params:
                if key not in spec.params:
                    allowed = ", ".join(spec.params) or "none"
                    raise InputError(f"setup targets.{fam}: unknown parameter {key!r}; allowed: {allowed}")
                v = _finite(f"setup targets.{fam}.{key}", value)
                lo, hi = spec.bounds[key]
                if not lo <= v <= hi:
                    raise InputError(f"setup targets.{fam}.{key}: must be in [{lo:g}, {hi:g}], got {v:g}")
                checked.append((key, v))
            fams.append((fam, tuple(sorted(checked))))
        object.__setattr__(self, "targets", tuple(sorted(fams)))
        unc = []
        for key, value in self.uncertainty:
            v = _finite(f"setup uncertainty.{key}", value)
            if v < 0:
                raise InputError(f"setup uncertainty.{key}: must be >= 0, got {v:g}")
            unc.append((str(key), v))
        object.__setattr__(self, "uncertainty", tuple(unc))
        if not isinstance(self.note, str):
            raise InputError("setup note: expected a string")

    @classmethod
    def create(cls, name: str = "defaults", radius_mm: float = 10.0,
               targets: dict[str, dict[str, float]] | None = None,
               uncertainty: dict[str, float] | None = None, note: str = "") -> Setup:
        """A setup from plain dicts: ``targets = {"circle": {"turn_deg": 197.0}, ...}``."""
        if targets is not None and not isinstance(targets, dict):
            raise InputError("setup targets: expected an object {family: {parameter: value}}")
        fams = []
        for fam, params in (targets or {}).items():
            if not isinstance(params, dict):
                raise InputError(f"setup targets.{fam}: expected an object {{parameter: value}}")
            fams.append((fam, tuple(params.items())))
        if uncertainty is not None and not isinstance(uncertainty, dict):
            raise InputError("setup uncertainty: expected an object {name: value}")
        return cls(name, radius_mm, tuple(fams), tuple((uncertainty or {}).items()), note)

    def params(self, family: str) -> dict[str, float]:
        """The parameters this setup sets for ``family`` (empty when none)."""
        return dict(dict(self.targets).get(family, ()))

    def target_spec(self, spec: str) -> str:
        """``spec`` with this setup's parameters filled in where the spec leaves them out.

        Non-library specs (``csv:...``, ``curvature:...``) and families the setup does not set
        are returned unchanged.
        """
        from cr_design.targets import FAMILIES

        name, _, rest = spec.strip().partition(":")
        family = name.strip().lower()
        mine = self.params(family)
        if family not in FAMILIES or not mine:
            return spec
        given = {p.partition("=")[0].strip() for p in rest.split(",") if p.strip()}
        extra = [f"{k}={v:.6g}" for k, v in mine.items() if k not in given]
        return f"{family}:{','.join([p.strip() for p in rest.split(',') if p.strip()] + extra)}"

    def apply(self, design: Design) -> Design:
        """``design`` with this setup's R; its windings keep their value in the paper's convention.

        The paper's winding is w L / l0 (NOTES.md); l0 depends on R where the tendon crosses the
        rod, so each winding is scaled by l0(R) / l0 (no change for a design without crossings).
        """
        if design.discs.radius_mm == self.radius_mm:
            return design
        moved = replace(design, discs=replace(design.discs, radius_mm=self.radius_mm), poses=())
        f = moved.tendon_length_mm / design.tendon_length_mm
        poses = tuple(Pose(p.target, p.winding_mm * f) for p in design.poses)
        return replace(moved, winding_mm=design.winding_mm * f, poses=poses)

    def to_dict(self) -> dict[str, Any]:
        """JSON form (``schema_version``, ``name``, ``note``, ``radius_mm``, ``targets``, ``uncertainty``)."""
        return {"schema_version": SETUP_SCHEMA, "name": self.name, "note": self.note, "radius_mm": self.radius_mm,
                "targets": {f: dict(p) for f, p in self.targets}, "uncertainty": dict(self.uncertainty)}

    def describe(self) -> str:
        """One line: ``R = 10 mm; circle turn_deg=180; ...``."""
        parts = [f"R = {self.radius_mm:.3g} mm"]
        parts += [f"{f} " + ", ".join(f"{k}={v:.4g}" for k, v in p) for f, p in self.targets]
        return "; ".join(parts)


def setup_from_dict(obj: Any, where: str = "setup") -> Setup:
    """Validate a setup file's JSON object (see [`Setup.to_dict`][cr_design.setups.Setup.to_dict]).

    Raises:
        InputError: a missing or unknown field, a wrong schema, a value out of range.
    """
    if not isinstance(obj, dict):
        raise InputError(f"{where}: expected a JSON object")
    unknown = sorted(set(obj) - _KEYS)
    if unknown:
        raise InputError(f"{where}: unknown field {unknown[0]!r}; allowed: {', '.join(sorted(_KEYS))}")
    if obj.get("schema_version") != SETUP_SCHEMA:
        raise InputError(f"{where}: schema_version must be {SETUP_SCHEMA}, got {obj.get('schema_version')!r}")
    if "radius_mm" not in obj:
        raise InputError(f"{where}: radius_mm is required (the guide-hole offset R, mm)")
    return Setup.create(obj.get("name", "setup"), obj["radius_mm"], obj.get("targets", {}),
                        obj.get("uncertainty", {}), obj.get("note", ""))


#: The project's defaults (NOTES.md): R = 10 mm, every family at its library defaults.
DEFAULT = Setup()
