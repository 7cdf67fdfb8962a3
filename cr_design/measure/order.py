"""Ordering detected point markers along the rod, and checking that the order is physical.

Detected markers come without an order. The rod passes them base to tip, the marker m at arc
length s_m = m L / (M + 1); so consecutive markers (and the base and the first marker) are at most
one spacing L / (M + 1) apart in a straight line (a chord is never longer than its arc).

The order is the path from the base through every marker that minimizes its length plus a cost
for turning at every marker, the turn at the base measured from the clamp's +x (the rod leaves the
base along +x). The rod is smooth, so its own order turns little, while an order that doubles back
(a loop whose tip comes back near its first marker, a lemniscate lobe that returns to the base)
pays for it. Exact dynamic programme over (visited set, previous, last) for M <= `EXACT_MAX`,
greedy with the same costs beyond.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from cr_design.errors import InputError

#: Largest M ordered exactly (2^M M^3 work).
EXACT_MAX = 12
#: Weight of the turning cost against path length (in units of the point spacing).
TURN_WEIGHT = 1.0
#: A chord may exceed the arc spacing by this factor before the points are called unphysical.
CHORD_TOLERANCE = 1.35


def _turn_costs(points_mm: NDArray[np.float64], scale_mm: float) -> NDArray[np.float64]:
    """cost[prev, last, next] = scale * TURN_WEIGHT * (1 - cos(turn at last)), shape (M+1, M, M).

    Index M of ``prev`` is the clamp: the rod arrives at the base along +x, so the first leg's turn
    is measured from +x.
    """
    m = len(points_mm)
    pts = np.vstack([points_mm, [[0.0, 0.0]]])  # node M is the base
    inc = pts[None, :m, :] - pts[:, None, :]  # prev -> last, (M+1, M, 2)
    inc[m] = pts[:m]  # base -> last
    out = pts[None, :m, :] - pts[:m, None, :]  # last -> next, (M, M, 2)
    n_in = np.linalg.norm(inc, axis=-1)
    n_out = np.linalg.norm(out, axis=-1)
    cos = np.einsum("pld,lkd->plk", inc, out) / np.maximum(n_in[:, :, None] * n_out[None, :, :], 1e-12)
    return scale_mm * TURN_WEIGHT * (1.0 - cos)


def order_along_rod(points_mm: NDArray[np.float64]) -> NDArray[np.int64]:
    """The order base -> tip of unordered points in the clamp frame (base at the origin).

    Minimizes the path length from the base through every point plus, at every point, a cost for
    turning: ``h * TURN_WEIGHT * (1 - cos(turn))``, h the median distance between nearest
    neighbours; the turn at the base is measured from the clamp's +x. The rod is smooth, so its
    own order turns little; orders that double back are expensive.

    Args:
        points_mm: the markers, shape (M, 2), mm.

    Returns:
        Indices into ``points_mm``, shape (M,).
    """
    p = np.asarray(points_mm, dtype=float).reshape(-1, 2)
    m = len(p)
    if m <= 1:
        return np.arange(m)
    dist = np.linalg.norm(p[:, None, :] - p[None, :, :], axis=-1)
    near = np.where(np.eye(m, dtype=bool), np.inf, dist).min(axis=1)
    h = float(np.median(np.minimum(near, np.linalg.norm(p, axis=1))))
    turn = _turn_costs(p, h)
    base_leg = np.linalg.norm(p, axis=1)
    if m > EXACT_MAX:
        return _greedy(dist, base_leg + np.array([_start_turn(q, h) for q in p]), turn)
    full = 1 << m
    dp = np.full((full, m + 1, m), np.inf)  # [visited set, previous node (m = base), last node]
    back = np.full((full, m + 1, m), -1, dtype=np.int64)
    for k in range(m):
        dp[1 << k, m, k] = base_leg[k] + _start_turn(p[k], h)
    bits = 1 << np.arange(m)
    rows = np.arange(m)
    for mask in range(1, full):
        state = dp[mask]
        if not np.isfinite(state).any():
            continue
        cand = state[:, :, None] + turn  # [prev, last, next]
        arg = np.argmin(cand, axis=0)  # [last, next]
        best = np.take_along_axis(cand, arg[None], axis=0)[0] + dist
        ks = np.nonzero((mask & bits) == 0)[0]
        nm = mask | bits[ks]
        cur = dp[nm[:, None], rows[None, :], ks[:, None]]  # [k, last]
        new = best[:, ks].T
        better = new < cur
        ki, li = np.nonzero(better)
        dp[nm[ki], li, ks[ki]] = new[ki, li]
        back[nm[ki], li, ks[ki]] = arg[li, ks[ki]]
    prev, last = np.unravel_index(int(np.argmin(dp[full - 1])), (m + 1, m))
    mask, order = full - 1, []
    while True:
        order.append(int(last))
        if prev == m:
            break
        before = int(back[mask, prev, last])
        mask ^= 1 << int(last)
        prev, last = before, prev
    return np.array(order[::-1], dtype=np.int64)


def _start_turn(point: NDArray[np.float64], h: float) -> float:
    d = float(np.hypot(*point))
    return h * TURN_WEIGHT * (1.0 - (point[0] / d if d > 0 else 1.0))


def _greedy(dist: NDArray[np.float64], first: NDArray[np.float64], turn: NDArray[np.float64]) -> NDArray[np.int64]:
    m = len(first)
    prev = m
    k = int(np.argmin(first))
    order, left = [k], set(range(m)) - {k}
    while left:
        rest = np.array(sorted(left))
        nxt = int(rest[np.argmin(dist[k, rest] + turn[prev, k, rest])])
        prev, k = k, nxt
        order.append(k)
        left.remove(k)
    return np.array(order, dtype=np.int64)


def check_spacing(points_mm: NDArray[np.float64], length_mm: float, what: str = "points") -> None:
    """Raise InputError when ordered points are farther apart than the rod allows.

    Args:
        points_mm: representative points base to tip, shape (M, 2), mm (base at the origin).
        length_mm: rod length L, mm.
        what: the name used in the message.
    """
    p = np.vstack([[0.0, 0.0], np.asarray(points_mm, dtype=float).reshape(-1, 2)])
    m = len(p) - 1
    spacing = length_mm / (m + 1)
    chords = np.hypot(*np.diff(p, axis=0).T)
    worst = int(np.argmax(chords / spacing))
    if chords[worst] > CHORD_TOLERANCE * spacing:
        a = "base" if worst == 0 else f"p{worst}"
        raise InputError(
            f"{what}: {a} and p{worst + 1} are {chords[worst]:.1f} mm apart, more than the rod's {spacing:.1f} mm of arc "
            f"between them (L / (M + 1) with M = {m}); a marker is missing, the scale bar length is wrong, or the points are out of order"
        )
