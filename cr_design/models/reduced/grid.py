"""Stations of the Hencky bar chain and the per-design parameter arrays of the reduced model.

The rod is cut into K intervals between K + 1 stations by the models' one mesher
([`cr_design.models.discretization`][cr_design.models.discretization], at least one interval per segment): every disc and every
crossing midpoint is a station.

The chain (see `cr_design.models.reduced.kinematics`): station k carries a rigid link at angle
theta_k made of two half links, g_{k-1}/2 before and g_k/2 after the station (half links at both
ends); a torsion spring EI/g_k joins links k and k + 1 in the middle of interval k. A disc at
station k is perpendicular to link k.

Rigid discs (``design.discs.rigid``): each disc face is a station, and the span from a face to
the disc's station is one rigid interval (its spring infinitely stiff, so no resolution applies to
it). The guide holes sit at the faces (`cr_design.models.reduced.topology`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from cr_design.design import Design
from cr_design.errors import InputError
from cr_design.models.discretization import divisions, stations

#: Most stations (K + 1) of one design: the time to build and solve grows with K (about 5 s for
#: K = 160 and 50 segments, 20 s for K = 800, on a loaded 2-core machine); 401 covers a 500 mm rod
#: at the default 1.25 mm.
MAX_STATIONS = 401


@dataclass(frozen=True, eq=False)
class StationGrid:
    """The stations of one design at one resolution.

    K intervals, K + 1 stations, N + 1 discs, C crossings.
    """

    s_mm: NDArray[np.float64]
    """Undeformed arc length of the stations, shape (K + 1,), mm."""
    disc_index: NDArray[np.int64]
    """Station index of each disc, shape (N + 1,)."""
    crossing_index: NDArray[np.int64]
    """Station index of each crossing midpoint, shape (C,)."""
    per_segment: tuple[int, ...]
    """Intervals m_n in each segment (with rigid discs: in its free part), length N."""
    guide_index: NDArray[np.int64] | None = None
    """Station index of each guide (`cr_design.models.reduced.topology`), shape (n_guides,); None:
    the discs' stations (thin discs)."""
    rigid_intervals: NDArray[np.int64] = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    """The rigid intervals inside the discs' spans, shape (2 N,) with rigid discs, else (0,)."""

    @property
    def guides(self) -> NDArray[np.int64]:
        """Station index of each guide point, base to tip."""
        return self.disc_index if self.guide_index is None else self.guide_index

    @property
    def n_intervals(self) -> int:
        """K."""
        return len(self.s_mm) - 1

    @property
    def spacing_mm(self) -> NDArray[np.float64]:
        """Interval lengths g_k, shape (K,), mm."""
        return np.diff(self.s_mm)

    @property
    def link_length_mm(self) -> NDArray[np.float64]:
        """Length of the rigid link around each station (half intervals on both sides), shape (K + 1,), mm."""
        g = self.spacing_mm
        out = np.zeros(len(self.s_mm))
        out[:-1] += 0.5 * g
        out[1:] += 0.5 * g
        return out


def intervals_per_segment(segments_mm: tuple[float, ...], crossings: tuple[int, ...], resolution_mm: float) -> tuple[int, ...]:
    """m_n for every segment (see the module docstring)."""
    return divisions(segments_mm, crossings, resolution_mm, minimum=1)


def station_grid(design: Design, resolution_mm: float) -> StationGrid:
    """The stations of ``design`` with a spacing of at most ``resolution_mm`` (outside rigid discs).

    Raises:
        InputError: too many stations; with rigid discs, a segment not longer than the disc thickness.
    """
    st = stations(design, resolution_mm, minimum=1)
    _check_count(design, len(st.s_mm), resolution_mm)
    return StationGrid(st.s_mm, st.disc_index, st.crossing_index, st.per_segment, st.face_index, st.rigid_intervals)


def _check_count(design: Design, stations: int, resolution_mm: float) -> None:
    if stations > MAX_STATIONS:
        coarser = design.length_mm / (MAX_STATIONS - 1 - design.n_segments - len(design.crossings))
        raise InputError(
            f"resolution_mm (--resolution): this design (L = {design.length_mm:g} mm) needs {stations} stations"
            f" at a spacing of {resolution_mm:g} mm; at most {MAX_STATIONS} are solved in bounded time"
            f" (a spacing of {max(coarser, resolution_mm):.3g} mm or more would do)")


def station_loads_N(design: Design, grid: StationGrid, direction_deg: float) -> NDArray[np.float64]:
    """Lumped weights at the stations (rod by link length, discs at their stations), shape (K + 1, 2), N."""
    w = design.rod.weight_per_length_N_mm * grid.link_length_mm
    w[grid.disc_index] += design.discs.weight_N
    a = math.radians(direction_deg)
    return np.column_stack([w * math.cos(a), w * math.sin(a)])


def straight_tendon_mm(design: Design, grid: StationGrid) -> float:
    """l0 of the grid's guide layout: the tendon's path from guide 0 to the anchor on the straight rod, mm.

    Thin discs: [`Design.tendon_length_mm`][cr_design.design.Design.tendon_length_mm]. Rigid discs: through the disc faces (the runs
    inside the holes included), L - t without crossings.
    """
    if grid.guide_index is None:
        return design.tendon_length_mm
    from cr_design.design import tendon_sides

    side = tendon_sides(design.n_segments, design.crossings)
    disc_of = (np.arange(len(grid.guide_index)) + 1) // 2
    pts = [(grid.s_mm[g], side[disc_of[i]] * design.discs.radius_mm) for i, g in enumerate(grid.guide_index)]
    for j, k in zip(design.crossings, grid.crossing_index):
        pts.insert(2 * j - 1 + list(design.crossings).index(j), (grid.s_mm[k], 0.0))
    xy = np.array(pts)
    return float(np.hypot(*np.diff(xy, axis=0).T).sum())
