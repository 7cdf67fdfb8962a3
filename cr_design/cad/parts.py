"""The printable parts of a design as build123d solids: rod, discs, tip fixture, base fixture, pulley.

Frames (mm). The *clamp frame* of NOTES.md: x = s along the straight rod (s = 0 at the base disc's
mid-plane), y in the bending plane (the main tendon on +y at the base), z normal to it. Each part
is made in its *print frame*, lying on the bed (z >= 0) as it should be printed, and carries the
placements that put its copies into the clamp frame (`Part.placements`).

- Rod: x from -clamp to L (its STL keeps x = s), axis at y = 0, z = r, lying on the bed with the
  axial groove (the design's ``rod.groove``, if any) up. A circumferential groove of width t +
  ``hole_clearance`` and depth ``disc_groove_depth`` is centred at every disc's s (the tip's runs
  off the end); inside it the axial groove keeps its depth below the groove bottom. A crossing hole
  of ``tendon_hole`` diameter runs through the rod across the bending plane (vertical as printed) at
  the midpoint of each crossing segment.
- Disc: t thick, flat on the bed, centred on the origin; the centre hole fits the groove bottom
  (``rod_fit``) so that the disc's rim sits in its groove (it snaps over the TPU rod); a key of the
  axial groove's width keys into it (grooved rods only); guide holes at y = +-R for the tendon and
  its antagonist. With one tendon and its antagonist every disc has the same two holes, so there is
  one distinct disc, printed N + 1 times. With several tendons (``design.tendons``) a disc has one
  guide hole per tendon that reaches it, at that tendon's side and offset there (`guide_holes`);
  discs with the same holes are one part (``disc``, ``disc_b``, ...), each printed as often as needed.
- Tip fixture: a plug that fills the tip disc's hole beyond the rod's end and a flange against the
  disc's far face, with an anchor hole behind each guide hole and a counterbore for the knot.
- Base fixture: a block whose front face touches the base disc (at s = -t/2); a keyed bore holds the
  rod's clamp length with an M3 set screw; the tendons run in two channels at y = +-R to a chamber
  in which the pulley turns on the shaft of a Pololu micro metal gearmotor, held in a pocket below
  by an M3 set screw in the pocket's side.
- Pulley: two grooves for the two tendons, split by a partition so that they do not tangle (main
  tendon in the upper groove); the winding radius at the tendon's centre is the calibration's
  pulley radius, so the build sheet's turns and counts hold; a D bore for the motor shaft.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from cr_design.cad.holes import crossing_positions_mm, crossing_segments, guide_holes, tip_anchors
from cr_design.design import Design
from cr_design.errors import InputError

#: Pololu micro metal gearmotor (datasheet): gearbox cross-section (along x, along y), gearbox and
#: motor length, output shaft length; room below the motor for the encoder board and wires, mm.
GEARBOX_MM = (12.0, 10.0)
GEARBOX_LENGTH_MM = 9.0
MOTOR_LENGTH_MM = 15.0
SHAFT_LENGTH_MM = 9.0
ENCODER_ROOM_MM = 6.0
#: Pulley layers along its axis, bottom to top: flange, groove, partition, groove, flange, mm.
PULLEY_LAYERS_MM = (1.0, 2.0, 1.0, 2.0, 1.0)
#: Flange radius beyond the winding radius, mm.
FLANGE_MM = 1.5
#: Wall around the guide holes of a disc and of the tip fixture; tip fixture flange thickness, mm.
WALL_MM = 2.0
TIP_FLANGE_MM = 2.5
#: Straight run of the tendons from the base fixture's channels to the pulley's axis, mm.
PULLEY_RUN_MM = 20.0
#: M3 screws: tap hole (printed, self-tapping) and clearance hole, mm.
M3_TAP_MM, M3_CLEAR_MM = 2.5, 3.4

ROD_MATERIAL = "TPU 95A"
DISC_MATERIAL = "Onyx (nylon with chopped carbon fibre, as in the paper); PETG or PLA on an ordinary printer"
FIXTURE_MATERIAL = "PLA or PETG"


@dataclass(frozen=True, eq=False)
class Part:
    """One distinct printed part: its solid in the print frame and where its copies go."""

    name: str
    """File stem (``rod``, ``disc``, ``tip_fixture``, ``base_fixture``, ``pulley``)."""
    solid: Any
    """The build123d solid in its print orientation, mm."""
    material: str
    """What to print it in."""
    orientation: str
    """How it lies on the bed."""
    placements: tuple[Any, ...]
    """One build123d ``Location`` per copy: print frame -> clamp frame."""
    detail_x_mm: float | None = None
    """For a long part: x (print frame) around which its picture shows a close-up."""

    @property
    def quantity(self) -> int:
        """Copies to print."""
        return len(self.placements)


def _box(x0: float, x1: float, y0: float, y1: float, z0: float, z1: float):
    from build123d import Box, Pos

    return Pos((x0 + x1) / 2, (y0 + y1) / 2, (z0 + z1) / 2) * Box(x1 - x0, y1 - y0, z1 - z0)


def _cyl(radius: float, axis: str, a0: float, a1: float, u: float = 0.0, v: float = 0.0):
    """A cylinder along ``axis`` from a0 to a1; (u, v) is its axis' position in the other two coordinates
    (in the order y, z for x; x, z for y; x, y for z)."""
    from build123d import Cylinder, Pos

    mid, h = (a0 + a1) / 2, a1 - a0
    if axis == "x":
        return Pos(mid, u, v) * Cylinder(radius, h, rotation=(0, 90, 0))
    if axis == "y":
        return Pos(u, mid, v) * Cylinder(radius, h, rotation=(90, 0, 0))
    return Pos(u, v, mid) * Cylinder(radius, h)


def _outer_mm(design: Design) -> float:
    """Radius of the discs and the tip fixture: the farthest guide hole plus its wall, mm."""
    far = max(abs(y) for holes in guide_holes(design) for y in holes)
    return far + design.build.tendon_hole_mm / 2 + WALL_MM


def check_buildable(design: Design) -> None:
    """Raise InputError (naming the segment) if two discs' grooves, or a groove and a crossing hole, would meet."""
    fit, t = design.build, design.discs.thickness_mm
    w = t + fit.hole_clearance_mm
    crossings = crossing_segments(design)
    for i, d in enumerate(design.segments_mm):
        crossing = i + 1 in crossings
        # 1 mm of rod between two grooves; 0.3 mm either side of a crossing hole (the grids' 5 mm segments build)
        need = max(w + 1.0, w + fit.tendon_hole_mm + 0.6) if crossing else w + 1.0
        if d < need:
            raise InputError(f"segments_mm[{i}]: printed discs of {t:g} mm need segments >= {need:g} mm "
                             f"(grooves of {w:g} mm{' and a crossing hole' if crossing else ''}), got {d:g}")


def rod_solid(design: Design, clamp_mm: float):
    """The rod in the clamp frame (axis along x, axial groove on +y)."""
    fit, rod = design.build, design.rod
    r, L, c = rod.diameter_mm / 2, design.length_mm, fit.disc_groove_depth_mm
    w = design.discs.thickness_mm + fit.hole_clearance_mm
    solid = _cyl(r, "x", -clamp_mm, L)
    for s in design.disc_positions_mm:
        a, b = float(s) - w / 2, float(s) + w / 2
        solid -= _cyl(r + 1.0, "x", a, b) - _cyl(r - c, "x", a, b)
    if rod.groove is not None:
        gw, gd = rod.groove.width_mm, rod.groove.depth_mm
        solid -= _box(-clamp_mm - 1.0, L + 1.0, r - gd, r + 1.0, -gw / 2, gw / 2)
        for s in design.disc_positions_mm:
            solid -= _box(float(s) - w / 2, float(s) + w / 2, r - c - gd, r, -gw / 2, gw / 2)
    for s in crossing_positions_mm(design):
        solid -= _cyl(fit.tendon_hole_mm / 2, "y", -r - 1.0, r + 1.0, float(s), 0.0)
    return solid


def disc_solid(design: Design, holes: tuple[float, ...] | None = None):
    """One disc in its print frame: flat, centred on the origin, z in [0, t], guide holes at y =
    ``holes`` (signed offsets, mm; default: disc 0's of `guide_holes`, +-R for one tendon)."""
    fit, rod = design.build, design.rod
    r, c, t = rod.diameter_mm / 2, fit.disc_groove_depth_mm, design.discs.thickness_mm
    holes = guide_holes(design)[0] if holes is None else holes
    hole_r = r - c + fit.rod_fit_mm / 2
    outer = _outer_mm(design)
    solid = _cyl(outer, "z", 0.0, t) - _cyl(hole_r, "z", -1.0, t + 1.0)
    if rod.groove is not None:
        kw = rod.groove.width_mm - fit.hole_clearance_mm
        solid += _box(-kw / 2, kw / 2, r - c - rod.groove.depth_mm + fit.hole_clearance_mm / 2, hole_r + 0.3, 0.0, t)
    for y in holes:
        solid -= _cyl(fit.tendon_hole_mm / 2, "z", -1.0, t + 1.0, 0.0, y)
    return solid


def tip_fixture_solid(design: Design):
    """The tip fixture in its print frame: flange on the bed, plug up."""
    fit, rod = design.build, design.rod
    r, c, t = rod.diameter_mm / 2, fit.disc_groove_depth_mm, design.discs.thickness_mm
    outer = _outer_mm(design)
    plug_top = TIP_FLANGE_MM + t / 2 - fit.hole_clearance_mm
    solid = _cyl(outer, "z", 0.0, TIP_FLANGE_MM) + _cyl(r - c, "z", TIP_FLANGE_MM - 0.1, plug_top)
    if rod.groove is not None:
        gw = rod.groove.width_mm
        solid -= _box(-gw / 2, gw / 2, r - c - rod.groove.depth_mm, r + 1.0, TIP_FLANGE_MM, plug_top + 1.0)
    knot = max(2.5, 2.5 * fit.tendon_hole_mm)
    for y in tip_anchors(design):
        solid -= _cyl(fit.tendon_hole_mm / 2, "z", -1.0, TIP_FLANGE_MM + 1.0, 0.0, y)
        solid -= _cyl(knot / 2, "z", -1.0, 1.0, 0.0, y)
    return solid


def pulley_height_mm() -> float:
    """The pulley's height along its axis, mm."""
    return sum(PULLEY_LAYERS_MM)


def pulley_solid(design: Design, pulley_radius_mm: float):
    """The pulley in its print frame: axis along z, bottom flange on the bed."""
    fit = design.build
    shaft, flat = fit.motor_shaft_diameter_mm, fit.motor_shaft_flat_mm
    bore_r = (shaft + fit.shaft_fit_mm) / 2
    core = pulley_radius_mm - fit.tendon_diameter_mm / 2
    if core < bore_r + fit.tendon_hole_mm + 1.0:
        raise InputError(f"--calibration: a pulley radius of {pulley_radius_mm:g} mm leaves no room around the "
                         f"{shaft:g} mm shaft; the printed pulley needs >= {bore_r + fit.tendon_hole_mm + 1.0 + fit.tendon_diameter_mm / 2:g} mm")
    z, solid = 0.0, None
    grooves = []
    for k, h in enumerate(PULLEY_LAYERS_MM):
        radius = core if k % 2 else pulley_radius_mm + FLANGE_MM
        layer = _cyl(radius, "z", z, z + h)
        solid = layer if solid is None else solid + layer
        if k % 2:
            grooves.append(z + h / 2)
        z += h
    bore = _cyl(bore_r, "z", -1.0, z + 1.0)
    if flat > 0:
        bore -= _box(shaft / 2 - flat + fit.shaft_fit_mm / 2, bore_r + 1.0, -bore_r - 1.0, bore_r + 1.0, -2.0, z + 2.0)
    solid -= bore
    x_tie = (bore_r + core) / 2
    for side, zg in zip((1.0, -1.0), grooves):  # a tie hole across the core in each groove
        solid -= _cyl(fit.tendon_hole_mm / 2, "y", -core - 1.0, core + 1.0, side * x_tie, zg)
    return solid


@dataclass(frozen=True)
class BaseLayout:
    """Where the base fixture puts the pulley, in the clamp frame, mm."""

    pulley_x_mm: float
    """x of the pulley's (and the motor shaft's) axis; y = 0."""
    pulley_z0_mm: float
    """z of the pulley's bottom face."""
    channel_end_x_mm: float
    """x where the tendon channels end (the back of the clamp block)."""
    bottom_z_mm: float
    """z of the fixture's bottom face (the bed when printed)."""


def base_layout(design: Design, clamp_mm: float) -> BaseLayout:
    """The base fixture's key positions (see `base_fixture_solid`)."""
    t = design.discs.thickness_mm
    x_back = -t / 2 - (max(clamp_mm - t / 2, 2.0) + 0.5 + 3.0)
    hp = pulley_height_mm()
    z_gearbox = -hp / 2 - 0.3 - 1.5
    return BaseLayout(x_back - PULLEY_RUN_MM, -hp / 2, x_back,
                      z_gearbox - GEARBOX_LENGTH_MM - MOTOR_LENGTH_MM - ENCODER_ROOM_MM)


def base_fixture_solid(design: Design, clamp_mm: float, pulley_radius_mm: float):
    """The base fixture in the clamp frame (front face at x = -t/2, motor shaft along +z)."""
    fit, rod = design.build, design.rod
    r, d, t = rod.diameter_mm / 2, rod.diameter_mm, design.discs.thickness_mm
    hc, dh = fit.hole_clearance_mm, fit.tendon_hole_mm
    lay = base_layout(design, clamp_mm)
    x_f, x_p, x_cb = -t / 2, lay.pulley_x_mm, lay.channel_end_x_mm
    bore_depth = x_f - x_cb - 3.0
    r_f = pulley_radius_mm + FLANGE_MM
    x_min = x_p - r_f - 5.0
    R = max(abs(y) for y in guide_holes(design)[0])
    wy = max(R + dh / 2 + 2.5, r_f + 3.5, GEARBOX_MM[1] / 2 + hc / 2 + 2.0)
    z_top, z_bot = r + 3.0, lay.bottom_z_mm
    z_plate = lay.pulley_z0_mm - 0.3
    z_gear = z_plate - 1.5
    if SHAFT_LENGTH_MM < z_plate + 0.3 + pulley_height_mm() - z_gear:
        raise AssertionError("the pulley does not fit on the motor shaft")  # a constant is wrong, not an input
    solid = _box(x_min, x_f, -wy, wy, z_bot, z_top) + _box(x_min, x_f, -wy - 9.0, wy + 9.0, z_bot, z_bot + 3.0)
    for x in (x_min + 5.0, x_f - 5.0):
        for side in (1.0, -1.0):
            solid -= _cyl(M3_CLEAR_MM / 2, "z", z_bot - 1.0, z_bot + 4.0, x, side * (wy + 4.5))
    bore = _cyl((d + hc) / 2, "x", x_f - bore_depth, x_f + 1.0)
    if rod.groove is not None:
        kw = rod.groove.width_mm - hc
        bore -= _box(x_f - bore_depth - 1.0, x_f + 2.0, r - rod.groove.depth_mm + hc / 2, r + 1.0, -kw / 2, kw / 2)
    solid -= bore
    solid -= _cyl(M3_TAP_MM / 2, "z", 0.0, z_top + 1.0, x_f - bore_depth / 2, 0.0)
    for y in guide_holes(design)[0]:  # a channel behind each of the base disc's guide holes
        solid -= _cyl(dh / 2, "x", x_cb - 1.0, x_f + 1.0, y, 0.0)
    solid -= _box(x_p - r_f - 2.0, x_cb, -(wy - 2.5), wy - 2.5, z_plate, z_top + 1.0)
    gx, gy = GEARBOX_MM[0] / 2 + hc / 2, GEARBOX_MM[1] / 2 + hc / 2
    solid -= _box(x_p - gx, x_p + gx, -gy, gy, z_bot - 1.0, z_gear)
    solid -= _cyl((fit.motor_shaft_diameter_mm + 1.0) / 2, "z", z_gear - 1.0, z_plate + 1.0, x_p, 0.0)
    solid -= _box(x_min - 1.0, x_p, -2.5, 2.5, z_bot - 1.0, z_bot + ENCODER_ROOM_MM)
    z_screw = z_gear - GEARBOX_LENGTH_MM - MOTOR_LENGTH_MM / 2  # an M3 set screw on the motor's can holds it up
    solid -= _cyl(M3_TAP_MM / 2, "y", gy - 0.5, wy + 1.0, x_p, z_screw)
    return solid


def make_parts(design: Design, clamp_mm: float = 15.0, pulley_radius_mm: float = 5.0,
               on_part: Callable[[Part, float], None] | None = None) -> tuple[Part, ...]:
    """Every distinct printed part of ``design``, in its print orientation.

    Args:
        design: the design (its ``build`` section gives the fits).
        clamp_mm: rod length held in the base fixture, behind s = 0, mm.
        pulley_radius_mm: winding radius of the pulley at the tendon's centre (the calibration's), mm.
        on_part: called with each part and the seconds it took, as it is made (progress).

    Raises:
        InputError: a segment too short for its printed discs, a pulley too small for the shaft.
    """
    from build123d import Location, Pos, Rot

    check_buildable(design)
    r, t, L = design.rod.diameter_mm / 2, design.discs.thickness_mm, design.length_mm
    lay = base_layout(design, clamp_mm)
    makers = [
        ("rod", lambda: Pos(0, 0, r) * Rot(90, 0, 0) * rod_solid(design, clamp_mm), ROD_MATERIAL,
         "lying along x" + (", axial groove up" if design.rod.groove else "") + ", crossing holes vertical; no supports",
         lambda: (Rot(-90, 0, 0) * Pos(0, 0, -r),)),
        *_disc_makers(design),
        ("tip_fixture", lambda: tip_fixture_solid(design), FIXTURE_MATERIAL,
         "flange on the bed, plug up; no supports",
         lambda: (Pos(L + t / 2 + TIP_FLANGE_MM, 0, 0) * Rot(0, -90, 0),)),
        ("base_fixture", lambda: Pos(0, 0, -lay.bottom_z_mm) * base_fixture_solid(design, clamp_mm, pulley_radius_mm),
         FIXTURE_MATERIAL, "on its foot, motor pocket open to the bed; bore and channels bridge; no supports",
         lambda: (Pos(0, 0, lay.bottom_z_mm),)),
        ("pulley", lambda: pulley_solid(design, pulley_radius_mm), FIXTURE_MATERIAL,
         "axis vertical, a flange on the bed; no supports",
         lambda: (Pos(lay.pulley_x_mm, 0, lay.pulley_z0_mm),)),
    ]
    crossings = crossing_positions_mm(design)
    detail = crossings[0] if crossings else float(design.disc_positions_mm[1])
    parts = []
    for name, make, material, orientation, places in makers:
        t0 = time.perf_counter()
        solid = make()
        if not solid.is_valid:
            raise AssertionError(f"the {name} is not a valid solid")  # a geometry bug, not an input
        part = Part(name, solid, material, orientation, tuple(Location(p) for p in places()),
                    detail if name == "rod" else None)
        parts.append(part)
        if on_part is not None:
            on_part(part, time.perf_counter() - t0)
    return tuple(parts)


def _disc_makers(design: Design) -> list:
    """One maker per distinct set of guide holes: ``disc`` (then ``disc_b``, ``disc_c``, ...) and its discs' placements."""
    from build123d import Pos, Rot

    t, s = design.discs.thickness_mm, design.disc_positions_mm
    sets: dict[tuple[float, ...], list[int]] = {}
    for k, holes in enumerate(guide_holes(design)):
        sets.setdefault(holes, []).append(k)
    out = []
    for i, (holes, discs) in enumerate(sets.items()):
        name = "disc" if i == 0 else f"disc_{chr(ord('a') + i)}"
        out.append((name, lambda h=holes: disc_solid(design, h), DISC_MATERIAL, "flat, a face on the bed; no supports",
                    lambda ks=tuple(discs): tuple(Pos(float(s[k]) - t / 2, 0, 0) * Rot(0, 90, 0) for k in ks)))
    return out


def tendon_paths(design: Design, clamp_mm: float = 15.0, pulley_radius_mm: float = 5.0) -> tuple:
    """The two tendons on the straight robot, pulley to tip anchor: ((n, 3) main, (n, 3) antagonist), mm
    (several tendons: one (n_t, 3) path per route, pulley to its end disc).

    The main tendon runs in the pulley's upper groove, the antagonist in the lower one; both pass
    the crossing holes on the centreline (NOTES.md, penetration model).
    """
    import numpy as np

    lay = base_layout(design, clamp_mm)
    t, R, L = design.discs.thickness_mm, design.discs.radius_mm, design.length_mm
    s, sides = design.disc_positions_mm, design.tendon_sides()
    grooves = np.cumsum(PULLEY_LAYERS_MM) - np.array(PULLEY_LAYERS_MM) / 2
    if design.tendons:  # several tendons: one path per route, to its end disc (the tip: the fixture)
        from cr_design.tendons import route_sides

        paths = []
        for route in design.routes:
            rs, y = route_sides(route), route.radius_mm
            pts = [(lay.pulley_x_mm, float(rs[0]) * pulley_radius_mm, lay.pulley_z0_mm + grooves[3]),
                   (lay.channel_end_x_mm, float(rs[0]) * y, 0.0)]
            for n in range(len(rs)):
                if n in route.crossings:
                    pts.append((0.5 * (s[n - 1] + s[n]), 0.0, 0.0))
                pts.append((float(s[n]), float(rs[n]) * y, 0.0))
            pts.append(((L + t / 2 + TIP_FLANGE_MM) if route.end_disc == design.n_segments else float(s[-1 + len(rs)]) + t / 2,
                        float(rs[-1]) * y, 0.0))
            paths.append(np.array(pts, dtype=float))
        return tuple(paths)
    out = []
    for sign, z_groove in ((1.0, grooves[3]), (-1.0, grooves[1])):
        pts = [(lay.pulley_x_mm, sign * pulley_radius_mm, lay.pulley_z0_mm + z_groove),
               (lay.channel_end_x_mm, sign * R * sides[0], 0.0)]
        for n in range(design.n_segments + 1):
            if n in design.crossings:
                pts.append((0.5 * (s[n - 1] + s[n]), 0.0, 0.0))
            pts.append((float(s[n]), sign * R * sides[n], 0.0))
        pts.append((L + t / 2 + TIP_FLANGE_MM, sign * R * sides[-1], 0.0))
        out.append(np.array(pts, dtype=float))
    return tuple(out)
