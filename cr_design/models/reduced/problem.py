"""One design prepared for the reduced model's compiled functions, and a solver state.

`Prepared` holds the station grid, the topology's compiled functions and the scaled
parameter vector of one design at one winding; `SolverState` is a converged solution in
the solvers' variables, used for warm starts and continuation.
"""

from __future__ import annotations

import copy
import functools
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from cr_design.design import Design
from cr_design.models.reduced.config import ReducedConfig
from cr_design.models.reduced.grid import StationGrid, station_grid, station_loads_N, straight_tendon_mm
from cr_design.models.reduced.compiled import Compiled, Readout, compiled
from cr_design.models.reduced.topology import N_WINDING_PARAMS, Topology, parameter_vector, scale_alpha


class Prepared:
    """One design prepared for the compiled NLP of its topology (scaled parameters).

    ``readout_cache`` keeps the last accepted state with its read-out, so that building the
    Shape does not evaluate the read-out again.
    """

    def __init__(self, design: Design, config: ReducedConfig, active: float | None = None) -> None:
        self.design = design
        self.grid: StationGrid = station_grid(design, config.resolution_mm)
        self.topology = Topology(design.n_segments, design.crossings, self.grid.n_intervals, config.axial,
                                 config.tendon == "spring", config.antagonist, design.discs.rigid)
        self.comp: Compiled = compiled(self.topology, config.tol, config.max_iter)
        L = design.length_mm
        ei, ea = design.rod.bending_stiffness_Nmm2, design.rod.axial_stiffness_N
        self.L, self.ei = L, ei
        self.force_scale = ei / L**2
        l0, w = straight_tendon_mm(design, self.grid), design.winding_mm
        self.l0 = l0
        if config.gravity:
            loads = station_loads_N(design, self.grid, config.gravity_direction_deg) * (L**2 / ei)
        else:
            loads = np.zeros((self.grid.n_intervals + 1, 2))
        self.has_loads = bool(np.any(loads))
        inv_k = ei / (config.tendon_stiffness_N_mm * L**3) if config.tendon == "spring" else 0.0
        self.inv_k = inv_k
        self.alpha = scale_alpha(ei, ea, L)
        self.radius = design.discs.radius_mm / L
        self.active = (1.0 if w >= 0 else -1.0) if active is None else active
        self.p = parameter_vector(self.topology, self.grid.spacing_mm / L, self.grid.guides,
                                  self.grid.crossing_index, design.discs.radius_mm / L, self.alpha,
                                  (l0 - w) / L, (l0 + w) / L, loads, inv_k, self.active, self.grid.rigid_intervals)
        self.targets = ((l0 - w) / L, (l0 + w) / L)
        self.pd = np.ascontiguousarray(self.p[: -N_WINDING_PARAMS])  # the design's part, shared by all windings
        self.pw = self.p[-N_WINDING_PARAMS:].copy()
        self._vertex_stations: NDArray[np.int64] | None = None
        self.readout_cache: tuple[SolverState, Readout] | None = None

    @functools.cached_property
    def p_dm(self) -> Any:
        """All parameters as a CasADi DM (for IPOPT and the read-out), made on first use."""
        import casadi as cs

        return cs.DM(self.p)

    @property
    def vertex_stations(self) -> NDArray[np.int64]:
        """Station of each tendon vertex (its guide or crossing), in path order, shape (n_vertices,)."""
        if self._vertex_stations is None:
            from cr_design.models.reduced.topology import vertex_rows

            stations = np.concatenate([self.grid.guides, self.grid.crossing_index])
            self._vertex_stations = stations[vertex_rows(self.topology)]
        return self._vertex_stations

    def first_unknown(self, theta: NDArray[np.float64]) -> float:
        """The shooting system's first unknown of a chain with station angles ``theta`` (K + 1,):
        theta_1, or with rigid discs (theta_1 = 0 there) g_0 M_1/2 / EI, estimated by the bend of
        the first free interval (`cr_design.models.reduced.shooting`)."""
        if not self.topology.rigid:
            return float(theta[1])
        g = self.grid.spacing_mm
        return float((theta[2] - theta[1]) * g[0] / g[1])

    def loads_scaled(self, factor: float) -> NDArray[np.float64]:
        """The design's parameters ``pd`` with the station loads (gravity) multiplied by ``factor``."""
        k = self.grid.n_intervals
        at = self.topology.loads_at
        pd = self.pd.copy()
        pd[at:at + 2 * (k + 1)] *= factor
        return pd

    def at_winding(self, winding_mm: float, active: float | None = None) -> Prepared:
        """The same design at another winding (only the targets and the active tendon change)."""
        new = copy.copy(self)
        new.design = self.design.with_winding(winding_mm)
        new.active = (1.0 if winding_mm >= 0 else -1.0) if active is None else active
        L = self.L
        new.targets = ((self.l0 - winding_mm) / L, (self.l0 + winding_mm) / L)
        new.p = self.p.copy()
        new.p[-3:] = (new.targets[0], new.targets[1], new.active)
        new.pw = new.p[-N_WINDING_PARAMS:].copy()
        new.__dict__.pop("p_dm", None)  # the copy's parameters differ: its DM is made anew
        new.readout_cache = None
        return new


@dataclass(frozen=True, eq=False)
class SolverState:
    """A converged solution in the solvers' variables (for warm starts and continuation)."""

    core: NDArray[np.float64]
    """NLP core variables (theta_1..theta_K, u_0..u_{K-1})."""
    lam_main: float
    lam_ant: float
    winding_mm: float
    z: NDArray[np.float64] | None
    """Shooting unknowns of the taut tendon (None if unknown)."""
    active: float
    """+1 if z belongs to the main tendon, -1 to the antagonist."""
    jac: NDArray[np.float64] | None = None
    """Last Newton Jacobian at z (reused by the next solve)."""

    @staticmethod
    def straight(prob: Prepared) -> SolverState:
        """The straight rod at the winding of ``prob`` (what a failure without a start reports)."""
        return SolverState(np.zeros(prob.topology.n_core), 0.0, 0.0, prob.design.winding_mm, None, prob.active)

    @staticmethod
    def predict(history: list[SolverState], w: float) -> SolverState:
        """Polynomial (Lagrange) extrapolation through the last states (up to 3) to winding ``w``."""
        pts = history[-3:]
        last = pts[-1]
        ws = [h.winding_mm for h in pts]
        if len(set(ws)) < len(ws):
            return last
        coef = []
        for i, wi in enumerate(ws):
            c = 1.0
            for j, wj in enumerate(ws):
                if j != i:
                    c *= (w - wj) / (wi - wj)
            coef.append(c)

        def combine(values):
            return sum(c * v for c, v in zip(coef, values))

        same = all(h.z is not None and h.active == last.active for h in pts)
        z = combine([h.z for h in pts]) if same else last.z
        return SolverState(combine([h.core for h in pts]), max(0.0, combine([h.lam_main for h in pts])),
                      max(0.0, combine([h.lam_ant for h in pts])), w, z, last.active, last.jac)
