"""The shooting system of the reduced model, vectorized over a batch of designs.

The same discrete equations as the single-design fast path (`cr_design.models.reduced.shooting`,
frictionless, no gravity, inextensible tendon): the Hencky chain is marched from the clamp to the
tip once the tendon's tension and the directions of its straight pieces are known, and the
residuals are the free-end moment, the pieces' alignment with the marched holes and the path
length. Every array carries the batch on its last axis, so that one pass of the station loop
serves B designs at once. All quantities are scaled like the NLP's (lengths by L, forces by
EI / L^2).

A batch is one topology class: the same number of segments N, the same crossings and the same
number of stations K (for example every segmentation of a study on a grid that the station
spacing divides). Where discs and crossing holes sit differs per design.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from cr_design.design import Design
from cr_design.errors import InputError
from cr_design.models.reduced.grid import station_grid
from cr_design.models.reduced.topology import Topology, scale_alpha, sides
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
                     self.s_mm[:, idx])


def topology_class(design: Design, resolution_mm: float, axial: bool = True) -> Topology:
    """The batch class of ``design`` (frictionless, no spring tendon, with the antagonist)."""
    grid = station_grid(design, resolution_mm)
    return Topology(design.n_segments, design.crossings, grid.n_intervals, axial, False, True)


def prepare(designs: list[Design], resolution_mm: float = 1.25, axial: bool = True, friction: bool = False) -> Chain:
    """The batch arrays of ``designs``, which must share one topology class.

    ``friction``: the designs may carry capstan friction (for `cr_design.models.batch.friction`).

    Raises:
        InputError: an empty batch, or designs of different classes.
    """
    if not designs:
        raise InputError("designs: the batch is empty")
    for i, d in enumerate(designs):
        if d.tendons:
            raise InputError(f"designs[{i}]: the batched solver covers one tendon (no tendons list); use ReducedModel")
        if friction and d.discs.rigid:
            raise InputError(f"designs[{i}]: the batched friction solver covers thin discs (discs.rigid = false); "
                             "use ReducedModel")
        if not friction and (d.tendon.friction_coefficient != 0.0 or d.discs.rigid):
            raise InputError(f"designs[{i}]: the batched solver covers the frictionless model with thin discs "
                             "(tendon.friction_coefficient = 0, discs.rigid = false); use ReducedModel")
    grids = [station_grid(d, resolution_mm) for d in designs]
    topo = Topology(designs[0].n_segments, designs[0].crossings, grids[0].n_intervals, axial, False, True)
    for i, (d, g) in enumerate(zip(designs, grids)):
        if (d.n_segments, d.crossings, g.n_intervals) != (topo.n_segments, topo.crossings, topo.n_intervals):
            raise InputError(f"designs[{i}]: N = {d.n_segments}, crossings {d.crossings}, K = {g.n_intervals}"
                             f" differ from the batch's {topo.n_segments}, {topo.crossings}, {topo.n_intervals}")
    L = np.array([d.length_mm for d in designs])
    rows = vertex_rows(topo)
    stations = np.stack([np.concatenate([g.disc_index, g.crossing_index])[rows] for g in grids], axis=1)
    n = topo.n_segments
    disc_side = sides(topo)
    vertex_side = np.array([disc_side[r] if r <= n else 0.0 for r in rows])
    alpha = np.array([scale_alpha(d.rod.bending_stiffness_Nmm2, d.rod.axial_stiffness_N, d.length_mm)
                      if axial else 0.0 for d in designs])
    s = np.stack([g.s_mm for g in grids], axis=1)
    return Chain(topo, np.diff(s, axis=0) / L, stations, np.array([r <= n for r in rows]), vertex_side,
                 np.array([d.discs.radius_mm for d in designs]) / L, alpha, L,
                 np.array([d.tendon_length_mm for d in designs]), s)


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
