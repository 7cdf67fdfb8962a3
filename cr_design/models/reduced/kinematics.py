"""Physics kernels of the reduced model: chain kinematics, tendon path and energies.

Plain functions over scalars of either numpy (``xp=numpy``) or CasADi (``xp=casadi``), so that the
same code builds the NLP and checks it against closed forms. Sequences are Python lists (or
arrays) of scalars; K intervals, K + 1 stations.

The discretization is a Hencky bar chain: station k carries a rigid link at angle theta_k; the
link's halves (g_{k-1}/2 before, g_k/2 after the station, stretched by the axial strain of their
interval) are joined by torsion springs EI/g_k in the middle of each interval. Station positions
follow the trapezoidal rule ``p_{k+1} = p_k + g_k (1 + eps_k) (t_k + t_{k+1}) / 2`` with the unit
tangents t_k = (cos theta_k, sin theta_k): second-order accurate.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any


def chain_positions(theta: Sequence[Any], spacing: Sequence[Any], strain: Sequence[Any] | None, xp: Any
                    ) -> tuple[list[Any], list[Any]]:
    """Station positions of the chain clamped at the origin.

    Args:
        theta: link angles theta_0..theta_K, rad (theta_0 = 0 at a clamp along +x).
        spacing: interval lengths g_0..g_{K-1} (any length unit).
        strain: axial strain of each interval, length K, or None for an inextensible rod.
        xp: ``numpy`` or ``casadi``.

    Returns:
        x and y of stations 0..K (lists of K + 1 scalars), same unit as ``spacing``.
    """
    c = [xp.cos(t) for t in theta]
    s = [xp.sin(t) for t in theta]
    x, y = [0.0 * theta[0]], [0.0 * theta[0]]
    for k, g in enumerate(spacing):
        stretch = g * 0.5 if strain is None else g * 0.5 * (1.0 + strain[k])
        x.append(x[-1] + stretch * (c[k] + c[k + 1]))
        y.append(y[-1] + stretch * (s[k] + s[k + 1]))
    return x, y


def bending_energy(theta: Sequence[Any], spacing: Sequence[Any], stiffness: Any) -> Any:
    """Sum of EI/(2 g_k) (theta_{k+1} - theta_k)^2 over the torsion springs (units of EI / length)."""
    total = 0.0
    for k, g in enumerate(spacing):
        total = total + 0.5 * stiffness / g * (theta[k + 1] - theta[k]) ** 2
    return total


def axial_energy(strain: Sequence[Any], spacing: Sequence[Any], stiffness: Any) -> Any:
    """Sum of EA g_k eps_k^2 / 2 over the intervals (units of EA x length)."""
    total = 0.0
    for e, g in zip(strain, spacing):
        total = total + 0.5 * stiffness * g * e**2
    return total


def guide_hole(x: Any, y: Any, angle: Any, offset: Any, xp: Any) -> tuple[Any, Any]:
    """Point at signed lateral ``offset`` from (x, y) along the normal (-sin a, cos a) of a disc."""
    return x - offset * xp.sin(angle), y + offset * xp.cos(angle)


def tendon_vertices(discs: Sequence[tuple[Any, Any, Any]], holes_side: Sequence[float], radius: Any,
                    crossings: Sequence[int], crossing_points: Sequence[tuple[Any, Any]], xp: Any
                    ) -> list[tuple[Any, Any]]:
    """Vertices of one tendon: base guide hole, every disc's hole, crossing midpoints, tip anchor.

    Args:
        discs: (x, y, angle) of discs 0..N.
        holes_side: +1 / -1, the side of the tendon at each disc (length N + 1).
        radius: guide hole offset R.
        crossings: 1-based crossing segments j (sorted).
        crossing_points: (x, y) of the centreline at each crossing midpoint, same order.
        xp: ``numpy`` or ``casadi``.
    """
    where = dict(zip(crossings, crossing_points))
    out = []
    for n, ((x, y, a), side) in enumerate(zip(discs, holes_side)):
        if n in where:
            out.append(where[n])
        out.append(guide_hole(x, y, a, side * radius, xp))
    return out


def path_length(vertices: Sequence[tuple[Any, Any]], xp: Any) -> Any:
    """Length of the polyline through ``vertices``."""
    total = 0.0
    for (x0, y0), (x1, y1) in zip(vertices[:-1], vertices[1:]):
        total = total + xp.sqrt((x1 - x0) ** 2 + (y1 - y0) ** 2)
    return total
