"""Stations of the Hencky bar chain and the per-design parameter arrays of the reduced model.

The rod is cut into K intervals between K + 1 stations. Every disc and every crossing midpoint is
a station by construction: segment n is divided into m_n equal intervals, m_n = ceil(d_n / h)
(at least 1), rounded up to an even number (at least 2) in a crossing segment, so that its
midpoint is a station. On a grid of h (for example d_n on a 5 mm grid and h = 2.5 mm) the
stations are uniform with spacing exactly h.

The chain (see :mod:`cr_design.models.kinematics`): station k carries a rigid link at angle
theta_k made of two half links, g_{k-1}/2 before and g_k/2 after the station (half links at both
ends); a torsion spring EI/g_k joins links k and k + 1 in the middle of interval k. A disc at
station k is perpendicular to link k.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from cr_design.design import Design
from cr_design.errors import InputError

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
    """Intervals m_n in each segment, length N."""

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
    if not (isinstance(resolution_mm, (int, float)) and math.isfinite(resolution_mm) and resolution_mm > 0):
        raise InputError(f"resolution_mm: must be a finite number > 0, got {resolution_mm!r}")
    out = []
    for n, d in enumerate(segments_mm, start=1):
        m = max(1, math.ceil(d / resolution_mm - 1e-9))
        if n in crossings:
            m = max(2, m + (m % 2))
        out.append(m)
    return tuple(out)


def station_grid(design: Design, resolution_mm: float) -> StationGrid:
    """The stations of ``design`` with a spacing of at most ``resolution_mm``."""
    m = intervals_per_segment(design.segments_mm, design.crossings, resolution_mm)
    if sum(m) + 1 > MAX_STATIONS:
        coarser = design.length_mm / (MAX_STATIONS - 1 - design.n_segments - len(design.crossings))
        raise InputError(
            f"resolution_mm (--resolution): this design (L = {design.length_mm:g} mm) needs {sum(m) + 1} stations"
            f" at a spacing of {resolution_mm:g} mm; at most {MAX_STATIONS} are solved in bounded time"
            f" (a spacing of {max(coarser, resolution_mm):.3g} mm or more would do)")
    pieces = [np.zeros(1)]
    disc_index = [0]
    crossing_index = []
    s0, k0 = 0.0, 0
    for n, (d, mn) in enumerate(zip(design.segments_mm, m), start=1):
        pieces.append(s0 + d * np.arange(1, mn + 1) / mn)
        if n in design.crossings:
            crossing_index.append(k0 + mn // 2)
        s0 += d
        k0 += mn
        disc_index.append(k0)
    s = np.concatenate(pieces)
    s[-1] = design.length_mm
    return StationGrid(s, np.array(disc_index, dtype=np.int64), np.array(crossing_index, dtype=np.int64), m)


def station_loads_N(design: Design, grid: StationGrid, direction_deg: float) -> NDArray[np.float64]:
    """Lumped weights at the stations (rod by link length, discs at their stations), shape (K + 1, 2), N."""
    w = design.rod.weight_per_length_N_mm * grid.link_length_mm
    w[grid.disc_index] += design.discs.weight_N
    a = math.radians(direction_deg)
    return np.column_stack([w * math.cos(a), w * math.sin(a)])
