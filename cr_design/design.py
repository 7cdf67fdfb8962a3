"""What is built: the rod, the discs and the design (segment lengths, crossings, winding).

All dataclasses are frozen and validated on construction; a bad value raises
[`InputError`][cr_design.errors.InputError] naming the field and the allowed range. Variants come from
`dataclasses.replace`. Units live in the field names (NOTES.md: mm, N, MPa, rad).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from numbers import Integral

import numpy as np
from numpy.typing import NDArray

from cr_design.cad.fit import BuildFit, check_fit
from cr_design.errors import InputError
from cr_design.tendons import (
    DIRECTIONS,
    MAX_FRICTION_COEFFICIENT,
    TENDON_KINDS,
    Tendon,
    TendonRoute,
    check_routes,
    check_windings,
    route_length_mm,
    tendon_path_straight_mm,
    check_direction,
    direction_sign,
    tendon_sides,
)
from cr_design.validate import non_negative, number, positive

__all__ = [
    "DIRECTIONS", "MAX_FRICTION_COEFFICIENT", "TENDON_KINDS", "Design", "Discs", "Groove", "Pose", "Rod", "Tendon",
    "TendonRoute", "check_direction", "direction_sign", "tendon_path_straight_mm", "tendon_sides",
]

#: Most segments of a design (a solve of 50 segments takes a few seconds; the paper uses 5-6).
MAX_SEGMENTS = 50
#: Shortest segment, mm (the discs are 3 mm thick; shorter segments are not buildable).
MIN_SEGMENT_MM = 1.0
#: Standard gravity in m/s^2 (weights are computed in N from masses in g and densities in g/cm^3).
GRAVITY_M_S2 = 9.81


@dataclass(frozen=True)
class Groove:
    """The rectangular axial groove of the paper's rod (1.3 mm x 0.4 mm).

    The groove is cut at the rod's surface in the bending plane; it changes the area and the
    second moment of area of the cross-section.
    """

    width_mm: float = 1.3
    """Groove width across the rod surface, mm."""
    depth_mm: float = 0.4
    """Groove depth into the rod, mm."""

    def __post_init__(self) -> None:
        object.__setattr__(self, "width_mm", positive("rod.groove.width_mm", self.width_mm))
        object.__setattr__(self, "depth_mm", positive("rod.groove.depth_mm", self.depth_mm))


@dataclass(frozen=True)
class Rod:
    """The flexible TPU rod (NOTES.md defaults: TPU 95A, 4 mm solid circle, E = 26 MPa)."""

    diameter_mm: float = 4.0
    """Outer diameter, mm."""
    youngs_modulus_MPa: float = 26.0
    """Young's modulus, MPa = N/mm^2."""
    density_g_cm3: float = 1.22
    """Density, g/cm^3."""
    groove: Groove | None = None
    """Optional axial groove; ``None`` is a solid circle."""

    def __post_init__(self) -> None:
        d = positive("rod.diameter_mm", self.diameter_mm)
        object.__setattr__(self, "diameter_mm", d)
        object.__setattr__(
            self, "youngs_modulus_MPa", positive("rod.youngs_modulus_MPa", self.youngs_modulus_MPa)
        )
        object.__setattr__(self, "density_g_cm3", positive("rod.density_g_cm3", self.density_g_cm3))
        if self.groove is not None:
            if not isinstance(self.groove, Groove):
                raise InputError("rod.groove: expected a Groove or null")
            if self.groove.width_mm >= d:
                raise InputError(
                    f"rod.groove.width_mm: must be < rod.diameter_mm = {d:g}, got {self.groove.width_mm:g}"
                )
            if self.groove.depth_mm >= d / 2:
                raise InputError(
                    f"rod.groove.depth_mm: must be < rod radius {d / 2:g}, got {self.groove.depth_mm:g}"
                )

    @property
    def area_mm2(self) -> float:
        """Cross-section area, mm^2."""
        a = math.pi * self.diameter_mm**2 / 4.0
        if self.groove is not None:
            a -= self.groove.width_mm * self.groove.depth_mm
        return a

    @property
    def second_moment_mm4(self) -> float:
        """Second moment of area about the centroidal axis normal to the bending plane, mm^4.

        With a groove, the removed rectangle (approximated as lying inside the circle's edge at
        y in [r - depth, r]) shifts the centroid; the parallel-axis theorem gives I.
        """
        r = self.diameter_mm / 2.0
        i_circle = math.pi * r**4 / 4.0
        if self.groove is None:
            return i_circle
        w, t = self.groove.width_mm, self.groove.depth_mm
        a_c, a_g = math.pi * r**2, w * t
        y_g = r - t / 2.0
        y_bar = -a_g * y_g / (a_c - a_g)
        i_g = w * t**3 / 12.0
        return (i_circle + a_c * y_bar**2) - (i_g + a_g * (y_g - y_bar) ** 2)

    @property
    def bending_stiffness_Nmm2(self) -> float:
        """EI, N mm^2."""
        return self.youngs_modulus_MPa * self.second_moment_mm4

    @property
    def axial_stiffness_N(self) -> float:
        """EA, N."""
        return self.youngs_modulus_MPa * self.area_mm2

    @property
    def weight_per_length_N_mm(self) -> float:
        """Weight per unit length, N/mm (density g/cm^3 = 1e-6 kg/mm^3)."""
        return self.density_g_cm3 * 1e-6 * self.area_mm2 * GRAVITY_M_S2


@dataclass(frozen=True)
class Discs:
    """The rigid discs that guide the tendon (NOTES.md: R = 10 mm, 3 mm thick)."""

    radius_mm: float = 10.0
    """Lateral offset R of the guide holes from the rod's centreline, mm."""
    thickness_mm: float = 3.0
    """Disc thickness along the rod, mm."""
    mass_g: float = 0.3
    """Mass of one disc, g."""
    rigid: bool = False
    """Whether each disc holds the rod rigid over its thickness (guide holes at the disc faces);
    False (the paper's model) treats a disc as having no extent along the rod."""

    def __post_init__(self) -> None:
        object.__setattr__(self, "radius_mm", positive("discs.radius_mm", self.radius_mm))
        object.__setattr__(self, "thickness_mm", positive("discs.thickness_mm", self.thickness_mm))
        object.__setattr__(self, "mass_g", non_negative("discs.mass_g", self.mass_g))
        if not isinstance(self.rigid, bool):
            raise InputError(f"discs.rigid: expected true or false, got {self.rigid!r}")

    @property
    def weight_N(self) -> float:
        """Weight of one disc, N."""
        return self.mass_g * 1e-3 * GRAVITY_M_S2


@dataclass(frozen=True)
class Pose:
    """One target shape of a multi-shape design and the winding (one per motor) that reaches it."""

    target: str
    """Target spec, as on the command line (``inchworm:b=0.606``)."""
    winding_mm: float = 0.0
    """Winding w for this pose, mm (with several motors: the first motor's, from ``windings_mm``)."""
    windings_mm: tuple[float, ...] = ()
    """One winding per motor, mm. With one motor (length 0 or 1) ``winding_mm`` is the key and this
    is ``(winding_mm,)``; with several, this is the key and ``winding_mm`` its first entry."""

    def __post_init__(self) -> None:
        if not isinstance(self.target, str) or not self.target:
            raise InputError("poses[].target: expected a non-empty target spec string")
        ws = check_windings(self.windings_mm, len(tuple(self.windings_mm)), "poses[].windings_mm")
        w = number("poses[].winding_mm", ws[0] if len(ws) > 1 else self.winding_mm)
        object.__setattr__(self, "winding_mm", w)
        object.__setattr__(self, "windings_mm", ws if len(ws) > 1 else (w,))


@dataclass(frozen=True)
class Design:
    """A buildable robot: segment lengths between discs, crossing segments and winding.

    N segments give N + 1 discs, the first at the base (s = 0) and the last at the tip (s = L).
    """

    segments_mm: tuple[float, ...]
    """Segment lengths d_1..d_N, mm; the rod length L is their sum."""
    crossings: tuple[int, ...] = ()
    """1-based indices j of the segments in which the tendon crosses the centreline."""
    winding_mm: float = 0.0
    """Winding w: tendon length wound in from the straight state, mm (w < 0 winds the antagonist)."""
    rod: Rod = field(default_factory=Rod)
    """The rod."""
    discs: Discs = field(default_factory=Discs)
    """The discs."""
    poses: tuple[Pose, ...] = ()
    """For a multi-shape design: one (target, winding) per pose; empty otherwise."""
    tendon: Tendon = field(default_factory=Tendon)
    """The tendon (its friction)."""
    build: BuildFit = field(default_factory=BuildFit)
    """Fits and clearances of the printed parts (the design file's optional ``build`` section)."""
    tendons: tuple[TendonRoute, ...] = ()
    """Several tendons (at most 4), each with its own route and motor; empty: the legacy tendon from
    ``crossings``, ``tendon`` and ``winding_mm`` (with its antagonist, ``config.antagonist``)."""
    windings_mm: tuple[float, ...] = ()
    """One winding per motor, mm. With one motor ``winding_mm`` is the key and this is
    ``(winding_mm,)``; with several this is the key (empty: all 0) and ``winding_mm`` its first entry."""

    def __post_init__(self) -> None:
        segs = self.segments_mm
        if isinstance(segs, (str, bytes)) or not hasattr(segs, "__iter__"):
            raise InputError("segments_mm: expected a list of segment lengths in mm")
        segs = tuple(segs)
        if not 1 <= len(segs) <= MAX_SEGMENTS:
            raise InputError(f"segments_mm: expected 1 to {MAX_SEGMENTS} segments, got {len(segs)}")
        segs = tuple(positive(f"segments_mm[{i}]", v) for i, v in enumerate(segs))
        for i, v in enumerate(segs):
            if v < MIN_SEGMENT_MM:
                raise InputError(f"segments_mm[{i}]: must be >= {MIN_SEGMENT_MM:g} mm, got {v:g}")
        object.__setattr__(self, "segments_mm", segs)
        n = len(segs)
        cross = self.crossings
        if isinstance(cross, (str, bytes)) or not hasattr(cross, "__iter__"):
            raise InputError("crossings: expected a list of 1-based segment indices")
        checked = []
        for j in cross:
            if isinstance(j, bool) or not isinstance(j, Integral):
                raise InputError(f"crossings: expected integers in 1..{n}, got {j!r}")
            if not 1 <= int(j) <= n:
                raise InputError(f"crossings: index {j} outside 1..{n}")
            checked.append(int(j))
        if len(set(checked)) != len(checked):
            raise InputError(f"crossings: duplicate index in {checked}")
        object.__setattr__(self, "crossings", tuple(sorted(checked)))
        self._check_routes(n)
        if not isinstance(self.rod, Rod):
            raise InputError("rod: expected a Rod")
        if not isinstance(self.discs, Discs):
            raise InputError("discs: expected a Discs")
        if not isinstance(self.tendon, Tendon):
            raise InputError("tendon: expected a Tendon")
        if not isinstance(self.build, BuildFit):
            raise InputError("build: expected a BuildFit")
        check_fit(self.build, self.rod.diameter_mm, self.rod.groove.depth_mm if self.rod.groove else 0.0)
        if self.discs.radius_mm <= self.rod.diameter_mm / 2:
            raise InputError(
                f"discs.radius_mm: must be > rod radius {self.rod.diameter_mm / 2:g}, got {self.discs.radius_mm:g}"
            )
        k = self.n_motors
        if k == 1:
            if len(tuple(self.windings_mm)) > 1:
                raise InputError(f"windings_mm: this design has 1 motor, got {len(tuple(self.windings_mm))} windings")
            ws = (number("winding_mm", self.winding_mm),)
        else:
            ws = check_windings(self.windings_mm or (0.0,) * k, k)
        object.__setattr__(self, "winding_mm", ws[0])
        object.__setattr__(self, "windings_mm", ws)
        self.check_windings(ws, "winding_mm" if k == 1 else "windings_mm")
        poses = tuple(self.poses)
        for i, p in enumerate(poses):
            if not isinstance(p, Pose):
                raise InputError("poses: expected a list of {target, winding_mm} objects")
            if len(p.windings_mm) != k:
                raise InputError(f"poses[{i}].windings_mm: expected {k} windings (one per motor), got {len(p.windings_mm)}")
            self.check_windings(p.windings_mm, f"poses[{i}].winding_mm" if k == 1 else f"poses[{i}].windings_mm")
        object.__setattr__(self, "poses", poses)

    def _check_routes(self, n: int) -> None:
        if not isinstance(self.tendon, Tendon) or not isinstance(self.discs, Discs) or not isinstance(self.rod, Rod):
            return  # reported below with the field's name
        if self.tendons and self.crossings:
            raise InputError("crossings: with tendons given, each tendon lists its own (tendons[i].crossings)")
        r, mu = self.discs.radius_mm, self.tendon.friction_coefficient
        tendons, routes = check_routes(self.tendons, n, r, self.rod.diameter_mm / 2, mu)
        object.__setattr__(self, "tendons", tendons)
        object.__setattr__(self, "_routes", routes or (TendonRoute(r, self.crossings, n, mu, 0),))

    # -- derived quantities ------------------------------------------------------------------
    @property
    def n_segments(self) -> int:
        """N, the number of segments (N + 1 discs)."""
        return len(self.segments_mm)

    @property
    def length_mm(self) -> float:
        """Rod length L = sum of d_n, mm."""
        return float(sum(self.segments_mm))

    @property
    def disc_positions_mm(self) -> NDArray[np.float64]:
        """Arc length of each disc from the base, shape (N + 1,), mm."""
        return np.concatenate([[0.0], np.cumsum(self.segments_mm)])

    @property
    def crossing_positions_mm(self) -> NDArray[np.float64]:
        """Arc length of each crossing midpoint (the hole through the rod), shape (len(crossings),)."""
        s = self.disc_positions_mm
        return np.array([0.5 * (s[j - 1] + s[j]) for j in self.crossings], dtype=float)

    @property
    def routes(self) -> tuple[TendonRoute, ...]:
        """The effective tendon routes, defaults filled in (the legacy tendon: one route at +R, end N, motor 0)."""
        return self._routes  # type: ignore[attr-defined, no-any-return]

    @property
    def n_motors(self) -> int:
        """K, the number of motors (1 for the legacy tendon)."""
        return 1 + max((t.motor for t in self.tendons), default=0)

    @property
    def n_tendon_pieces(self) -> int:
        """Number of straight pieces of the (first) tendon between guide points, base to tip: N + crossings.

        A crossing splits its segment into two pieces (guide hole -> hole through the rod ->
        guide hole).
        """
        r = self.routes[0]
        return int(r.end_disc) + len(r.crossings)  # type: ignore[arg-type]

    @property
    def tendon_length_mm(self) -> float:
        """l0: the tendon path from base guide to tip anchor on the straight rod, mm."""
        return tendon_path_straight_mm(self.segments_mm, self.crossings, self.discs.radius_mm)

    def tendon_sides(self) -> NDArray[np.float64]:
        """Side (+1 = +y, -1 = -y) on which the main tendon meets each disc, shape (N + 1,).

        The antagonistic tendon is the mirror image: its sides are the negatives of these.
        """
        return tendon_sides(self.n_segments, self.crossings)

    # -- variants --------------------------------------------------------------------------
    def check_winding(self, winding_mm: float, field_name: str = "winding_mm") -> None:
        """Raise InputError unless |w| is below the tendon path length l0."""
        l0 = self.tendon_length_mm
        if not abs(winding_mm) < l0:
            raise InputError(
                f"{field_name}: |w| must be < the tendon path length l0 = {l0:.3f} mm, got {winding_mm:g}"
            )

    def check_windings(self, windings_mm: tuple[float, ...], field_name: str = "windings_mm") -> None:
        """Raise InputError unless each motor's |w_k| is below the path length l0 of each of its tendons."""
        if not self.tendons:
            return self.check_winding(windings_mm[0], field_name)
        for route in self.routes:
            w, l0 = windings_mm[route.motor], route_length_mm(self.segments_mm, route)
            if not abs(w) < l0:
                raise InputError(f"{field_name}[{route.motor}]: |w| must be < its tendons' path length l0 = {l0:.3f} mm, got {w:g}")
        return None

    def with_winding(self, winding_mm: float) -> Design:
        """The same robot at another winding (one motor; several: `with_windings`)."""
        if self.n_motors > 1:
            raise InputError(f"winding_mm: this design has {self.n_motors} motors; give windings_mm")
        return replace(self, winding_mm=winding_mm)

    def with_windings(self, windings_mm: tuple[float, ...]) -> Design:
        """The same robot at other windings, one per motor, mm (any number of motors)."""
        ws = tuple(windings_mm)
        return replace(self, winding_mm=ws[0] if len(ws) == 1 else self.winding_mm, windings_mm=ws)

    def at_pose(self, pose: int) -> Design:
        """The same robot at the winding of pose ``pose`` (1-based, as ``--pose K``)."""
        if not self.poses:
            raise InputError("--pose: this design has no poses")
        if not 1 <= pose <= len(self.poses):
            raise InputError(f"--pose: must be in 1..{len(self.poses)}, got {pose}")
        return self.with_windings(self.poses[pose - 1].windings_mm)

    def mirrored(self) -> Design:
        """The mirror image about the x axis: the winding reversed (several tendons: the offsets)."""
        if not self.tendons:
            return replace(self, winding_mm=-self.winding_mm, poses=())
        routes = tuple(replace(t, offset_mm=-r.offset_mm) for t, r in zip(self.tendons, self.routes))
        return replace(self, tendons=routes, poses=())
