"""The reduced model's NLP structure: its topology and its parameter vector (no CasADi here).

Everything is scaled: lengths by L, energies by EI / L, so that the shape does not depend on E
without gravity and the tension is T = lambda EI / L^2 with lambda the multiplier of the scaled
length constraint.

Decision variables x (scaled): theta_1..theta_K (theta_0 = 0 is the clamp), u_0..u_{K-1} (axial
strain eps_k = alpha u_k, alpha = sqrt(EI / (EA L^2)); only with ``axial``), and with a spring
tendon the elongations delta (main, antagonist) >= 0.

Parameters p (one vector, see `parameter_vector`): the interval lengths, the one-hot
selection of the guide and crossing stations (so that one NLP serves every design with the same
number of stations), R, alpha, the station loads, the tendon's side at the guide stations, with
rigid discs the one-hot selection of the rigid intervals, 1/k, and last the winding's part: the
two target path lengths l0 -/+ w and the active tendon of the Newton system.

Guides: the points where the tendon meets a disc, base to tip. Thin discs (the paper's model):
one per disc, at its station (guide 0 the base hole on the clamp, guide N the tip anchor). Rigid
discs (``rigid``; NOTES.md, "Friction and rigid discs"): the rod is rigid over each disc's span
s_n +- t/2 (one rigid interval on each side of an inner disc's station, one beside the base and
one beside the tip disc: 2 N rigid intervals) and the guide holes sit at the disc faces: guide 0
the base disc's tip-side face (held by the clamp), then the base-side and the tip-side face of
every inner disc, last the tip disc's base-side face (the anchor): 2 N guides. Between the two
faces of a disc the tendon runs inside the hole (a run that is no tendon piece of its own).

    minimize   E_bend + E_axial - sum_k f_k . p_k (+ k/2 delta^2)
    subject to path_main(x) - delta_main <= l0 - w,   path_antagonist(x) - delta_ant <= l0 + w

The chain of modules runs one way: topology -> symbols -> lifted / shooting -> compiled ->
problem -> reduced.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from cr_design.design import tendon_sides


@dataclass(frozen=True)
class Topology:
    """What fixes the NLP's structure."""

    n_segments: int
    crossings: tuple[int, ...]
    n_intervals: int
    axial: bool
    spring: bool
    antagonist: bool
    rigid: bool = False
    """Rigid discs: guides at the disc faces, the rod rigid over each disc's span."""

    @property
    def n_guides(self) -> int:
        """Guide points of one tendon (see the module docstring): N + 1, or 2 N with rigid discs."""
        return 2 * self.n_segments if self.rigid else self.n_segments + 1

    @property
    def n_rigid(self) -> int:
        """Rigid intervals: 2 N with rigid discs, else 0."""
        return 2 * self.n_segments if self.rigid else 0

    @property
    def n_theta(self) -> int:
        return self.n_intervals

    @property
    def n_strain(self) -> int:
        return self.n_intervals if self.axial else 0

    @property
    def n_core(self) -> int:
        """Variables of the Newton system besides the multiplier (theta and u)."""
        return self.n_theta + self.n_strain

    @property
    def n_delta(self) -> int:
        return (1 + int(self.antagonist)) if self.spring else 0

    @property
    def n_x(self) -> int:
        return self.n_core + self.n_delta

    @property
    def n_vertices(self) -> int:
        """Vertices of one tendon's polyline: the guides and the crossing points."""
        return self.n_guides + len(self.crossings)

    @property
    def n_params(self) -> int:
        k, nd, nc = self.n_intervals, self.n_guides, len(self.crossings)
        return k + (nd + nc) * (k + 1) + 2 + 3 * (k + 1) + self.n_rigid * k + 1 + N_WINDING_PARAMS

    @property
    def loads_at(self) -> int:
        """Index in p of the first station load (fx follow g, sel, R and alpha; then fy)."""
        k = self.n_intervals
        return k + (self.n_guides + len(self.crossings)) * (k + 1) + 2


#: The last parameters, the only ones that change with the winding: (l0 - w) / L, (l0 + w) / L, active.
N_WINDING_PARAMS = 3


def sides(topology: Topology) -> NDArray[np.float64]:
    """Side (+1 / -1) of the main tendon at each disc, shape (N + 1,) ([`cr_design.design.tendon_sides`][cr_design.design.tendon_sides])."""
    return tendon_sides(topology.n_segments, topology.crossings)


def guide_discs(topology: Topology) -> NDArray[np.int64]:
    """The disc (0..N) of each guide, base to tip, shape (n_guides,)."""
    if not topology.rigid:
        return np.arange(topology.n_segments + 1)
    return (np.arange(topology.n_guides) + 1) // 2


def guide_sides(topology: Topology) -> NDArray[np.float64]:
    """Side (+1 / -1) of the main tendon at each guide, shape (n_guides,)."""
    return sides(topology)[guide_discs(topology)]


def crossing_guides(topology: Topology) -> tuple[int, ...]:
    """The guide before which each crossing point lies on the tendon's path (the disc j, or with
    rigid discs disc j's base-side face)."""
    return tuple(2 * j - 1 for j in topology.crossings) if topology.rigid else topology.crossings


def vertex_rows(topology: Topology) -> list[int]:
    """Row of the selection matrix (guides, then crossings) of each tendon vertex, in path order."""
    rows = []
    cross = {g: i for i, g in enumerate(crossing_guides(topology))}
    for g in range(topology.n_guides):
        if g in cross:
            rows.append(topology.n_guides + cross[g])
        rows.append(g)
    return rows


def guide_holes(n_segments: int, crossings: tuple[int, ...], rigid: bool) -> tuple[tuple[str, int], ...]:
    """The hole of each guide point of a tendon where friction acts, base to tip (vertices 1..V - 1
    of its path: not the base hole, not the tip anchor): ``("disc", n)`` for an inner disc's hole
    (with rigid discs twice: its base-side and its tip-side face), ``("crossing", j)`` for the
    hole through the rod in crossing segment j. Shape (V - 1,)."""
    topo = Topology(n_segments, tuple(crossings), 1, False, False, False, rigid)
    discs, ng = guide_discs(topo), topo.n_guides
    return tuple(("disc", int(discs[r])) if r < ng else ("crossing", int(topo.crossings[r - ng]))
                 for r in vertex_rows(topo)[1:-1])


def hole_runs(topology: Topology) -> NDArray[np.bool_]:
    """True for each straight run of the tendon (base to tip) inside a rigid disc's guide hole,
    from an inner disc's base-side face to its tip-side face; shape (n_vertices - 1,)."""
    rows = vertex_rows(topology)
    if not topology.rigid:
        return np.zeros(len(rows) - 1, dtype=bool)
    return np.array([a < topology.n_guides and b == a + 1 and a % 2 == 1 for a, b in zip(rows[:-1], rows[1:])])


def parameter_vector(topology: Topology, spacing: NDArray, guide_index: NDArray, crossing_index: NDArray,
                     radius: float, alpha: float, target_main: float, target_antagonist: float,
                     loads: NDArray, inv_stiffness: float, active: float,
                     rigid_intervals: NDArray | None = None) -> NDArray[np.float64]:
    """The NLP parameters (all scaled by L and EI) in the order `unpack` reads them.

    Args:
        spacing: g_k / L, shape (K,).
        guide_index, crossing_index: station indices, shapes (n_guides,) and (C,).
        radius: R / L. alpha: sqrt(EI / (EA L^2)).
        target_main, target_antagonist: (l0 - w) / L and (l0 + w) / L.
        loads: station forces F_k L^2 / EI, shape (K + 1, 2).
        inv_stiffness: EI / (k L^3) for a spring tendon (0 for an inextensible one).
        active: +1 when the main tendon is taut in the Newton system, -1 for the antagonist.
        rigid_intervals: with rigid discs, the 2 N rigid intervals, shape (n_rigid,).
    """
    k = topology.n_intervals
    sel = np.zeros((len(guide_index) + len(crossing_index), k + 1))
    sel[np.arange(len(guide_index)), guide_index] = 1.0
    sel[len(guide_index) + np.arange(len(crossing_index)), crossing_index] = 1.0
    station_side = np.zeros(k + 1)
    station_side[guide_index] = guide_sides(topology)
    rigid = np.zeros((topology.n_rigid, k))
    if topology.n_rigid:
        rigid[np.arange(topology.n_rigid), np.asarray(rigid_intervals)] = 1.0
    return np.concatenate([spacing, sel.ravel(), [radius, alpha], loads[:, 0], loads[:, 1], station_side,
                           rigid.ravel(), [inv_stiffness, target_main, target_antagonist, active]])


@dataclass(frozen=True)
class Parameters:
    """The named parts of the symbolic parameter vector (see `parameter_vector`)."""

    g: list[Any]
    """Interval lengths g_k / L, K scalars."""
    sel: Any
    """The (n_guides + C) x (K + 1) one-hot selection of the guide and crossing stations."""
    radius: Any
    """R / L."""
    alpha: Any
    """sqrt(EI / (EA L^2))."""
    fx: Any
    """Station forces along x, (K + 1,), scaled by L^2 / EI."""
    fy: Any
    """Station forces along y, (K + 1,), scaled."""
    station_side: Any
    """The main tendon's side at each guide station (0 elsewhere), (K + 1,)."""
    compliance: list[Any]
    """Per interval, 1 where the rod bends and 0 where a rigid disc holds it, K scalars."""
    rigid_sel: Any
    """The n_rigid x K one-hot selection of the rigid intervals (None without rigid discs)."""
    inv_k: Any
    """EI / (k L^3) (0 for an inextensible tendon)."""
    t_main: Any
    """(l0 - w) / L."""
    t_ant: Any
    """(l0 + w) / L."""
    active: Any
    """+1: the main tendon is taut in the Newton system; -1: the antagonist."""


def unpack(topology: Topology, p: Any, cs: Any) -> Parameters:
    """The named parts of the symbolic parameter vector ``p`` (see `parameter_vector`)."""
    k = topology.n_intervals
    nsel = topology.n_guides + len(topology.crossings)
    at = 0
    g = [p[at + i] for i in range(k)]
    at += k
    sel = cs.reshape(p[at:at + nsel * (k + 1)], k + 1, nsel).T
    at += nsel * (k + 1)
    radius, alpha = p[at], p[at + 1]
    at += 2
    fx, fy, station_side = p[at:at + k + 1], p[at + k + 1:at + 2 * (k + 1)], p[at + 2 * (k + 1):at + 3 * (k + 1)]
    at += 3 * (k + 1)
    nr = topology.n_rigid
    rigid = None
    if nr:
        rigid = cs.reshape(p[at:at + nr * k], k, nr).T
        compliance = [1.0 - cs.sum1(rigid[:, i]) for i in range(k)]
    else:
        compliance = [1.0] * k
    at += nr * k
    return Parameters(g=g, sel=sel, radius=radius, alpha=alpha, fx=fx, fy=fy, station_side=station_side,
                      compliance=compliance, rigid_sel=rigid, inv_k=p[at], t_main=p[at + 1], t_ant=p[at + 2], active=p[at + 3])


def scale_alpha(ei: float, ea: float, length: float) -> float:
    """alpha = sqrt(EI / (EA L^2)) (strain per unit of the scaled variable u)."""
    return math.sqrt(ei / (ea * length**2))
