"""Stations of the Hencky bar chain and the per-design parameter arrays of the reduced model.

The rod is cut into K intervals between K + 1 stations. Every disc and every crossing midpoint is
a station by construction: segment n is divided into m_n equal intervals, m_n = ceil(d_n / h)
(at least 1), rounded up to an even number (at least 2) in a crossing segment, so that its
midpoint is a station. On a grid of h (for example d_n on a 5 mm grid and h = 2.5 mm) the
stations are uniform with spacing exactly h.

The chain (see :mod:`cr_design.models.reduced.kinematics`): station k carries a rigid link at angle
theta_k made of two half links, g_{k-1}/2 before and g_k/2 after the station (half links at both
ends); a torsion spring EI/g_k joins links k and k + 1 in the middle of interval k. A disc at
station k is perpendicular to link k.

Rigid discs (``design.discs.rigid``; NOTES.md, "Friction and rigid discs"): disc n holds the rod
rigid over [s_n - t/2, s_n + t/2] (clipped to [0, L]); each disc face is a station, and the span
from a face to the disc's station is one rigid interval (its spring infinitely stiff, so no
resolution applies to it). The free part of segment n, d_n - t, is divided like a thin-disc
segment (m_n = ceil((d_n - t) / h), even in a crossing segment, whose midpoint is the middle of
its free part). The guide holes sit at the faces (:mod:`cr_design.models.reduced.topology`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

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
    """Intervals m_n in each segment (with rigid discs: in its free part), length N."""
    guide_index: NDArray[np.int64] | None = None
    """Station index of each guide (:mod:`cr_design.models.reduced.topology`), shape (n_guides,); None:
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
    """The stations of ``design`` with a spacing of at most ``resolution_mm`` (outside rigid discs).

    Raises:
        InputError: too many stations; with rigid discs, a segment not longer than the disc thickness.
    """
    if design.discs.rigid:
        return _rigid_grid(design, resolution_mm)
    m = intervals_per_segment(design.segments_mm, design.crossings, resolution_mm)
    _check_count(design, sum(m) + 1, resolution_mm)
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


def _rigid_grid(design: Design, resolution_mm: float) -> StationGrid:
    """The stations with rigid discs (see the module docstring)."""
    t = design.discs.thickness_mm
    for n, d in enumerate(design.segments_mm, start=1):
        if d - t <= 1e-9:
            raise InputError(f"segments_mm: with discs.rigid every segment must be longer than the disc thickness "
                             f"{t:g} mm, segment {n} is {d:g} mm")
    free = tuple(d - t for d in design.segments_mm)
    m = intervals_per_segment(free, design.crossings, resolution_mm)
    _check_count(design, sum(m) + 2 * design.n_segments + 1, resolution_mm)
    s, discs, guides, rigid, crossings = [0.0, 0.5 * t], [0], [1], [0], []
    edge = 0.0
    for n, (f, mn) in enumerate(zip(free, m), start=1):
        a = s[-1]
        s.extend(a + f * np.arange(1, mn + 1) / mn)
        if n in design.crossings:
            crossings.append(len(s) - 1 - mn + mn // 2)
        guides.append(len(s) - 1)  # the disc's base-side face
        rigid.append(len(s) - 1)
        edge += design.segments_mm[n - 1]
        s.append(edge)  # the disc's station
        discs.append(len(s) - 1)
        if n < design.n_segments:
            rigid.append(len(s) - 1)
            s.append(edge + 0.5 * t)  # its tip-side face
            guides.append(len(s) - 1)
    s_arr = np.array(s)
    s_arr[-1] = design.length_mm
    as_int = lambda v: np.array(v, dtype=np.int64)  # noqa: E731
    return StationGrid(s_arr, as_int(discs), as_int(crossings), m, as_int(guides), as_int(rigid))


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

    Thin discs: :attr:`Design.tendon_length_mm`. Rigid discs: through the disc faces (the runs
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
