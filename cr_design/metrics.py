"""The error measure of Eqs. 5-6, used everywhere a shape is compared with a target."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from cr_design.errors import InputError

if TYPE_CHECKING:  # pragma: no cover - only for the type hints
    from cr_design.shape import Shape


def representative_arclengths(length_mm: float, m: int) -> NDArray[np.float64]:
    """s_m = m L / (M + 1), m = 1..M: the representative points' arc lengths, shape (M,), mm."""
    if isinstance(m, bool) or not isinstance(m, (int, np.integer)) or m < 1:
        raise InputError(f"M (points): must be an integer >= 1, got {m!r}")
    return np.arange(1, m + 1, dtype=float) * length_mm / (m + 1)


@dataclass(frozen=True)
class ShapeError:
    """z and E between M point pairs."""

    z_mm2: float
    """Sum of squared distances, Eq. 5, mm^2."""
    E_percent: float
    """RMS distance relative to L, Eq. 6, in percent."""
    points: int
    """M."""


def shape_error(points_mm: NDArray[np.float64], target_mm: NDArray[np.float64], length_mm: float) -> ShapeError:
    """z (Eq. 5) and E (Eq. 6) between representative points and target points.

    Args:
        points_mm: the rod's representative points, shape (M, 2), mm.
        target_mm: the target points at the same arc lengths, shape (M, 2), mm.
        length_mm: rod length L, mm.
    """
    p = np.asarray(points_mm, dtype=float).reshape(-1, 2)
    t = np.asarray(target_mm, dtype=float).reshape(-1, 2)
    if p.shape != t.shape or len(p) == 0:
        raise InputError(f"points: expected two equal (M, 2) arrays, got {p.shape} and {t.shape}")
    z = float(np.sum((p - t) ** 2))
    return ShapeError(z, 100.0 * math.sqrt(z / (len(p) * length_mm**2)), len(p))


def target_error(shape: Shape | None, target: Any, m: int) -> ShapeError | None:
    """z and E of a solved shape against a target at M = ``m`` representative points.

    Args:
        shape: a [`Shape`][cr_design.shape.Shape] (or None).
        target: a [`Target`][cr_design.targets.Target] of the rod's length.
        m: M, the number of representative points.
    Returns:
        The error, or None when there is no converged shape.
    """
    if shape is None or not shape.converged:
        return None
    s, t_xy = target.representative_points(m)
    return shape_error(shape.point_at(s), t_xy, target.length_mm)


def error_percent_from_z(z_mm2: float, m: int, length_mm: float) -> float:
    """E in percent from z, M and L (Eq. 6)."""
    return 100.0 * math.sqrt(max(z_mm2, 0.0) / (m * length_mm**2))
