"""Where the holes of a design go: the guide holes of each disc, the crossing holes through the rod and
the tip fixture's anchors (pure numbers, mm; the parts (`cr_design.cad.parts`) and the build sheet
(`cr_design.buildsheet`) both read them).

One tendon (no ``tendons`` list): every disc has a hole at +R (the tendon) and -R (its antagonist).
Several tendons: a disc has one hole per tendon that reaches it (its end disc or beyond), at the
side on which that tendon meets it times |offset|; tendons on the same side and offset share the hole.
"""

from __future__ import annotations

from cr_design.design import Design
from cr_design.tendons import route_sides


def guide_holes(design: Design) -> tuple[tuple[float, ...], ...]:
    """The guide holes of each disc 0..N, as signed y offsets, mm (N + 1 tuples, +y first).

    One tendon: +R and -R on every disc (the tendon and its antagonist). Several: one hole per
    tendon that reaches the disc (its end disc or beyond), at its side there times |offset|;
    tendons on the same hole share it.
    """
    R = design.discs.radius_mm
    if not design.tendons:
        return tuple((R, -R) for _ in range(design.n_segments + 1))
    holes: list[set[float]] = [set() for _ in range(design.n_segments + 1)]
    for route in design.routes:
        for k, side in enumerate(route_sides(route)):
            holes[k].add(round(float(side) * route.radius_mm, 9))
    return tuple(tuple(sorted(h, reverse=True)) for h in holes)


def crossing_segments(design: Design) -> tuple[int, ...]:
    """The segments with a crossing hole through the rod (any tendon's crossings), ascending."""
    return tuple(sorted({j for r in design.routes for j in r.crossings}))


def crossing_positions_mm(design: Design) -> list[float]:
    """s of each crossing hole (the midpoints of `crossing_segments`), mm."""
    s = design.disc_positions_mm
    return [0.5 * float(s[j - 1] + s[j]) for j in crossing_segments(design)]


def tip_anchors(design: Design) -> tuple[float, ...]:
    """Signed y of the tip fixture's anchor holes: the tip disc's holes of the tendons that end there, mm
    (a tendon that ends at an inner disc is knotted behind that disc's guide hole)."""
    if not design.tendons:
        return guide_holes(design)[-1]
    n = design.n_segments
    ys = {round(float(route_sides(r)[-1]) * r.radius_mm, 9) for r in design.routes if r.end_disc == n}
    return tuple(sorted(ys, reverse=True))
