"""The reduced model's NLP structure: its topology and its parameter vector (no CasADi here).

Everything is scaled: lengths by L, energies by EI / L, so that the shape does not depend on E
without gravity and the tension is T = lambda EI / L^2 with lambda the multiplier of the scaled
length constraint.

Decision variables x (scaled): theta_1..theta_K (theta_0 = 0 is the clamp), u_0..u_{K-1} (axial
strain eps_k = alpha u_k, alpha = sqrt(EI / (EA L^2)); only with ``axial``), and with a spring
tendon the elongations delta (main, antagonist) >= 0.

Parameters p (one vector, see :func:`parameter_vector`): the interval lengths, the one-hot
selection of the disc and crossing stations (so that one NLP serves every design with the same
number of stations), R, alpha, the station loads, the tendon's side at the disc stations, 1/k,
and last the winding's part: the two target path lengths l0 -/+ w and the active tendon of the
Newton system.

    minimize   E_bend + E_axial - sum_k f_k . p_k (+ k/2 delta^2)
    subject to path_main(x) - delta_main <= l0 - w,   path_antagonist(x) - delta_ant <= l0 + w

The chain of modules runs one way: topology -> symbols -> lifted / shooting -> compiled ->
problem -> reduced.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from cr_design.design import tendon_sides


@dataclass(frozen=True)
class Topology:
    """What fixes the NLP's structure."""

    n_segments: int
    crossings: tuple[int, ...]
    n_intervals: int
    axial: bool
    spring: bool
    antagonist: bool

    @property
    def n_theta(self) -> int:
        return self.n_intervals

    @property
    def n_strain(self) -> int:
        return self.n_intervals if self.axial else 0

    @property
    def n_core(self) -> int:
        """Variables of the Newton system besides the multiplier (theta and u)."""
        return self.n_theta + self.n_strain

    @property
    def n_delta(self) -> int:
        return (1 + int(self.antagonist)) if self.spring else 0

    @property
    def n_x(self) -> int:
        return self.n_core + self.n_delta

    @property
    def n_vertices(self) -> int:
        return self.n_segments + 1 + len(self.crossings)

    @property
    def n_params(self) -> int:
        k, nd, nc = self.n_intervals, self.n_segments + 1, len(self.crossings)
        return k + (nd + nc) * (k + 1) + 2 + 3 * (k + 1) + 1 + N_WINDING_PARAMS

    @property
    def loads_at(self) -> int:
        """Index in p of the first station load (fx follow g, sel, R and alpha; then fy)."""
        k = self.n_intervals
        return k + (self.n_segments + 1 + len(self.crossings)) * (k + 1) + 2


#: The last parameters, the only ones that change with the winding: (l0 - w) / L, (l0 + w) / L, active.
N_WINDING_PARAMS = 3


def sides(topology: Topology) -> NDArray[np.float64]:
    """Side (+1 / -1) of the main tendon at each disc, shape (N + 1,) (:func:`cr_design.design.tendon_sides`)."""
    return tendon_sides(topology.n_segments, topology.crossings)


def parameter_vector(topology: Topology, spacing: NDArray, disc_index: NDArray, crossing_index: NDArray,
                     radius: float, alpha: float, target_main: float, target_antagonist: float,
                     loads: NDArray, inv_stiffness: float, active: float) -> NDArray[np.float64]:
    """The NLP parameters (all scaled by L and EI) in the order :func:`unpack` reads them.

    Args:
        spacing: g_k / L, shape (K,).
        disc_index, crossing_index: station indices, shapes (N + 1,) and (C,).
        radius: R / L. alpha: sqrt(EI / (EA L^2)).
        target_main, target_antagonist: (l0 - w) / L and (l0 + w) / L.
        loads: station forces F_k L^2 / EI, shape (K + 1, 2).
        inv_stiffness: EI / (k L^3) for a spring tendon (0 for an inextensible one).
        active: +1 when the main tendon is taut in the Newton system, -1 for the antagonist.
    """
    k = topology.n_intervals
    sel = np.zeros((len(disc_index) + len(crossing_index), k + 1))
    sel[np.arange(len(disc_index)), disc_index] = 1.0
    sel[len(disc_index) + np.arange(len(crossing_index)), crossing_index] = 1.0
    station_side = np.zeros(k + 1)
    station_side[disc_index] = sides(topology)
    return np.concatenate([spacing, sel.ravel(), [radius, alpha], loads[:, 0], loads[:, 1], station_side,
                           [inv_stiffness, target_main, target_antagonist, active]])


@dataclass(frozen=True)
class Parameters:
    """The named parts of the symbolic parameter vector (see :func:`parameter_vector`)."""

    g: list[Any]
    """Interval lengths g_k / L, K scalars."""
    sel: Any
    """The (N + 1 + C) x (K + 1) one-hot selection of the disc and crossing stations."""
    radius: Any
    """R / L."""
    alpha: Any
    """sqrt(EI / (EA L^2))."""
    fx: Any
    """Station forces along x, (K + 1,), scaled by L^2 / EI."""
    fy: Any
    """Station forces along y, (K + 1,), scaled."""
    station_side: Any
    """The main tendon's side at each disc station (0 elsewhere), (K + 1,)."""
    inv_k: Any
    """EI / (k L^3) (0 for an inextensible tendon)."""
    t_main: Any
    """(l0 - w) / L."""
    t_ant: Any
    """(l0 + w) / L."""
    active: Any
    """+1: the main tendon is taut in the Newton system; -1: the antagonist."""


def unpack(topology: Topology, p: Any, cs: Any) -> Parameters:
    """The named parts of the symbolic parameter vector ``p`` (see :func:`parameter_vector`)."""
    k, n = topology.n_intervals, topology.n_segments
    nsel = n + 1 + len(topology.crossings)
    at = 0
    g = [p[at + i] for i in range(k)]
    at += k
    sel = cs.reshape(p[at:at + nsel * (k + 1)], k + 1, nsel).T
    at += nsel * (k + 1)
    radius, alpha = p[at], p[at + 1]
    at += 2
    fx, fy, station_side = p[at:at + k + 1], p[at + k + 1:at + 2 * (k + 1)], p[at + 2 * (k + 1):at + 3 * (k + 1)]
    at += 3 * (k + 1)
    return Parameters(g=g, sel=sel, radius=radius, alpha=alpha, fx=fx, fy=fy, station_side=station_side,
                      inv_k=p[at], t_main=p[at + 1], t_ant=p[at + 2], active=p[at + 3])


def scale_alpha(ei: float, ea: float, length: float) -> float:
    """alpha = sqrt(EI / (EA L^2)) (strain per unit of the scaled variable u)."""
    return math.sqrt(ei / (ea * length**2))
