"""The high-fidelity model: the robot as an Exudyn ANCF multibody system, solved statically.

Physics (the system is built in `cr_design.models.exudyn.build`): ANCF cable elements with
the rod's EI, EA and mass, clamped at the base; rigid discs perpendicular to the rod with guide
holes at +-R; each tendon a frictionless rope (one force) through its guide holes and, in a
crossing segment, through the centreline at the midpoint; gravity on the rod and the discs.

The winding w is imposed through the ropes' reference lengths: the main tendon's path is
l0 - w, the antagonist's l0 + w. ``tendon="inextensible"`` uses a stiff rope (EA =
``rope_stiffness_N``) and then corrects its reference length so that the stretched path equals
l0 - w exactly; ``tendon="spring"`` is the paper's spring, EA = k (l0 - w). A rope can only pull:
an active-set loop drops a rope in compression and picks up a slack one that would be stretched.

Solution: Newton (Exudyn's static solver) with adaptive load steps over a homotopy of the rope
lengths and gravity (`cr_design.models.exudyn.ramp`). ``start="reduced"`` (the default):
warm start from the reduced model's shape (or a given one; a few Newton steps), falling back to
the ramp from the straight rod; ``start="straight"``: the ramp from the straight rod, and nothing
at all from the reduced model (no warm start, no frictionless start of a friction solve). Every
result is checked: Newton converged, each taut tendon's path (from the node coordinates,
independent of Exudyn's rope) matches its length, and no tendon pushes. A failed check gives a
Shape with ``converged=False`` and a message that begins with its kind (``solver failure``,
``slack tendon``: `cr_design.models.reduced.outcome`) and names the check;
[`ExudynModel.solve`][cr_design.models.exudyn.model.ExudynModel.solve] never raises. How far the equilibrium lies from another model's shape
is no check here: given one (``initial``), the distance and both potential energies go into
``Shape.info``; [`cr_design.verify.verify`][cr_design.verify.verify] judges them.
"""

from __future__ import annotations

import time
from dataclasses import fields, replace

import numpy as np
from numpy.typing import NDArray

from cr_design.design import Design, Tendon, check_direction
from cr_design.errors import InputError
from cr_design.models.exudyn import several
from cr_design.models.exudyn.build import Mesh, RobotSystem, hermite_points, make_mesh, static_settings
from cr_design.models.exudyn.config import ExudynConfig
from cr_design.models.exudyn.friction import PieceForces, friction_pieces, friction_reference
from cr_design.models.exudyn.ramp import Homotopy, correct_lengths, ramp, tension_only, warm_coordinates
from cr_design.models.exudyn.rigid import check_rigid, hold_rigid, layout
from cr_design.failures import failure_message
from cr_design.shape import ModelCapabilities, Shape
from cr_design.shape_measures import centreline_distance, potential_energy_Nmm

__all__ = ["ExudynConfig", "ExudynModel", "warm_coordinates"]

#: Keyword arguments of the reduced model that mean the same here (or nothing) and are accepted.
_ALIASES = {"resolution_mm": "element_length_mm"}
_IGNORED = ("solver",)


class ExudynModel:
    """The Exudyn ANCF model behind the `cr_design.models.Model` protocol (``name = "exudyn"``)."""

    name = "exudyn"
    #: Friction on the slip branch of each solve's direction (no sweep: no sticking after a
    #: reversal), gravity, rigid discs.
    capabilities = ModelCapabilities(friction=True, hysteresis=False, gravity=True, rigid_discs=True, sweep=False)

    def __init__(self, config: ExudynConfig | None = None, **kwargs: object) -> None:
        """Store the settings: an [`ExudynConfig`][cr_design.models.exudyn.model.ExudynConfig] or its fields as keyword arguments.

        ``resolution_mm`` (the reduced model's option) sets ``element_length_mm``; ``solver`` is
        accepted and ignored; any other unknown name raises InputError.
        """
        known = {f.name for f in fields(ExudynConfig)}
        mapped: dict[str, object] = {}
        for key, value in kwargs.items():
            if key in _IGNORED:
                continue
            key = _ALIASES.get(key, key)
            if key not in known:
                raise InputError(f"exudyn model: unknown option {key!r}; allowed: {', '.join(sorted(known))}")
            mapped[key] = value
        if config is not None and mapped:
            config = replace(config, **mapped)
        self.config = config or ExudynConfig(**mapped)

    # -- the reduced shape ---------------------------------------------------------------------
    def reduced_shape(self, design: Design, direction: str = "wind") -> Shape | None:
        """The reduced model's shape with the same physics options (None if it is unavailable).

        With friction: the reduced model's slip equilibrium in ``direction`` where it has one,
        else its frictionless shape (only a warm start then; see [`friction_reference`][cr_design.models.exudyn.friction.friction_reference]).
        """
        from cr_design.models.reduced.config import ReducedConfig
        from cr_design.models.reduced import ReducedModel

        c = self.config
        opts: dict[str, object] = dict(gravity=c.gravity, gravity_direction_deg=c.gravity_direction_deg, axial=c.axial,
                                       antagonist=c.antagonist, tendon=c.tendon,
                                       tendon_stiffness_N_mm=c.tendon_stiffness_N_mm)
        if c.reduced_resolution_mm is not None:
            opts["resolution_mm"] = c.reduced_resolution_mm
        model = ReducedModel(ReducedConfig(**opts))
        return friction_reference(model, design, direction) if design.tendon.friction_coefficient > 0 else model.solve(design)

    # -- solve ---------------------------------------------------------------------------------
    def solve(self, design: Design, initial: Shape | None = None, *, direction: str = "wind") -> Shape:
        """Static equilibrium of ``design`` at ``design.winding_mm``.

        Args:
            design: the robot and its winding.
            initial: a shape of the same design (normally the reduced model's). With
                ``start="reduced"`` the warm start (None: the reduced shape is computed here; with
                friction a shape with friction, its ``segment_tensions_N`` set, is compared, a
                frictionless one is only a warm start). With ``start="straight"`` it is not used to
                solve, only compared with. The comparison goes into ``info``
                (``distance_to_reference_percent``, ``energy_Nmm``, ``reference_energy_Nmm``);
                it never fails the solve.
            direction: ``"wind"`` or ``"release"``: which way the tendon slides through its guides
                (matters only with ``design.tendon.friction_coefficient`` > 0).

        Returns:
            A Shape with ``model="exudyn"``; ``converged=False`` and a message (beginning with its
            kind) when Newton failed or a check failed. Never raises on solver failure.
        """
        check_direction(direction)
        if design.discs.rigid and design.tendons:
            raise InputError("discs.rigid: several tendons are modelled with thin discs (discs.rigid = false)")
        if design.discs.rigid:
            check_rigid(design)
        t_start = time.perf_counter()
        info: dict[str, object] = {}
        warm = self.config.start == "reduced"
        if initial is None and warm:
            t0 = time.perf_counter()
            try:
                initial = self.reduced_shape(design, direction)
            except Exception as exc:  # the reduced model should not raise, but a check must not crash
                initial, info["reference_error"] = None, f"{type(exc).__name__}: {exc}"
            info["reference_ms"] = 1e3 * (time.perf_counter() - t0)
        reference = initial if initial is not None and initial.converged else None
        start = reference if warm else None
        if design.tendons:  # several tendons: one rope each (cr_design.models.exudyn.several)
            return _compared(several.solve(design, self.config, start, direction, t_start, info), reference, self.config)
        if start is not None and start.segment_tensions_N is not None:
            start = self._frictionless_start(design, info) or start
        try:
            return self._solve(design, reference, info, t_start, direction, start)
        except Exception as exc:  # pragma: no cover - a bug, reported rather than raised
            return _straight_failure(design, f"solver failure: exudyn model error: {type(exc).__name__}: {exc}", info,
                                     t_start)

    def _frictionless_start(self, design: Design, info: dict) -> Shape | None:
        """The reduced model's frictionless shape: the start of the frictionless stage of a friction
        solve (a friction shape is a poor start for the frictionless rope); ``start="reduced"`` only."""
        t0 = time.perf_counter()
        try:
            shape = self.reduced_shape(replace(design, tendon=Tendon()))
        except Exception:  # the warm start is an optimization only
            return None
        info["frictionless_start_ms"] = 1e3 * (time.perf_counter() - t0)
        return shape if shape is not None and shape.converged else None

    def _solve(self, design: Design, reference: Shape | None, info: dict, t_start: float,
               direction: str = "wind", start_shape: Shape | None = None) -> Shape:
        c = self.config
        t0 = time.perf_counter()
        w = design.winding_mm
        mesh, pair, l0 = layout(design, c.element_length_mm, c.elements_per_segment)
        avail = (l0 - w, l0 + w)
        rod_ea = design.rod.axial_stiffness_N * (1.0 if c.axial else 1e3)
        if c.tendon == "spring":
            rope_ea = (c.tendon_stiffness_N_mm * avail[0], c.tendon_stiffness_N_mm * avail[1])
        else:
            rope_ea = (c.rope_stiffness_N, c.rope_stiffness_N)
        system = RobotSystem(design, mesh, axial_stiffness_N=rod_ea, rope_stiffness_N=rope_ea,
                             ropes=(True, c.antagonist), gravity_mm_s2=c.gravity_mm_s2,
                             reduced_integration=c.reduced_integration, route_pair=pair)
        if design.discs.rigid:
            hold_rigid(system, mesh)
        mu, driven = design.tendon.friction_coefficient, (0 if w >= 0 else 1)  # friction acts on the wound tendon
        forces = PieceForces(system, driven, mesh) if mu > 0 and system.ropes[driven] is not None else None
        settings = static_settings(c.tol, c.abs_tol, c.max_iter, c.jacobian_epsilon)
        info.update(elements=mesh.n_elements, build_ms=1e3 * (time.perf_counter() - t0))
        t_solve = time.perf_counter()
        state = Homotopy(system, settings, c)
        ok, msg, active = ramp(design, system, state, start_shape, avail, rope_ea, c, info)
        swaps = 0
        if ok:
            ok, msg, swaps = tension_only(design, system, state, active, avail, c)
        if ok and c.tendon == "inextensible":
            ok, msg = correct_lengths(design, system, state, settings, active, avail, rope_ea)
        if ok and forces is not None and active[driven]:
            ok, msg = forces.solve(settings, state, design, direction, avail[driven], rope_ea[driven], c, info)
        exudyn_ms = 1e3 * (time.perf_counter() - t_solve)
        info.update(exudyn_ms=exudyn_ms, load_steps=state.steps, active_set_changes=swaps)
        if not ok:
            system.restore()  # report the last accepted state, not the failed iterate
        q = system.coordinates()
        segs, reference = friction_pieces(design, system, forces, driven, reference, info)
        shape = _shape(design, system, mesh, q, ok, failure_message(msg) if not ok else "ok", active, state.iterations,
                       info, t_start, c, segs)
        if not ok:
            return shape
        return _compared(_checked(shape, system, q, avail, active, rope_ea, c), reference, c)


def _shape(design: Design, system: RobotSystem, mesh: Mesh, q: NDArray[np.float64], ok: bool, msg: str,
           active: list[bool], iterations: int, info: dict, t_start: float, c: ExudynConfig,
           segment_tensions: NDArray[np.float64] | None = None) -> Shape:
    s, pts = hermite_points(mesh.s_mm, q, c.output_per_element)
    angles = np.unwrap(np.arctan2(q[:, 3], q[:, 2]))
    discs = list(mesh.disc_nodes)
    main, anta = system.routes
    tension = system.rope_force(0) if active[0] and ok else 0.0  # a failed state's rope force means nothing
    anta_t = system.rope_force(1) if active[1] and ok else 0.0
    return Shape(model="exudyn", design=design, converged=ok, message=msg, s_mm=s, x_mm=pts[:, 0], y_mm=pts[:, 1],
                 disc_xy_mm=q[discs, :2], disc_angle_rad=angles[discs], tendon_xy_mm=main.path(q),
                 tension_N=float(tension), antagonist_tension_N=float(anta_t),
                 antagonist_xy_mm=anta.path(q) if c.antagonist else None, iterations=int(iterations),
                 solve_ms=1e3 * (time.perf_counter() - t_start), info=dict(info), segment_tensions_N=segment_tensions)


def _failed(shape: Shape, message: str, **extra: object) -> Shape:
    return replace(shape, converged=False, message=failure_message(message), info={**shape.info, **extra})


def _checked(shape: Shape, system: RobotSystem, q: NDArray[np.float64], avail: tuple[float, float],
             active: list[bool], rope_ea: tuple[float, float], c: ExudynConfig) -> Shape:
    """Apply the checks of the module docstring to a converged shape."""
    names = ("tendon", "antagonist")
    lengths = [system.routes[k].length(q) for k in (0, 1)]
    found: dict[str, object] = {}
    for k in (0, 1):
        if system.ropes[k] is None:
            continue
        force = system.rope_force(k) if active[k] else 0.0
        found[f"{names[k]}_path_mm"] = lengths[k]
        shape = replace(shape, info={**shape.info, **found})
        if active[k]:
            expected = avail[k] if c.tendon == "inextensible" else avail[k] * (1.0 + force / rope_ea[k])
            if abs(lengths[k] - expected) > c.length_tolerance_mm:
                return _failed(shape, f"tendon length off: {names[k]} path {lengths[k]:.4f} mm, expected "
                                      f"{expected:.4f} mm", check="length")
            if force < -1e-9:
                return _failed(shape, f"negative tension: {names[k]} {force:.4g} N", check="tension")
        elif lengths[k] > avail[k] + c.length_tolerance_mm:
            return _failed(shape, f"tendon length off: slack {names[k]} path {lengths[k]:.4f} mm exceeds its "
                                  f"length {avail[k]:.4f} mm", check="length")
    return shape


def _compared(shape: Shape, reference: Shape | None, c: ExudynConfig) -> Shape:
    """Note in ``info`` how far ``shape`` lies from ``reference`` (% of L) and both potential
    energies (N mm); a record for the verdict of [`cr_design.verify.verify`][cr_design.verify.verify], never a failure."""
    if reference is None:
        return replace(shape, info={"reference": "none", **shape.info})
    _, dist = centreline_distance(shape, reference)
    g = c.gravity_direction_deg if c.gravity else None
    return replace(shape, info={**shape.info, "distance_to_reference_percent": 100.0 * float(dist.max()) / shape.length_mm,
                                "energy_Nmm": potential_energy_Nmm(shape, g),
                                "reference_energy_Nmm": potential_energy_Nmm(reference, g)})


def _straight_failure(design: Design, message: str, info: dict, t_start: float) -> Shape:
    """A failed Shape on the straight rod (when not even the system could be built)."""
    mesh = make_mesh(design)
    s = mesh.s_mm
    sides = design.tendon_sides() * design.discs.radius_mm
    disc_s = design.disc_positions_mm
    return Shape(model="exudyn", design=design, converged=False, message=message, s_mm=s, x_mm=s,
                 y_mm=np.zeros_like(s), disc_xy_mm=np.column_stack([disc_s, np.zeros_like(disc_s)]),
                 disc_angle_rad=np.zeros_like(disc_s), tendon_xy_mm=np.column_stack([disc_s, sides]),
                 tension_N=0.0, solve_ms=1e3 * (time.perf_counter() - t_start), info=dict(info))
