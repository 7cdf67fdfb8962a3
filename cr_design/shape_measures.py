"""Pure measures of shapes: the centreline distance of two Shapes and a Shape's potential energy.

Below the models and the verifier: the Exudyn model's wrong-equilibrium check and
[`cr_design.verify`][cr_design.verify] both use them. No I/O, no model.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from cr_design.shape import Shape


def centreline_distance(a: Shape, b: Shape) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Distance between two centrelines at equal arc length, at the stations of the coarser shape.

    The coarser shape (fewer stations) is taken where its model defines it; the finer one is
    interpolated linearly there (comparing between the coarser shape's stations would measure its
    chords, not its model).

    Returns:
        s, shape (S,), mm, and the distance at each s, shape (S,), mm.
    """
    coarse = a if len(a.s_mm) <= len(b.s_mm) else b
    length = a.length_mm
    s = np.asarray(coarse.s_mm, dtype=float)
    s = s[(s >= 0.0) & (s <= length * (1 + 1e-12))]
    return s, np.linalg.norm(a.point_at(s) - b.point_at(s), axis=1)


def potential_energy_Nmm(shape: Shape, gravity_direction_deg: float | None = None) -> float:
    """Bending energy plus (optionally) the gravity potential of rod and discs of a shape, N mm.

    Bending: sum of EI (d theta)^2 / (2 ds) over the turning angles of the centreline's chords,
    closed by the tangents at the clamp and the tip (second-order accurate in the station spacing); gravity: -(q int g.r ds + W sum g.r_disc) with
    the unit vector g. Axial strain energy is left out. Two equilibria of the same design and
    winding (same tendon path) can be ranked by it: the lower one is the one the robot prefers.
    """
    s = np.asarray(shape.s_mm, dtype=float)
    xy = shape.xy_mm
    chords = np.unwrap(np.arctan2(np.diff(xy[:, 1]), np.diff(xy[:, 0])))
    ends = shape.disc_angle_rad[[0, -1]]
    ends = ends + 2 * np.pi * np.round((chords[[0, -1]] - ends) / (2 * np.pi))  # same branch as the chords
    theta = np.concatenate([[ends[0]], chords, [ends[1]]])  # clamp and tip tangents close the ends
    mid = np.concatenate([[s[0]], 0.5 * (s[1:] + s[:-1]), [s[-1]]])
    rod = shape.design.rod
    energy = float(np.sum(0.5 * rod.bending_stiffness_Nmm2 * np.diff(theta) ** 2 / np.diff(mid)))
    if gravity_direction_deg is not None:
        a = np.radians(gravity_direction_deg)
        height = -(np.cos(a) * xy[:, 0] + np.sin(a) * xy[:, 1])
        disc_height = -(np.cos(a) * shape.disc_xy_mm[1:, 0] + np.sin(a) * shape.disc_xy_mm[1:, 1])
        energy += float(rod.weight_per_length_N_mm * np.sum(0.5 * (height[1:] + height[:-1]) * np.diff(s)))
        energy += float(shape.design.discs.weight_N * np.sum(disc_height))
    return energy
