"""The tendons: friction, sliding directions, the legacy tendon's sides and path, and routes.

Several tendons and motors (NOTES.md "Several tendons and motors"):
A [`TendonRoute`][cr_design.tendons.TendonRoute] says where one tendon runs: its signed guide offset at
the base (+R on +y, -R on -y), the segments in which it crosses the centreline, the disc it ends
(is anchored) at and the motor that winds it. [`Design.tendons`][cr_design.design.Design] lists them;
[`Design.routes`][cr_design.design.Design] always gives the effective routes, with the defaults filled
in (the legacy single tendon is one route at +R, ending at the tip, on motor 0).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from numbers import Integral

import numpy as np
from numpy.typing import NDArray

from cr_design.errors import InputError
from cr_design.validate import non_negative, number

#: Most tendons of one design.
MAX_TENDONS = 4


#: Directions in which the tendon slides through its guides: toward the motor while winding up
#: (``"wind"``) or toward the tip while releasing (``"release"``). They matter only with friction.
DIRECTIONS = ("wind", "release")

#: The largest friction coefficient a design may state (tendon on disc / rod, dry).
MAX_FRICTION_COEFFICIENT = 1.0

#: How a model treats the tendon's elasticity (``ReducedConfig.tendon``, ``ExudynConfig.tendon``):
#: ``"inextensible"`` (its path length is a constraint) or ``"spring"`` (tension k (path - length)).
TENDON_KINDS = ("inextensible", "spring")


@dataclass(frozen=True)
class Tendon:
    """The tendon (NOTES.md: "Friction and rigid discs"): its capstan friction at the guide points."""

    friction_coefficient: float = 0.0
    """Coulomb friction coefficient mu between tendon and guides (disc holes, crossing holes);
    0 is the frictionless model. At a guide point where the tendon turns by phi, the tensions of
    the pieces before and after differ by the factor exp(mu phi)."""

    def __post_init__(self) -> None:
        mu = non_negative("tendon.friction_coefficient", self.friction_coefficient)
        if mu > MAX_FRICTION_COEFFICIENT:
            raise InputError(
                f"tendon.friction_coefficient: must be in 0..{MAX_FRICTION_COEFFICIENT:g}, got {mu:g}"
            )
        object.__setattr__(self, "friction_coefficient", mu)


def check_direction(direction: object, field_name: str = "direction") -> str:
    """Return ``direction`` if it is one of `DIRECTIONS`, else raise InputError."""
    if direction not in DIRECTIONS:
        raise InputError(f"{field_name}: expected one of {', '.join(DIRECTIONS)}, got {direction!r}")
    return str(direction)


def direction_sign(direction: str) -> float:
    """c / mu of the capstan slip law T_{i+1} = T_i exp(c phi_i) (NOTES.md): -1 for ``wind`` (the
    tension falls toward the tip), +1 for ``release``.

    Raises:
        InputError: ``direction`` is not one of `DIRECTIONS`.
    """
    return -1.0 if check_direction(direction) == "wind" else 1.0


def _index(name: str, value: object, low: int) -> int:
    if isinstance(value, bool) or not isinstance(value, Integral) or int(value) < low:
        raise InputError(f"{name}: expected an integer >= {low}, got {value!r}")
    return int(value)


def tendon_sides(n_segments: int, crossings: tuple[int, ...]) -> NDArray[np.float64]:
    """Side (+1 = +y, -1 = -y) of the main tendon at discs 0..N, shape (N + 1,): the one rule.

    The tendon starts on +y at the clamp and changes side in each crossing segment j (between
    discs j - 1 and j), so disc j and the discs after it until the next crossing are on the other side.
    """
    sides = np.ones(n_segments + 1)
    side = 1.0
    for n in range(1, n_segments + 1):
        if n in crossings:
            side = -side
        sides[n] = side
    return sides


def tendon_path_straight_mm(
    segments_mm: NDArray[np.float64] | tuple[float, ...], crossings: tuple[int, ...], radius_mm: float
) -> float:
    """Tendon path length l0 from the base guide hole to the tip anchor on the straight rod, mm.

    A plain segment contributes its length d_n; a crossing segment j, where the tendon runs from
    one guide hole through the centreline at the segment's midpoint to the opposite hole,
    contributes sqrt(d_j^2 + (2R)^2) (the paper's Eq. 2 without the winding factor).
    """
    d = np.asarray(segments_mm, dtype=float)
    total = float(d.sum())
    for j in crossings:
        dj = float(d[j - 1])
        total += math.hypot(dj, 2.0 * radius_mm) - dj
    return total


@dataclass(frozen=True)
class TendonRoute:
    """One tendon: its guide offset, crossings, end disc, friction and motor.

    ``None`` fields take the design's defaults in [`Design.routes`][cr_design.design.Design]: the
    offset +``discs.radius_mm``, the end disc N (the tip), the friction ``tendon.friction_coefficient``.
    Field errors here name ``tendons[]``; the design names the tendon's index and checks the
    bounds that depend on it (N, the rod radius, the motors used).
    """

    offset_mm: float | None = None
    """Signed guide offset at the base, mm: +R on the +y side, -R on the -y side; |offset| > rod radius."""
    crossings: tuple[int, ...] = ()
    """1-based segments j in which this tendon crosses the centreline (at the segment's midpoint)."""
    end_disc: int | None = None
    """The disc (1..N) at which the tendon ends (is anchored); it acts on the rod only below it."""
    friction_coefficient: float | None = None
    """Capstan friction coefficient of this tendon on its guides (0..1)."""
    motor: int = 0
    """0-based index of the motor that winds it."""

    def __post_init__(self) -> None:
        if self.offset_mm is not None:
            off = number("tendons[].offset_mm", self.offset_mm)
            if off == 0.0:
                raise InputError("tendons[].offset_mm: must be nonzero (+R on +y, -R on -y), got 0")
            object.__setattr__(self, "offset_mm", off)
        cross = self.crossings
        if isinstance(cross, (str, bytes)) or not hasattr(cross, "__iter__"):
            raise InputError("tendons[].crossings: expected a list of 1-based segment indices")
        checked = sorted(_index("tendons[].crossings", j, 1) for j in cross)
        if len(set(checked)) != len(checked):
            raise InputError(f"tendons[].crossings: duplicate index in {checked}")
        object.__setattr__(self, "crossings", tuple(checked))
        if self.end_disc is not None:
            object.__setattr__(self, "end_disc", _index("tendons[].end_disc", self.end_disc, 1))
        if self.friction_coefficient is not None:
            mu = non_negative("tendons[].friction_coefficient", self.friction_coefficient)
            if mu > MAX_FRICTION_COEFFICIENT:
                raise InputError(f"tendons[].friction_coefficient: must be in 0..{MAX_FRICTION_COEFFICIENT:g}, got {mu:g}")
            object.__setattr__(self, "friction_coefficient", mu)
        object.__setattr__(self, "motor", _index("tendons[].motor", self.motor, 0))

    @property
    def side(self) -> float:
        """+1 if the tendon starts on +y, -1 on -y (resolved routes only)."""
        return 1.0 if float(self.offset_mm) > 0 else -1.0  # type: ignore[arg-type]

    @property
    def radius_mm(self) -> float:
        """|offset|, mm (resolved routes only)."""
        return abs(float(self.offset_mm))  # type: ignore[arg-type]


def check_routes(
    tendons: object, n_segments: int, radius_mm: float, rod_radius_mm: float, friction: float
) -> tuple[tuple[TendonRoute, ...], tuple[TendonRoute, ...]]:
    """Validate ``Design.tendons`` against the design; return (the tendons, the resolved routes).

    Raises:
        InputError: naming ``tendons[i].field`` and what is allowed.
    """
    if isinstance(tendons, (str, bytes, dict)) or not hasattr(tendons, "__iter__"):
        raise InputError("tendons: expected a list of tendon objects")
    tendons = tuple(tendons)
    if len(tendons) > MAX_TENDONS:
        raise InputError(f"tendons: at most {MAX_TENDONS} tendons, got {len(tendons)}")
    routes = []
    for i, t in enumerate(tendons):
        if not isinstance(t, TendonRoute):
            raise InputError(f"tendons[{i}]: expected a TendonRoute")
        off = radius_mm if t.offset_mm is None else t.offset_mm
        if not abs(off) > rod_radius_mm:
            raise InputError(f"tendons[{i}].offset_mm: |offset| must be > rod radius {rod_radius_mm:g}, got {off:g}")
        end = n_segments if t.end_disc is None else t.end_disc
        if not 1 <= end <= n_segments:
            raise InputError(f"tendons[{i}].end_disc: must be in 1..{n_segments}, got {end}")
        for j in t.crossings:
            if not 1 <= j <= end:
                raise InputError(f"tendons[{i}].crossings: index {j} outside 1..{end} (its end disc)")
        mu = friction if t.friction_coefficient is None else t.friction_coefficient
        routes.append(TendonRoute(off, t.crossings, end, mu, t.motor))
    used = sorted({r.motor for r in routes})
    for i, r in enumerate(routes):
        if r.motor >= len(used):
            raise InputError(f"tendons[{i}].motor: the motors used must be 0..K-1 without a gap, got {r.motor} (used: {used})")
    return tendons, tuple(routes)


def check_windings(windings: object, n_motors: int, field_name: str = "windings_mm") -> tuple[float, ...]:
    """``windings`` as a tuple of ``n_motors`` numbers, mm.

    Raises:
        InputError: not a list of ``n_motors`` numbers.
    """
    if isinstance(windings, (str, bytes, dict)) or not hasattr(windings, "__iter__"):
        raise InputError(f"{field_name}: expected a list of {n_motors} windings in mm (one per motor)")
    out = tuple(number(f"{field_name}[{k}]", w) for k, w in enumerate(windings))  # type: ignore[union-attr]
    if len(out) != n_motors:
        raise InputError(f"{field_name}: expected {n_motors} windings (one per motor), got {len(out)}")
    return out


def route_sides(route: TendonRoute) -> NDArray[np.float64]:
    """Side (+1 = +y, -1 = -y) of a resolved route at discs 0..end_disc, shape (end_disc + 1,)."""
    sides = np.empty(int(route.end_disc) + 1)  # type: ignore[arg-type]
    side = route.side
    sides[0] = side
    for n in range(1, len(sides)):
        if n in route.crossings:
            side = -side
        sides[n] = side
    return sides


def route_length_mm(segments_mm: tuple[float, ...] | NDArray[np.float64], route: TendonRoute) -> float:
    """l0 of a resolved route on the straight rod, base guide to its end disc, mm.

    A plain segment contributes d_n, a crossing segment j sqrt(d_j^2 + (2 |offset|)^2).
    """
    d = np.asarray(segments_mm, dtype=float)[: int(route.end_disc)]  # type: ignore[arg-type]
    total = float(d.sum())
    for j in route.crossings:
        dj = float(d[j - 1])
        total += math.hypot(dj, 2.0 * route.radius_mm) - dj
    return total
