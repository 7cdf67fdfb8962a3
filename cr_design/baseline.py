"""The constant-curvature baseline: the best single circular arc of the rod's length for a target.

The paper compares its errors with the constant-curvature model; this is that model at its best:
an arc of length L that leaves the origin along +x with curvature kappa, kappa chosen to minimize
E (Eq. 6) at the target's M representative points. No I/O.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from cr_design.metrics import representative_arclengths, shape_error

#: Largest |kappa L| searched, rad (a full circle: beyond it the rod would overlap itself).
MAX_TURN_RAD = 2.0 * math.pi


@dataclass(frozen=True)
class ArcFit:
    """The best constant-curvature arc for a target."""

    curvature_per_mm: float
    """kappa, 1/mm (positive: bends toward +y)."""
    turn_deg: float
    """Total turn kappa L, degrees."""
    E_percent: float
    """E (Eq. 6) of the arc against the target, %."""


def arc_points(curvature_per_mm: float, s_mm: NDArray[np.float64]) -> NDArray[np.float64]:
    """Points at arc lengths s of the arc from the origin along +x with curvature kappa, shape (K, 2), mm."""
    s = np.asarray(s_mm, dtype=float)
    k = float(curvature_per_mm)
    if abs(k) < 1e-12:
        return np.stack([s, np.zeros_like(s)], axis=-1)
    return np.stack([np.sin(k * s) / k, (1.0 - np.cos(k * s)) / k], axis=-1)


def best_arc(target, points: int) -> ArcFit:
    """The arc of length L = ``target.length_mm`` with the smallest E at M = ``points`` points.

    A grid over |kappa L| <= 2 pi, refined by a bounded scalar search around its best node.
    """
    from scipy.optimize import minimize_scalar

    L = target.length_mm
    s, t_xy = target.representative_points(points)

    def err(k: float) -> float:
        return shape_error(arc_points(k, s), t_xy, L).E_percent

    grid = np.linspace(-MAX_TURN_RAD / L, MAX_TURN_RAD / L, 721)
    i = int(np.argmin([err(k) for k in grid]))
    lo, hi = grid[max(i - 1, 0)], grid[min(i + 1, grid.size - 1)]
    sol = minimize_scalar(err, bounds=(lo, hi), method="bounded", options={"xatol": 1e-10})
    k = float(sol.x) if sol.fun <= err(grid[i]) else float(grid[i])
    return ArcFit(k, math.degrees(k * L), err(k))


def baseline_error_percent(target_spec: str, length_mm: float, points: int) -> float:
    """E of the best constant-curvature arc for a target spec, % (see [`best_arc`][cr_design.baseline.best_arc])."""
    from cr_design.targets import make_target

    return best_arc(make_target(target_spec, length_mm), points).E_percent
