"""Where a model cuts the rod: the one per-segment mesher that every model meshes with.

Segment n (length d_n, or with rigid discs its free part d_n - t) is divided into m_n equal
intervals, m_n = ceil(length / h), at least ``minimum``, rounded up to an even number (at least
2) in a crossing segment, so that its midpoint, where the tendon passes through the rod, is a
station. Every disc is a station. On a grid of h (for example d_n on a 5 mm grid and h = 2.5 mm)
the stations are uniform with spacing exactly h.

Rigid discs (``design.discs.rigid``; NOTES.md, "Friction and rigid discs"): disc n holds the rod
rigid over [s_n - t/2, s_n + t/2] (clipped to [0, L]); each disc face is a station, and the span
from a face to the disc's station is one rigid interval. The guide holes sit at the faces.

The reduced model's stations (its Hencky chain, ``h`` its resolution, ``minimum=1``) and the
Exudyn model's nodes (its ANCF elements, ``h`` the element length, ``minimum=2``) both come from
`stations`; nothing else of one model enters the other.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from cr_design.design import Design
from cr_design.errors import InputError


@dataclass(frozen=True, eq=False)
class Stations:
    """The stations of one design: K intervals, K + 1 stations, N + 1 discs, C crossings."""

    s_mm: NDArray[np.float64]
    """Undeformed arc length of the stations, shape (K + 1,), mm; the last is exactly L."""
    disc_index: NDArray[np.int64]
    """Station of each disc (its centre with rigid discs), shape (N + 1,)."""
    crossing_index: NDArray[np.int64]
    """Station of each crossing midpoint, shape (C,)."""
    per_segment: tuple[int, ...]
    """Intervals m_n in each segment (with rigid discs: in its free part), length N."""
    face_index: NDArray[np.int64] | None
    """Station of each guide at a disc face, base to tip, shape (2 N,), with rigid discs; None:
    the guides are the discs' stations (thin discs)."""
    rigid_intervals: NDArray[np.int64]
    """The rigid intervals inside the discs' spans, shape (2 N,) with rigid discs, else (0,)."""


def divisions(lengths_mm: tuple[float, ...], crossings: tuple[int, ...], h_mm: float, minimum: int = 1,
              fixed: int | None = None) -> tuple[int, ...]:
    """m_n of every segment: ceil(length / h) >= ``minimum`` (``fixed``: that count instead), even
    (>= 2) in a crossing segment (1-based numbers in ``crossings``).

    Raises:
        InputError: ``h_mm`` not a finite number > 0.
    """
    if fixed is None and not (isinstance(h_mm, (int, float)) and math.isfinite(h_mm) and h_mm > 0):
        raise InputError(f"resolution_mm: must be a finite number > 0, got {h_mm!r}")
    out = []
    for n, d in enumerate(lengths_mm, start=1):
        m = fixed if fixed is not None else max(minimum, math.ceil(d / h_mm - 1e-9))
        if n in crossings:
            m = max(2, m + (m % 2))
        out.append(m)
    return tuple(out)


def free_lengths_mm(design: Design) -> tuple[float, ...]:
    """The part of each segment that bends: d_n, or d_n - t with rigid discs.

    Raises:
        InputError: with rigid discs, a segment not longer than the disc thickness.
    """
    if not design.discs.rigid:
        return design.segments_mm
    t = design.discs.thickness_mm
    for n, d in enumerate(design.segments_mm, start=1):
        if d - t <= 1e-9:
            raise InputError(f"segments_mm: with discs.rigid every segment must be longer than the disc thickness "
                             f"{t:g} mm, segment {n} is {d:g} mm")
    return tuple(d - t for d in design.segments_mm)


def stations(design: Design, h_mm: float, minimum: int = 1, fixed: int | None = None) -> Stations:
    """The stations of ``design`` with a spacing of at most ``h_mm`` (outside rigid discs).

    Args:
        design: the robot (its segments, crossings and discs).
        h_mm: the longest interval, mm.
        minimum: the fewest intervals of a segment (of its free part with rigid discs).
        fixed: every segment gets this many intervals instead (even in a crossing segment).

    Raises:
        InputError: a bad ``h_mm``; with rigid discs, a segment not longer than the disc thickness.
    """
    free = free_lengths_mm(design)
    m = divisions(free, design.crossings, h_mm, minimum, fixed)
    as_int = lambda v: np.array(v, dtype=np.int64)  # noqa: E731
    if not design.discs.rigid:
        pieces, discs, crossings = [np.zeros(1)], [0], []
        s0, k0 = 0.0, 0
        for n, (d, mn) in enumerate(zip(design.segments_mm, m), start=1):
            pieces.append(s0 + d * np.arange(1, mn + 1) / mn)
            if n in design.crossings:
                crossings.append(k0 + mn // 2)
            s0 += d
            k0 += mn
            discs.append(k0)
        s_arr = np.concatenate(pieces)
        s_arr[-1] = design.length_mm
        return Stations(s_arr, as_int(discs), as_int(crossings), m, None, as_int([]))
    t = design.discs.thickness_mm
    s, discs, faces, rigid, crossings = [0.0, 0.5 * t], [0], [1], [0], []
    edge = 0.0
    for n, (f, mn) in enumerate(zip(free, m), start=1):
        a = s[-1]
        s.extend(a + f * np.arange(1, mn + 1) / mn)
        if n in design.crossings:
            crossings.append(len(s) - 1 - mn + mn // 2)
        faces.append(len(s) - 1)  # the disc's base-side face
        rigid.append(len(s) - 1)
        edge += design.segments_mm[n - 1]
        s.append(edge)  # the disc's station
        discs.append(len(s) - 1)
        if n < design.n_segments:
            rigid.append(len(s) - 1)
            s.append(edge + 0.5 * t)  # its tip-side face
            faces.append(len(s) - 1)
    s_arr = np.array(s)
    s_arr[-1] = design.length_mm
    return Stations(s_arr, as_int(discs), as_int(crossings), m, as_int(faces), as_int(rigid))
