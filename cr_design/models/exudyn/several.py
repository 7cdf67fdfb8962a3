"""Several tendons (``Design.tendons``) in the Exudyn model: one stiff rope per tendon, its own friction.

Each route of ``design.routes`` is its own ``ObjectConnectorReevingSystemSprings`` through its guide
holes (signed offset, to its end disc) and its crossing points (`several_routes`), on the mesh of
the design with every tendon's crossings as nodes. The ropes' lengths go from l0_t to l0_t - w_motor(t)
by the load steps of `cr_design.models.exudyn.ramp` (from the reduced model's shape in one step with
``start="reduced"``, else, or when that fails, from the straight rod); a rope that pushes is dropped
and a slack one that would be stretched picked up; the stiff ropes' stretch is taken out of their
lengths. With friction, each taut tendon's slip equilibrium (`cr_design.models.exudyn.friction`,
its own mu) is found in turn, repeated until every tendon meets its capstan law on the common
geometry. Nothing is taken from the reduced model but the start shape.
"""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np

from cr_design.design import Design, direction_sign
from cr_design.failures import failure_message
from cr_design.models.exudyn.build import Mesh, RobotSystem, Route, hermite_points, make_mesh, static_settings
from cr_design.models.exudyn.config import ExudynConfig
from cr_design.models.exudyn.friction import PieceForces, capstan_ratios, slip_equilibrium
from cr_design.models.exudyn.ramp import Homotopy, correct_lengths, tension_only, warm_coordinates
from cr_design.shape import Shape
from cr_design.tendons import route_length_mm, route_sides

#: Most rounds of the per-tendon friction fixed points.
FRICTION_ROUNDS = 12
#: Relative mismatch of every piece's tension against its tendon's capstan law at which the rounds stop.
ROUND_TOLERANCE = 1e-8


def several_mesh(design: Design, c: ExudynConfig) -> Mesh:
    """The mesh with a node at every disc and at every tendon's crossing midpoints."""
    union = tuple(sorted({j for r in design.routes for j in r.crossings}))
    grid_design = Design(design.segments_mm, union, 0.0, design.rod, design.discs, tendon=design.tendon)
    return make_mesh(grid_design, c.element_length_mm, c.elements_per_segment)


def several_routes(design: Design, mesh: Mesh) -> tuple[Route, ...]:
    """One Route per tendon: the base hole, then its crossing points and guide holes to its end disc."""
    union = sorted({j for r in design.routes for j in r.crossings})
    crossing = dict(zip(union, mesh.crossing_nodes))
    out = []
    for r in design.routes:
        sides = route_sides(r) * r.radius_mm
        nodes, offsets = [], []
        for n in range(1, int(r.end_disc) + 1):
            if n in r.crossings:
                nodes.append(crossing[n])
                offsets.append(0.0)
            nodes.append(mesh.disc_nodes[n])
            offsets.append(float(sides[n]))
        out.append(Route((0.0, float(sides[0])), tuple(nodes), tuple(offsets)))
    return tuple(out)


def solve(design: Design, c: ExudynConfig, start_shape: Shape | None, direction: str, t_start: float,
          info: dict) -> Shape:
    """The static equilibrium of a several-tendon design at ``design.windings_mm`` (never raises on failure)."""
    mesh = several_mesh(design, c)
    routes = several_routes(design, mesh)
    l0 = [route_length_mm(design.segments_mm, r) for r in design.routes]
    w = [design.windings_mm[r.motor] for r in design.routes]
    avail = tuple(a - b for a, b in zip(l0, w))
    n = len(routes)
    rope_ea = (c.rope_stiffness_N,) * n
    rod_ea = design.rod.axial_stiffness_N * (1.0 if c.axial else 1e3)
    system = RobotSystem(design, mesh, axial_stiffness_N=rod_ea, rope_stiffness_N=rope_ea, ropes=(True,) * n,
                         gravity_mm_s2=c.gravity_mm_s2, reduced_integration=c.reduced_integration, route_pair=routes)
    mus = [float(r.friction_coefficient) for r in design.routes]
    forces = [PieceForces(system, k, mesh) if mus[k] > 0 else None for k in range(n)]
    settings = static_settings(c.tol, c.abs_tol, c.max_iter, c.jacobian_epsilon)
    state = Homotopy(system, settings, c)
    ok, msg, active = False, "", [wi > 0 for wi in w]
    if start_shape is not None and start_shape.converged:
        info["start"] = "reduced"
        q0 = warm_coordinates(mesh.s_mm, start_shape)
        system.set_initial(q0)
        tens = start_shape.tensions_N
        active = [bool(t > 1e-6) for t in tens]
        start = [routes[k].length(q0) for k in range(n)]
        ok, msg = state.run(start, list(avail), 1.0, 1.0, active, 1.0)
        if not ok:
            info["warm_start_failed"] = msg
            system.set_initial(system.reference)
            active = [wi > 0 for wi in w]
    if not ok:
        info["start"] = "straight"
        system.set_gravity_scale(0.0)
        ok, msg = state.run(list(l0), list(avail), 0.0, 1.0, active, c.first_load_step)
    swaps = 0
    if ok:
        ok, msg, swaps = tension_only(design, system, state, active, avail, c)
    if ok:
        ok, msg = correct_lengths(design, system, state, settings, active, avail, rope_ea)
    pieces: list = [None] * n
    if ok and any(f is not None and active[k] for k, f in enumerate(forces)):
        ok, msg, pieces = _friction(system, forces, active, settings, mus, direction, avail, rope_ea, state, info)
    info.update(elements=mesh.n_elements, load_steps=state.steps, active_set_changes=swaps)
    if not ok:
        system.restore()
    q = system.coordinates()
    shape = _shape(design, system, mesh, q, ok, "ok" if ok else failure_message(msg), active, pieces, state, info,
                   t_start, c)
    return _checked(shape, system, q, avail, active, c) if ok else shape


def _friction(system: RobotSystem, forces: list, active: list[bool], settings: object, mus: list[float],
              direction: str, avail: tuple[float, ...], rope_ea: tuple[float, ...], state: Homotopy, info: dict
              ) -> tuple[bool, str, list]:
    """Each taut tendon's slip equilibrium in turn until all meet their capstan laws on one geometry."""
    sign = direction_sign(direction)
    t0 = time.perf_counter()
    err = np.inf
    for rounds in range(1, FRICTION_ROUNDS + 1):
        for k, f in enumerate(forces):
            if f is None or not active[k]:
                continue
            res = slip_equilibrium(system, f, settings, mus[k], sign, avail[k], rope_ea[k])
            state.steps += res.solves
            state.iterations += res.iterations
            if not res.ok:
                return False, res.message, [None] * len(forces)
            f.pieces = res.tensions_N
        q = system.coordinates()
        err = 0.0
        for k, f in enumerate(forces):
            if f is not None and active[k]:
                t = f.tensions()
                err = max(err, float(np.max(np.abs(t - t[0] * capstan_ratios(system.routes[k].path(q), mus[k], sign)))
                                     / max(t[0], 1e-12)))
        if err < ROUND_TOLERANCE:
            break
    info.update(friction_ms=1e3 * (time.perf_counter() - t0), friction_rounds=rounds, friction_ratio_error=err,
                direction=direction)
    if err >= ROUND_TOLERANCE * 100:
        return False, f"not converged: friction rounds left a capstan mismatch of {err:.2g}", [None] * len(forces)
    return True, "ok", [f.tensions() if f is not None and active[k] else None for k, f in enumerate(forces)]


def _shape(design: Design, system: RobotSystem, mesh: Mesh, q: np.ndarray, ok: bool, msg: str, active: list[bool],
           pieces: list, state: Homotopy, info: dict, t_start: float, c: ExudynConfig) -> Shape:
    s, pts = hermite_points(mesh.s_mm, q, c.output_per_element)
    angles = np.unwrap(np.arctan2(q[:, 3], q[:, 2]))
    discs = list(mesh.disc_nodes)
    n = len(system.routes)
    tens = np.array([system.rope_force(k) if ok and active[k] else 0.0 for k in range(n)])
    verts = tuple(system.routes[k].path(q) for k in range(n))
    piece_t = tuple(np.asarray(pieces[k]) if pieces[k] is not None else np.full(len(verts[k]) - 1, tens[k])
                    for k in range(n))
    friction = any(r.friction_coefficient for r in design.routes)
    return Shape(model="exudyn", design=design, converged=ok, message=msg, s_mm=s, x_mm=pts[:, 0], y_mm=pts[:, 1],
                 disc_xy_mm=q[discs, :2], disc_angle_rad=angles[discs], tendon_xy_mm=verts[0],
                 tension_N=float(piece_t[0][0]), iterations=int(state.iterations),
                 solve_ms=1e3 * (time.perf_counter() - t_start), info=dict(info),
                 segment_tensions_N=piece_t[0] if friction else None,
                 tendon_tensions_N=np.array([p[0] for p in piece_t]), tendon_vertices_mm=verts,
                 tendon_piece_tensions_N=piece_t)


def _checked(shape: Shape, system: RobotSystem, q: np.ndarray, avail: tuple[float, ...], active: list[bool],
             c: ExudynConfig) -> Shape:
    """Each taut tendon's path at its length and pulling; each slack one not longer than its length."""
    lengths = [system.routes[k].length(q) for k in range(len(avail))]
    shape = replace(shape, info={**shape.info, "tendons_path_mm": lengths})
    for k, (length, a) in enumerate(zip(lengths, avail)):
        force = system.rope_force(k) if active[k] else 0.0
        bad = ""
        if active[k] and abs(length - a) > c.length_tolerance_mm:
            bad = f"tendon length off: tendon {k} path {length:.4f} mm, expected {a:.4f} mm"
        elif active[k] and force < -1e-9:
            bad = f"negative tension: tendon {k} {force:.4g} N"
        elif not active[k] and length > a + c.length_tolerance_mm:
            bad = f"tendon length off: slack tendon {k} path {length:.4f} mm exceeds its length {a:.4f} mm"
        if bad:
            return replace(shape, converged=False, message=failure_message(bad))
    return shape
