"""The robot as an Exudyn multibody system: ANCF cable rod, disc guide points, tendons as ropes.

Exudyn works here in mm, N and s, so masses are in tonnes (1 g = 1e-6 t, density 1 g/cm^3 =
1e-9 t/mm^3) and accelerations in mm/s^2 (g = 9810 mm/s^2).

- Rod: ``ObjectANCFCable2D`` elements (cubic Hermite, nodes ``NodePoint2DSlope1`` with
  coordinates x, y, x', y') with EI, EA and mass per length. Clamp: x, y and y' of the first node
  are fixed (x' stays free, so the base may strain axially).
- Nodes: every segment is cut into equal elements and every disc and every crossing midpoint is a
  node (see `make_mesh`).
- Discs: rigid and perpendicular to the rod; a guide hole is a ``MarkerBodyRigid`` on the cable at
  the disc's node with lateral local position +-R (the cable maps local y along the unit normal).
- Tendons: ``ObjectConnectorReevingSystemSprings`` through the base guide (on ground), every disc's
  guide hole and, in a crossing segment, the centreline at the midpoint (lateral position 0), with
  zero sheave radii (straight chords, no friction, one force). Its stiffness parameter is EA of the
  rope, so a spring of stiffness k over reference length L0 is EA = k L0.
- Gravity: ``LoadMassProportional`` on every element and a ``LoadForceVector`` of each disc's
  weight at its node.

`solve_cantilever` is the same rod alone, with an end moment and/or an end force, for the
closed-form tests.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from cr_design.design import GRAVITY_M_S2, Design
from cr_design.errors import InputError
from cr_design.models.discretization import stations

#: Density g/cm^3 -> t/mm^3.
DENSITY_G_CM3_TO_T_MM3 = 1e-9
#: Mass g -> t.
MASS_G_TO_T = 1e-6
#: Gravity in mm/s^2.
GRAVITY_MM_S2 = GRAVITY_M_S2 * 1e3


@dataclass(frozen=True, eq=False)
class Mesh:
    """Node layout of the ANCF rod: E elements, E + 1 nodes."""

    s_mm: NDArray[np.float64]
    """Undeformed arc length of the nodes, shape (E + 1,), mm."""
    disc_nodes: tuple[int, ...]
    """Node index of each disc, length N + 1."""
    crossing_nodes: tuple[int, ...]
    """Node index of each crossing midpoint, one per crossing."""
    rigid_elements: tuple[int, ...] = ()
    """Elements held straight and unbent (inside rigid discs; see ``exudyn_rigid``)."""

    @property
    def n_elements(self) -> int:
        """E."""
        return len(self.s_mm) - 1


def make_mesh(design: Design, element_length_mm: float = 5.0, elements_per_segment: int | None = None) -> Mesh:
    """Equal elements per segment (the models' mesher, [`cr_design.models.discretization`][cr_design.models.discretization]):
    ceil(d_n / h) of them (at least 2), an even number in a crossing segment so that its midpoint
    is a node; ``elements_per_segment`` fixes the count instead (rounded up to even in crossing
    segments). With rigid discs, the free part of each segment is meshed so, with nodes at every
    disc face and centre ([`cr_design.models.exudyn.rigid`][cr_design.models.exudyn.rigid])."""
    if elements_per_segment is None:
        if not (math.isfinite(element_length_mm) and element_length_mm > 0):
            raise InputError(f"element_length_mm: must be a finite number > 0, got {element_length_mm!r}")
    elif elements_per_segment < 1:
        raise InputError(f"elements_per_segment: must be >= 1, got {elements_per_segment!r}")
    st = stations(design, element_length_mm, minimum=2, fixed=elements_per_segment)
    return Mesh(st.s_mm, tuple(int(i) for i in st.disc_index), tuple(int(i) for i in st.crossing_index),
                tuple(int(i) for i in st.rigid_intervals))


def hermite_points(s_nodes: NDArray[np.float64], q: NDArray[np.float64], per_element: int) -> tuple[NDArray, NDArray]:
    """Sample the cubic Hermite centreline of the cable.

    Args:
        s_nodes: node arc lengths, shape (E + 1,), mm.
        q: absolute node coordinates [x, y, x', y'], shape (E + 1, 4).
        per_element: samples per element (>= 1; 1 gives the nodes only).

    Returns:
        s, shape (E * per_element + 1,), mm, and the points, shape (E * per_element + 1, 2), mm.
    """
    h = np.diff(s_nodes)[:, None]
    xi = np.arange(per_element) / per_element
    n1 = 1 - 3 * xi**2 + 2 * xi**3
    n2 = xi - 2 * xi**2 + xi**3
    n3 = 3 * xi**2 - 2 * xi**3
    n4 = -(xi**2) + xi**3
    r0, d0, r1, d1 = q[:-1, None, :2], q[:-1, None, 2:], q[1:, None, :2], q[1:, None, 2:]
    pts = (n1[None, :, None] * r0 + (h * n2)[:, :, None] * d0 + n3[None, :, None] * r1
           + (h * n4)[:, :, None] * d1).reshape(-1, 2)
    s = (s_nodes[:-1, None] + h * xi[None, :]).ravel()
    return np.append(s, s_nodes[-1]), np.vstack([pts, q[-1, :2]])


def lateral_points(q: NDArray[np.float64], nodes: NDArray[np.int64] | list[int], offsets: NDArray[np.float64]) -> NDArray[np.float64]:
    """Points at lateral offsets along the unit normal at nodes, shape (len(nodes), 2), mm."""
    q = q[np.asarray(nodes, dtype=int)]
    t = q[:, 2:] / np.linalg.norm(q[:, 2:], axis=1, keepdims=True)
    normal = np.column_stack([-t[:, 1], t[:, 0]])
    return q[:, :2] + np.asarray(offsets, dtype=float)[:, None] * normal


@dataclass(frozen=True)
class Route:
    """Where one tendon runs: the base guide, then (node, lateral offset) pairs to the tip anchor."""

    base_xy_mm: tuple[float, float]
    """The base guide hole (fixed to ground), mm."""
    nodes: tuple[int, ...]
    """Rod node of every further guide point, base side first."""
    offsets_mm: tuple[float, ...]
    """Lateral offset of each of those guide points along the rod's normal (0: through the centreline), mm."""
    in_hole: tuple[bool, ...] = ()
    """Per straight run (base to tip): True for a run inside a rigid disc's guide hole (no tendon
    piece of its own); empty: every run is a piece."""

    def path(self, q: NDArray[np.float64]) -> NDArray[np.float64]:
        """Vertices of the tendon for absolute node coordinates q (E + 1, 4), shape (P, 2), mm."""
        pts = lateral_points(q, list(self.nodes), np.array(self.offsets_mm))
        return np.vstack([np.array(self.base_xy_mm)[None, :], pts])

    def length(self, q: NDArray[np.float64]) -> float:
        """Length of the straight chords between the vertices, mm."""
        return float(np.sum(np.linalg.norm(np.diff(self.path(q), axis=0), axis=1)))


def routes(design: Design, mesh: Mesh) -> tuple[Route, Route]:
    """The main tendon's route and the antagonist's (mirrored) route."""
    sides = design.tendon_sides()
    r = design.discs.radius_mm
    nodes: list[int] = []
    offsets: list[float] = []
    crossing = dict(zip(design.crossings, mesh.crossing_nodes))
    for n in range(1, design.n_segments + 1):
        if n in crossing:
            nodes.append(crossing[n])
            offsets.append(0.0)
        nodes.append(mesh.disc_nodes[n])
        offsets.append(float(sides[n] * r))
    main = Route((0.0, float(sides[0] * r)), tuple(nodes), tuple(offsets))
    anta = Route((0.0, float(-sides[0] * r)), tuple(nodes), tuple(-o for o in offsets))
    return main, anta


class RobotSystem:
    """One design assembled as an Exudyn system (built once per solve; cheap: a few ms)."""

    def __init__(self, design: Design, mesh: Mesh, *, axial_stiffness_N: float, rope_stiffness_N: tuple[float, ...],
                 ropes: tuple[bool, ...], gravity_mm_s2: tuple[float, float] | None,
                 reduced_integration: int = 0, route_pair: tuple[Route, ...] | None = None) -> None:
        """Build the system.

        Args:
            design: the robot (segments, crossings, rod, discs).
            mesh: node layout (`make_mesh`).
            axial_stiffness_N: EA of the rod, N.
            rope_stiffness_N: EA of the main and the antagonistic rope (several tendons: of each), N.
            ropes: which ropes to add (main, antagonist; several tendons: each route's).
            gravity_mm_s2: gravity vector (gx, gy) in mm/s^2, or None.
            reduced_integration: ``useReducedOrderIntegration`` of the cable elements.
            route_pair: the tendons' routes (default `routes`; several tendons: one per route).
        """
        import exudyn as exu
        from exudyn.itemInterface import (CoordinateConstraint, LoadForceVector, LoadMassProportional,
                                          MarkerBodyMass, MarkerBodyRigid, MarkerNodeCoordinate,
                                          MarkerNodePosition, NodePoint2DSlope1, NodePointGround,
                                          ObjectANCFCable2D, ObjectConnectorReevingSystemSprings, ObjectGround)

        self.exu = exu
        self.design = design
        self.mesh = mesh
        self.sc = exu.SystemContainer()
        mbs = self.mbs = self.sc.AddSystem()
        rod = design.rod
        s = mesh.s_mm
        ground = mbs.AddObject(ObjectGround())
        self.nodes = [mbs.AddNode(NodePoint2DSlope1(referenceCoordinates=[float(si), 0.0, 1.0, 0.0])) for si in s]
        mpl = rod.density_g_cm3 * DENSITY_G_CM3_TO_T_MM3 * rod.area_mm2
        self.elements = [
            mbs.AddObject(ObjectANCFCable2D(
                nodeNumbers=[self.nodes[i], self.nodes[i + 1]], length=float(s[i + 1] - s[i]), massPerLength=mpl,
                bendingStiffness=rod.bending_stiffness_Nmm2, axialStiffness=axial_stiffness_N,
                useReducedOrderIntegration=reduced_integration,
                visualization={"show": False, "drawHeight": 0.0, "color": [-1.0, -1.0, -1.0, -1.0]}))
            for i in range(mesh.n_elements)
        ]
        g_node = mbs.AddNode(NodePointGround())
        g_marker = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=g_node, coordinate=0))
        for c in (0, 1, 3):  # clamp: position and direction of the first node
            m = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=self.nodes[0], coordinate=c))
            mbs.AddObject(CoordinateConstraint(markerNumbers=[g_marker, m]))

        self.gravity_loads: list[tuple[int, float]] = []  # (load index, weight scale)
        if gravity_mm_s2 is not None:
            gx, gy = gravity_mm_s2
            for e in self.elements:
                m = mbs.AddMarker(MarkerBodyMass(bodyNumber=e))
                self.gravity_loads.append((mbs.AddLoad(LoadMassProportional(markerNumber=m, loadVector=[gx, gy, 0.0])), 1.0))
            disc_mass_t = design.discs.mass_g * MASS_G_TO_T
            for n in mesh.disc_nodes[1:]:  # the base disc sits on the clamp
                m = mbs.AddMarker(MarkerNodePosition(nodeNumber=self.nodes[n]))
                load = mbs.AddLoad(LoadForceVector(markerNumber=m, loadVector=[gx * disc_mass_t, gy * disc_mass_t, 0.0]))
                self.gravity_loads.append((load, disc_mass_t))
        self.gravity_mm_s2 = gravity_mm_s2

        self.routes = route_pair or routes(design, mesh)
        self.ropes: list[int | None] = []
        self.rope_markers: list[list[int]] = []  # the guide markers of each rope, base to tip
        self.reference_lengths: list[float | None] = [None] * len(self.routes)
        for k, route in enumerate(self.routes):
            if not ropes[k]:
                self.ropes.append(None)
                self.rope_markers.append([])
                continue
            markers = [mbs.AddMarker(MarkerBodyRigid(bodyNumber=ground, localPosition=[*route.base_xy_mm, 0.0]))]
            for node, off in zip(route.nodes, route.offsets_mm):
                if node < mesh.n_elements:
                    body, x = self.elements[node], 0.0
                else:  # the tip node: the end of the last element
                    body, x = self.elements[-1], float(s[-1] - s[-2])
                markers.append(mbs.AddMarker(MarkerBodyRigid(bodyNumber=body, localPosition=[x, off, 0.0])))
            self.rope_markers.append(markers)
            self.ropes.append(mbs.AddObject(ObjectConnectorReevingSystemSprings(
                markerNumbers=markers, stiffnessPerLength=rope_stiffness_N[k], referenceLength=1.0,
                regularizationForce=-1.0, sheavesAxes=exu.Vector3DList([[0.0, 0.0, 1.0]] * len(markers)),
                sheavesRadii=[0.0] * len(markers), visualization={"show": False, "ropeRadius": 0.1,
                                                                  "color": [-1.0, -1.0, -1.0, -1.0]})))
        mbs.Assemble()
        self.index = np.array([mbs.GetNodeODE2Index(n) for n in self.nodes], dtype=int)
        self.reference = np.column_stack([s, np.zeros_like(s), np.ones_like(s), np.zeros_like(s)])

    # -- state ---------------------------------------------------------------------------------
    def coordinates(self, initial: bool = False) -> NDArray[np.float64]:
        """Absolute node coordinates [x, y, x', y'] (current or initial), shape (E + 1, 4)."""
        cfg = self.exu.ConfigurationType.Initial if initial else self.exu.ConfigurationType.Current
        u = np.asarray(self.mbs.systemData.GetODE2Coordinates(configuration=cfg))
        return self.reference + u[self.index[:, None] + np.arange(4)[None, :]]

    def set_initial(self, q: NDArray[np.float64]) -> None:
        """Set the initial (start) configuration from absolute node coordinates, shape (E + 1, 4)."""
        u = np.zeros(self.mbs.systemData.ODE2Size())
        u[self.index[:, None] + np.arange(4)[None, :]] = q - self.reference
        cfg = self.exu.ConfigurationType.Initial
        self.mbs.systemData.SetODE2Coordinates(coordinates=u.tolist(), configuration=cfg)

    def accept(self) -> None:
        """Make the current (solved) configuration the start of the next solve."""
        state = self.mbs.systemData.GetSystemState()
        self.mbs.systemData.SetSystemState(systemStateList=state, configuration=self.exu.ConfigurationType.Initial)

    def restore(self) -> None:
        """Make the initial (last accepted) configuration the current one again (after a failed solve)."""
        state = self.mbs.systemData.GetSystemState(configuration=self.exu.ConfigurationType.Initial)
        self.mbs.systemData.SetSystemState(systemStateList=state, configuration=self.exu.ConfigurationType.Current)

    # -- parameters ----------------------------------------------------------------------------
    def set_rope(self, k: int, reference_length_mm: float | None) -> None:
        """Set rope k's reference length, or deactivate it with None."""
        obj = self.ropes[k]
        if obj is None:
            return
        self.reference_lengths[k] = reference_length_mm
        if reference_length_mm is None:
            self.mbs.SetObjectParameter(obj, "activeConnector", False)
        else:
            self.mbs.SetObjectParameter(obj, "activeConnector", True)
            self.mbs.SetObjectParameter(obj, "referenceLength", float(reference_length_mm))

    def rope_active(self, k: int) -> bool:
        """Whether rope k exists and is active."""
        obj = self.ropes[k]
        return obj is not None and bool(self.mbs.GetObjectParameter(obj, "activeConnector"))

    def rope_force(self, k: int) -> float:
        """Force in rope k from Exudyn (0 if inactive or absent), N."""
        if not self.rope_active(k):
            return 0.0
        return float(self.mbs.GetObjectOutput(self.ropes[k], self.exu.OutputVariableType.ForceLocal))

    def set_gravity_scale(self, factor: float) -> None:
        """Scale all gravity loads (the load-step parameter for gravity)."""
        if self.gravity_mm_s2 is None:
            return
        gx, gy = self.gravity_mm_s2
        for load, scale in self.gravity_loads:
            self.mbs.SetLoadParameter(load, "loadVector", [factor * gx * scale, factor * gy * scale, 0.0])

    # -- solve ---------------------------------------------------------------------------------
    def solve_static(self, settings) -> tuple[bool, int, str]:
        """One static Newton solve from the initial configuration.

        Returns:
            (converged, Newton iterations, message); never raises on solver failure.
        """
        solver = self.exu.MainSolverStatic()
        try:
            ok = bool(solver.SolveSystem(self.mbs, settings))
            msg = "ok" if ok else "Newton did not converge"
        except Exception as exc:  # Exudyn raises on singular Jacobians and the like
            ok, msg = False, f"Exudyn: {type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''}"
        return ok, int(solver.it.newtonStepsCount), msg


def static_settings(relative_tolerance: float = 1e-10, absolute_tolerance: float = 1e-10, max_iterations: int = 25,
                    jacobian_epsilon: float = 1e-9):
    """Exudyn static-solver settings: one Newton solve per call, silent, no files.

    The rope's Jacobian is a finite difference with step ``jacobian_epsilon`` times the coordinate;
    Exudyn's default 1e-7 is too coarse for the stiff rope (Newton then converges linearly).
    """
    import exudyn as exu

    ss = exu.SimulationSettings()
    st = ss.staticSolver
    st.verboseMode = 0
    st.numberOfLoadSteps = 1
    st.adaptiveStep = False
    st.useLoadFactor = False
    st.newton.relativeTolerance = relative_tolerance
    st.newton.absoluteTolerance = absolute_tolerance
    st.newton.maxIterations = max_iterations
    st.newton.numericalDifferentiation.relativeEpsilon = jacobian_epsilon
    ss.solution.file.write = False
    ss.linearSolver.solverType = exu.LinearSolverType.EigenSparse
    return ss


def solve_cantilever(length_mm: float, bending_stiffness_Nmm2: float, axial_stiffness_N: float, n_elements: int,
                     tip_moment_Nmm: float = 0.0, tip_force_N: tuple[float, float] = (0.0, 0.0),
                     load_steps: int = 10, per_element: int = 1) -> tuple[NDArray, NDArray, bool]:
    """A straight ANCF cantilever along +x, clamped at the origin, loaded at the free end.

    The moment and force are applied in ``load_steps`` equal steps (Exudyn's load factor).

    Returns:
        s, shape (S,), mm; centreline points, shape (S, 2), mm; converged.
    """
    import exudyn as exu
    from exudyn.itemInterface import (CoordinateConstraint, LoadForceVector, LoadTorqueVector, MarkerBodyRigid,
                                      MarkerNodeCoordinate, NodePoint2DSlope1, NodePointGround, ObjectANCFCable2D)

    sc = exu.SystemContainer()
    mbs = sc.AddSystem()
    s = np.linspace(0.0, length_mm, n_elements + 1)
    nodes = [mbs.AddNode(NodePoint2DSlope1(referenceCoordinates=[float(x), 0.0, 1.0, 0.0])) for x in s]
    h = float(s[1] - s[0])
    elems = [mbs.AddObject(ObjectANCFCable2D(nodeNumbers=[nodes[i], nodes[i + 1]], length=h, massPerLength=1e-9,
                                             bendingStiffness=bending_stiffness_Nmm2, axialStiffness=axial_stiffness_N))
             for i in range(n_elements)]
    g = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=mbs.AddNode(NodePointGround()), coordinate=0))
    for c in (0, 1, 3):
        mbs.AddObject(CoordinateConstraint(markerNumbers=[g, mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=nodes[0], coordinate=c))]))
    tip = mbs.AddMarker(MarkerBodyRigid(bodyNumber=elems[-1], localPosition=[h, 0.0, 0.0]))
    if tip_moment_Nmm:
        mbs.AddLoad(LoadTorqueVector(markerNumber=tip, loadVector=[0.0, 0.0, float(tip_moment_Nmm)]))
    if any(tip_force_N):
        mbs.AddLoad(LoadForceVector(markerNumber=tip, loadVector=[float(tip_force_N[0]), float(tip_force_N[1]), 0.0]))
    mbs.Assemble()
    ss = static_settings()
    ss.staticSolver.numberOfLoadSteps = load_steps
    ss.staticSolver.useLoadFactor = True
    ss.staticSolver.adaptiveStep = True
    solver = exu.MainSolverStatic()
    try:
        ok = bool(solver.SolveSystem(mbs, ss))
    except Exception:
        ok = False
    u = np.asarray(mbs.systemData.GetODE2Coordinates())
    idx = np.array([mbs.GetNodeODE2Index(n) for n in nodes])
    q = np.column_stack([s, np.zeros_like(s), np.ones_like(s), np.zeros_like(s)]) + u[idx[:, None] + np.arange(4)[None, :]]
    ss_, pts = hermite_points(s, q, per_element)
    return ss_, pts, ok
