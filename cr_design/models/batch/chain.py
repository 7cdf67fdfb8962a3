"""The shooting system of the reduced model, vectorized over a batch of designs.

The same discrete equations as the single-design fast path (`cr_design.models.reduced.shooting`,
frictionless, inextensible tendon, with or without gravity): the Hencky chain is marched from the clamp to the
tip once the tendon's tension and the directions of its straight pieces are known, and the
residuals are the free-end moment, the pieces' alignment with the marched holes and the path
length. Every array carries the batch on its last axis, so that one pass of the station loop
serves B designs at once. All quantities are scaled like the NLP's (lengths by L, forces by
EI / L^2).

A batch is one topology class: the same number of segments N, the same crossings, the same
number of stations K (for example every segmentation of a study on a grid that the station
spacing divides) and thin or rigid discs. Where discs and crossing holes sit differs per design.

Rigid discs (`cr_design.models.reduced.topology`): the guides are the disc faces, the 2 N
intervals inside the discs' spans have compliance 0 (``compliant`` holds g_k times the
compliance), and the runs of the tendon inside the holes are no pieces of their own (``hole_run``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from cr_design.design import Design
from cr_design.errors import InputError
from cr_design.models.reduced.grid import station_grid, station_loads_N, straight_tendon_mm
from cr_design.models.reduced.topology import Topology, guide_sides, hole_runs, scale_alpha
from cr_design.models.reduced.shooting import vertex_rows


@dataclass(frozen=True, eq=False)
class Chain:
    """The per-design arrays of a batch of B designs of one topology class (scaled by each L)."""

    topology: Topology
    """The shared structure (N, crossings, K, axial; never a spring tendon)."""
    spacing: NDArray[np.float64]
    """g_k / L, shape (K, B)."""
    vertex_station: NDArray[np.int64]
    """Station of each tendon vertex in path order, shape (V + 1, B)."""
    vertex_disc: NDArray[np.bool_]
    """Whether vertex r sits on a disc (else on a crossing midpoint), shape (V + 1,)."""
    vertex_side: NDArray[np.float64]
    """The main tendon's side at each vertex (0 at a crossing), shape (V + 1,)."""
    radius: NDArray[np.float64]
    """R / L, shape (B,)."""
    alpha: NDArray[np.float64]
    """sqrt(EI / (EA L^2)), shape (B,) (0 for an inextensible rod)."""
    length_mm: NDArray[np.float64]
    """L, shape (B,), mm."""
    l0_mm: NDArray[np.float64]
    """Tendon path on the straight rod, shape (B,), mm."""
    s_mm: NDArray[np.float64]
    """Undeformed arc length of the stations, shape (K + 1, B), mm."""
    compliant: NDArray[np.float64]
    """g_k / L times the interval's compliance (1 where the rod bends, 0 inside a rigid disc), shape (K, B)."""
    hole_run: NDArray[np.bool_]
    """Whether the straight run v of the tendon lies inside a rigid disc's hole (no piece), shape (V,)."""
    weight_beyond: NDArray[np.float64] | None = None
    """Gravity: the weight of the stations beyond interval j (stations j + 1..K), the part of the
    force beyond the interval that the tendon does not give, (x, y) scaled by L^2 / EI, shape
    (2, K + 1, B) (row K: 0); None without gravity."""

    @property
    def size(self) -> int:
        """B."""
        return self.spacing.shape[1]

    @property
    def n_unknowns(self) -> int:
        """Shooting unknowns per design: theta_1, T R L / EI and the V piece directions."""
        return len(self.vertex_side) + 1

    def take(self, idx: NDArray[np.int64]) -> Chain:
        """The sub-batch of the designs ``idx``."""
        return Chain(self.topology, self.spacing[:, idx], self.vertex_station[:, idx], self.vertex_disc,
                     self.vertex_side, self.radius[idx], self.alpha[idx], self.length_mm[idx], self.l0_mm[idx],
                     self.s_mm[:, idx], self.compliant[:, idx], self.hole_run,
                     None if self.weight_beyond is None else self.weight_beyond[:, :, idx])

    @property
    def base_guide(self) -> NDArray[np.float64]:
        """x / L of guide 0 on the straight clamp (0; with rigid discs the base disc's face), shape (B,)."""
        return self.spacing[0] - self.compliant[0]

    def loads(self) -> NDArray[np.float64]:
        """The kernels' station loads: `weight_beyond` per design, shape (B, 2, K + 1) (zeros without gravity)."""
        if self.weight_beyond is None:
            return np.zeros((self.size, 2, self.spacing.shape[0] + 1))
        return np.ascontiguousarray(self.weight_beyond.transpose(2, 0, 1))


def topology_class(design: Design, resolution_mm: float, axial: bool = True) -> Topology:
    """The batch class of ``design`` (frictionless, no spring tendon, with the antagonist)."""
    grid = station_grid(design, resolution_mm)
    return Topology(design.n_segments, design.crossings, grid.n_intervals, axial, False, True, design.discs.rigid)


def prepare(designs: list[Design], resolution_mm: float = 1.25, axial: bool = True, friction: bool = False,
            gravity_direction_deg: float | None = None) -> Chain:
    """The batch arrays of ``designs``, which must share one topology class.

    ``friction``: the designs may carry capstan friction (for `cr_design.models.batch.friction`).
    ``gravity_direction_deg``: the weight of rod and discs acts in this in-plane direction (degrees
    from +x; the reduced model's ``station_loads_N``), None: no gravity.

    Raises:
        InputError: an empty batch, or designs of different classes.
    """
    if not designs:
        raise InputError("designs: the batch is empty")
    for i, d in enumerate(designs):
        if d.tendons:
            raise InputError(f"designs[{i}]: the batched solver covers one tendon (no tendons list); use ReducedModel")
        if not friction and d.tendon.friction_coefficient != 0.0:
            raise InputError(f"designs[{i}]: the batched frictionless solver covers tendon.friction_coefficient = 0;"
                             " use the batched friction sweep or ReducedModel")
    grids = [station_grid(d, resolution_mm) for d in designs]
    d0 = designs[0]
    topo = Topology(d0.n_segments, d0.crossings, grids[0].n_intervals, axial, False, True, d0.discs.rigid)
    for i, (d, g) in enumerate(zip(designs, grids)):
        if (d.n_segments, d.crossings, g.n_intervals, d.discs.rigid) != (topo.n_segments, topo.crossings,
                                                                         topo.n_intervals, topo.rigid):
            raise InputError(f"designs[{i}]: N = {d.n_segments}, crossings {d.crossings}, K = {g.n_intervals}, "
                             f"discs.rigid = {d.discs.rigid} differ from the batch's {topo.n_segments}, "
                             f"{topo.crossings}, {topo.n_intervals}, {topo.rigid}")
    L = np.array([d.length_mm for d in designs])
    rows = vertex_rows(topo)
    stations = np.stack([np.concatenate([g.guides, g.crossing_index])[rows] for g in grids], axis=1)
    ng = topo.n_guides
    side = guide_sides(topo)
    vertex_side = np.array([side[r] if r < ng else 0.0 for r in rows])
    alpha = np.array([scale_alpha(d.rod.bending_stiffness_Nmm2, d.rod.axial_stiffness_N, d.length_mm)
                      if axial else 0.0 for d in designs])
    s = np.stack([g.s_mm for g in grids], axis=1)
    spacing = np.diff(s, axis=0) / L
    compliant = spacing.copy()
    for b, g in enumerate(grids):
        compliant[g.rigid_intervals, b] = 0.0
    beyond = None
    if gravity_direction_deg is not None:
        beyond = np.zeros((2, topo.n_intervals + 1, len(designs)))
        for b, (d, g) in enumerate(zip(designs, grids)):
            loads = station_loads_N(d, g, gravity_direction_deg) * (d.length_mm**2 / d.rod.bending_stiffness_Nmm2)
            beyond[:, :-1, b] = np.cumsum(loads[:0:-1], axis=0)[::-1].T  # stations j + 1..K
    return Chain(topo, spacing, stations, np.array([r < ng for r in rows]), vertex_side,
                 np.array([d.discs.radius_mm for d in designs]) / L, alpha, L,
                 np.array([straight_tendon_mm(d, g) for d, g in zip(designs, grids)]), s, compliant, hole_runs(topo),
                 beyond)


def sample_stations(chain: Chain, sample_s_mm: NDArray[np.float64] | list[float]
                    ) -> tuple[NDArray[np.float64], NDArray[np.int64], NDArray[np.float64]]:
    """Where the sample arc lengths fall on each design's stations: (s, shape (M,), mm; the interval
    of each sample, shape (B, M); its linear weight in that interval, shape (B, M)).

    Raises:
        InputError: no sample, or one outside [0, L] of the shortest design.
    """
    s = np.asarray(sample_s_mm, dtype=float).ravel()
    if len(s) == 0 or np.any(~np.isfinite(s)) or np.any(s < 0) or np.any(s > chain.length_mm.min() + 1e-9):
        raise InputError("sample_s_mm: expected arc lengths in [0, L] mm")
    k, nb = chain.topology.n_intervals, chain.size
    idx = np.empty((nb, len(s)), dtype=np.int64)
    wt = np.empty((nb, len(s)))
    for b in range(nb):
        sb = chain.s_mm[:, b]
        i = np.clip(np.searchsorted(sb, s, side="right") - 1, 0, k - 1)
        idx[b], wt[b] = i, (s - sb[i]) / (sb[i + 1] - sb[i])
    return s, idx, wt
