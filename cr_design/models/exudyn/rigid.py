"""Rigid discs in the Exudyn model (``design.discs.rigid``; NOTES.md, "Friction and rigid discs").

Each disc holds the rod rigid over its thickness t: disc n spans [s_n - t/2, s_n + t/2] of the
rod (clipped to [0, L]: the base disc [0, t/2], the tip disc [L - t/2, L]). Each element of a
span is held straight by linear constraints on its two nodes' coordinates
(``ObjectConnectorCoordinateVector``: equal slopes r'_1 = r'_0 and r_1 = r_0 + h r'_0, so the
cubic is a straight line; a stiff section instead leaves Newton's residual at round-off above its
tolerance), and its guide hole runs straight through it, so the tendon
meets the rod at the disc's two faces (offset +-R along the normal there):

- the first piece starts at the base disc's tip-side face (t/2, +-R), which the clamp holds;
- at every inner disc the tendon enters at the base-side face, runs inside the hole (a run that
  is no tendon piece of its own) and leaves at the tip-side face; friction acts at both faces;
- the tendon is anchored at the tip disc's base-side face.

The crossing hole stays at the segment's midpoint (the middle of its free part). The free part of
a segment, d_n - t, must be longer than zero.
"""

from __future__ import annotations

import numpy as np

from cr_design.design import Design
from cr_design.models.discretization import free_lengths_mm
from cr_design.models.exudyn.build import Mesh, Route, make_mesh


def check_rigid(design: Design) -> None:
    """Raise InputError unless every segment is longer than the disc thickness."""
    free_lengths_mm(design)


def rigid_mesh(design: Design, element_length_mm: float = 5.0, elements_per_segment: int | None = None) -> Mesh:
    """Nodes at every disc face and centre; the elements inside the discs' spans are rigid.

    The free part of segment n (d_n - t long) gets ceil((d_n - t) / h) >= 2 equal elements (even in
    a crossing segment; ``elements_per_segment`` fixes the count instead): the models' mesher,
    [`cr_design.models.discretization`][cr_design.models.discretization].

    Raises:
        InputError: a segment is not longer than the disc thickness.
    """
    check_rigid(design)
    return make_mesh(design, element_length_mm, elements_per_segment)


def hold_rigid(system, mesh: Mesh) -> None:
    """Constrain every rigid element of ``mesh`` in ``system`` (not yet solved) and assemble it again.

    Node coordinates are [x, y, x', y']; for an element of length h from node a to node b the four
    rows are x'_b - x'_a, y'_b - y'_a, x_b - x_a - h x'_a, y_b - y_a - h y'_a (all zero in the
    straight reference too, so displacements obey them as well).
    """
    from exudyn.itemInterface import MarkerNodeCoordinates, ObjectConnectorCoordinateVector

    mbs = system.mbs
    for e in mesh.rigid_elements:
        h = float(mesh.s_mm[e + 1] - mesh.s_mm[e])
        a = mbs.AddMarker(MarkerNodeCoordinates(nodeNumber=system.nodes[e]))
        b = mbs.AddMarker(MarkerNodeCoordinates(nodeNumber=system.nodes[e + 1]))
        xa = np.array([[0, 0, -1, 0], [0, 0, 0, -1], [-1, 0, -h, 0], [0, -1, 0, -h]], dtype=float)
        # Exudyn's equation is X_0 q_0 - X_1 q_1 = 0 (found by test: +X_1 converges on x'_b = -x'_a)
        xb = -np.array([[0, 0, 1, 0], [0, 0, 0, 1], [1, 0, 0, 0], [0, 1, 0, 0]], dtype=float)
        mbs.AddObject(ObjectConnectorCoordinateVector(markerNumbers=[a, b], scalingMarker0=xa, scalingMarker1=xb,
                                                      offset=[0.0] * 4, visualization={"show": False}))
    mbs.Assemble()


def rigid_routes(design: Design, mesh: Mesh) -> tuple[Route, Route]:
    """The main tendon's route through the disc faces and the antagonist's mirror image."""
    sides = design.tendon_sides()
    r = design.discs.radius_mm
    crossing = dict(zip(design.crossings, mesh.crossing_nodes))
    nodes: list[int] = []
    offsets: list[float] = []
    in_hole: list[bool] = []
    for n in range(1, design.n_segments + 1):
        if n in crossing:
            nodes.append(crossing[n])
            offsets.append(0.0)
            in_hole.append(False)
        centre = mesh.disc_nodes[n]
        nodes.append(centre - 1)  # base-side face
        offsets.append(float(sides[n] * r))
        in_hole.append(False)
        if n < design.n_segments:
            nodes.append(centre + 1)  # tip-side face
            offsets.append(float(sides[n] * r))
            in_hole.append(True)
    base = (float(mesh.s_mm[1]), float(sides[0] * r))
    main = Route(base, tuple(nodes), tuple(offsets), tuple(in_hole))
    anta = Route((base[0], -base[1]), tuple(nodes), tuple(-o for o in offsets), tuple(in_hole))
    return main, anta


def straight_path_mm(route: Route, mesh: Mesh) -> float:
    """The route's length on the straight rod (its l0), mm."""
    s = mesh.s_mm
    q = np.column_stack([s, np.zeros_like(s), np.ones_like(s), np.zeros_like(s)])
    return route.length(q)


def layout(design: Design, element_length_mm: float, elements_per_segment: int | None) -> tuple:
    """(mesh, route pair or None for the default routes, l0 in mm) of ``design``: the rigid-disc
    layout of this module, else the thin-disc mesh with ``design.tendon_length_mm``."""
    if not design.discs.rigid:
        return make_mesh(design, element_length_mm, elements_per_segment), None, design.tendon_length_mm
    mesh = rigid_mesh(design, element_length_mm, elements_per_segment)
    pair = rigid_routes(design, mesh)
    return mesh, pair, straight_path_mm(pair[0], mesh)
