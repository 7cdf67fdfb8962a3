"""Verification: the reduced model's shape against the independent Exudyn model's.

[`compare_shapes`][cr_design.verify.compare_shapes] is pure arithmetic on two Shapes; [`verify`][cr_design.verify.verify] runs both models on one
design and compares them. The measures: the largest centreline distance at equal (undeformed) arc
length, in mm and % of L, and where it occurs; the tip distance; the tension difference; the
verdict against a tolerance in % of L (default 0.5 %): ``agree``, ``disagree`` (both models
converged, on equilibria farther apart than the tolerance: the line names the distance, the limit
and which equilibrium has the lower potential energy) or ``failed`` (a model did not converge).
The Exudyn model judges no distance itself: the verdict is made here.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from cr_design.design import Design
from cr_design.errors import InputError
from cr_design.shape import Shape, read_only
from cr_design.shape_measures import centreline_distance, potential_energy_Nmm

__all__ = ["Comparison", "DEFAULT_TOLERANCE_PERCENT", "compare_shapes", "comparison_to_dict", "verify"]

#: Default verdict tolerance, % of L.
DEFAULT_TOLERANCE_PERCENT = 0.5


@dataclass(frozen=True, eq=False)
class Comparison:
    """How far two shapes of the same design are apart."""

    reference: Shape
    """The shape compared against (the reduced model's)."""
    other: Shape
    """The other shape (the Exudyn model's)."""
    s_mm: NDArray[np.float64]
    """Arc lengths at which the centrelines were compared, shape (S,), mm."""
    distance_mm: NDArray[np.float64]
    """Centreline distance at each of those arc lengths, shape (S,), mm."""
    max_distance_mm: float
    """Largest centreline distance, mm."""
    max_distance_percent: float
    """Largest centreline distance, % of L."""
    at_s_mm: float
    """Arc length of the largest distance, mm."""
    tip_distance_mm: float
    """Distance between the tips, mm."""
    tension_difference_N: float
    """other.tension_N - reference.tension_N, N."""
    antagonist_tension_difference_N: float
    """The same for the antagonistic tendon, N."""
    tolerance_percent: float
    """The verdict's tolerance, % of L."""
    agree: bool
    """Both converged and the largest distance is within the tolerance."""
    verdict: str
    """One line: ``agree``/``disagree``/``failed`` with the numbers or the reason."""
    info: Mapping[str, Any] = field(default_factory=dict)
    """Extras (solve times), read-only after construction."""
    piece_tension_difference_N: NDArray[np.float64] | None = None
    """other - reference for every tendon piece of the main tendon, base to tip, shape
    (design.n_tendon_pieces,), N (the same as the tension difference without friction)."""
    piece_tension_difference_percent: float = 0.0
    """Largest |difference| of a piece's tension, % of the reference's largest piece tension
    (0 when both tendons are slack); several tendons: over every tendon's pieces."""
    tendon_tension_difference_N: NDArray[np.float64] | None = None
    """Several tendons: other - reference of each route's tension, shape (T,), N (None for one tendon)."""

    def __post_init__(self) -> None:
        object.__setattr__(self, "info", read_only(self.info))


def compare_shapes(reference: Shape, other: Shape, tolerance_percent: float = DEFAULT_TOLERANCE_PERCENT) -> Comparison:
    """Compare two shapes of the same design at equal arc length.

    The centrelines are compared at the stations of the coarser shape ([`centreline_distance`][cr_design.shape_measures.centreline_distance]).

    Raises:
        InputError: the shapes are of rods of different length, or the tolerance is not > 0.
    """
    if not (np.isfinite(tolerance_percent) and tolerance_percent > 0):
        raise InputError(f"--tolerance: must be a finite number > 0 (% of L), got {tolerance_percent!r}")
    length = reference.length_mm
    if abs(other.length_mm - length) > 1e-9 * length:
        raise InputError(f"shapes: rod lengths differ ({reference.length_mm:g} and {other.length_mm:g} mm)")
    s, dist = centreline_distance(reference, other)
    k = int(np.argmax(dist))
    max_mm = float(dist[k])
    pct = 100.0 * max_mm / length
    tip = float(np.linalg.norm(reference.tip_mm - other.tip_mm))
    dt = float(other.tension_N - reference.tension_N)
    dta = float(other.antagonist_tension_N - reference.antagonist_tension_N)
    failed = [sh for sh in (reference, other) if not sh.converged]
    if failed:
        reasons = "; ".join(f"{sh.model}: {sh.message}" for sh in failed)
        verdict = f"failed: {reasons} (largest distance {pct:.4f} % of L)"
        agree = False
    else:
        agree = pct <= tolerance_percent
        word = "agree" if agree else "disagree"
        verdict = (f"{word}: largest centreline distance {pct:.4f} % of L "
                   f"({'<=' if agree else '>'} the limit {tolerance_percent:g} %)")
        if not agree:
            verdict += _energies(reference, other)
    dpiece = np.asarray(other.piece_tensions_N, dtype=float) - np.asarray(reference.piece_tensions_N, dtype=float)
    ref_pieces, all_d = [reference.piece_tensions_N], [dpiece]
    dtendon = None
    if reference.tendon_piece_tensions_N is not None and other.tendon_piece_tensions_N is not None:
        dtendon = other.tensions_N - reference.tensions_N  # several tendons: per tendon
        ref_pieces = list(reference.tendon_piece_tensions_N)
        all_d = [o - r for o, r in zip(other.tendon_piece_tensions_N, reference.tendon_piece_tensions_N)]
        verdict += "; tension per tendon " + ", ".join(
            f"{r:.4f} / {o:.4f} N" for r, o in zip(reference.tensions_N, other.tensions_N)) + \
            f" ({reference.model} / {other.model})"
    scale = max(float(np.max(np.abs(p), initial=0.0)) for p in ref_pieces)
    big = max(float(np.max(np.abs(d), initial=0.0)) for d in all_d)
    dpiece_pct = 100.0 * big / scale if scale > 0 else 0.0
    return Comparison(reference, other, s, dist, max_mm, pct, float(s[k]), tip, dt, dta, float(tolerance_percent),
                      agree, verdict, piece_tension_difference_N=dpiece, piece_tension_difference_percent=dpiece_pct,
                      tendon_tension_difference_N=dtendon)


def _energies(reference: Shape, other: Shape) -> str:
    """``; potential energy ...: ... is lower`` of two disagreeing shapes: the energies the Exudyn
    model noted against this reference (with its gravity), else both without gravity."""
    mine, theirs = other.info.get("energy_Nmm"), other.info.get("reference_energy_Nmm")
    if mine is None or theirs is None:
        mine, theirs = potential_energy_Nmm(other), potential_energy_Nmm(reference)
    lower = f"the {other.model} one" if mine < theirs else f"the {reference.model} one"
    return (f"; potential energy {theirs:.4g} N mm ({reference.model}), {mine:.4g} N mm ({other.model}): "
            f"{lower} is lower")


def verify(design: Design, tolerance_percent: float = DEFAULT_TOLERANCE_PERCENT, *, gravity: bool = False,
           gravity_direction_deg: float = -90.0, reduced_options: dict[str, Any] | None = None,
           exudyn_options: dict[str, Any] | None = None, direction: str = "wind", start: str = "reduced") -> Comparison:
    """Solve ``design`` with the reduced model and with Exudyn; compare.

    Args:
        design: the robot at its winding.
        tolerance_percent: verdict tolerance, % of L.
        gravity: whether gravity acts (in both models).
        gravity_direction_deg: its direction, degrees from +x.
        reduced_options: further ReducedConfig fields (for example ``resolution_mm``).
        exudyn_options: further ExudynConfig fields (for example ``element_length_mm``).
        direction: ``"wind"`` or ``"release"``, the slip branch of both models (with friction,
            ``design.tendon.friction_coefficient`` > 0; each model solves its own friction).
        start: where the Exudyn solve starts: ``"reduced"`` (warm from the reduced shape) or
            ``"straight"`` (load steps from the straight rod; the Exudyn solve then takes nothing
            from the reduced model).
    """
    from cr_design.design import check_direction
    from cr_design.models import get_model
    from cr_design.models.exudyn.config import STARTS
    from cr_design.models.exudyn.friction import friction_reference
    from cr_design.validate import choice

    check_direction(direction, "--direction")
    choice("--start", start, STARTS)
    physics = dict(gravity=gravity, gravity_direction_deg=gravity_direction_deg)
    reduced_model = get_model("reduced", **physics, **(reduced_options or {}))
    if any(r.friction_coefficient for r in design.routes):
        reduced = friction_reference(reduced_model, design, direction)
    else:
        reduced = reduced_model.solve(design)
    model = get_model("exudyn", **physics, **{"start": start, **(exudyn_options or {})})
    exudyn = model.solve(design, initial=reduced, direction=direction)
    comparison = compare_shapes(reduced, exudyn, tolerance_percent)
    return replace(comparison, info={**comparison.info, "direction": direction, "start": start, "reduced_ms": float(reduced.solve_ms),
                                     "exudyn_ms": float(exudyn.solve_ms),
                                     "exudyn_solver_ms": float(exudyn.info.get("exudyn_ms", float("nan")))})


def comparison_to_dict(c: Comparison) -> dict[str, Any]:
    """The JSON object of ``cr-design verify --json`` (both shapes included)."""
    from cr_design.io import shape_to_dict

    return {
        "winding_mm": float(c.reference.winding_mm),
        "length_mm": float(c.reference.length_mm),
        "tolerance_percent": c.tolerance_percent,
        "max_distance_mm": c.max_distance_mm,
        "max_distance_percent": c.max_distance_percent,
        "at_s_mm": c.at_s_mm,
        "tip_distance_mm": c.tip_distance_mm,
        "tension_difference_N": c.tension_difference_N,
        "direction": c.info.get("direction", "wind"),
        "friction_coefficient": float(c.reference.design.tendon.friction_coefficient),
        "piece_tension_difference_N": [float(t) for t in c.piece_tension_difference_N],
        "piece_tension_difference_percent": c.piece_tension_difference_percent,
        "antagonist_tension_difference_N": c.antagonist_tension_difference_N,
        **({} if c.tendon_tension_difference_N is None else {
            "tendon_tension_difference_N": [float(t) for t in c.tendon_tension_difference_N],
            "friction_coefficients": [float(r.friction_coefficient) for r in c.reference.design.routes]}),
        "agree": bool(c.agree),
        "verdict": c.verdict,
        "info": dict(c.info),
        "reduced": shape_to_dict(c.reference),
        "exudyn": shape_to_dict(c.other),
    }
