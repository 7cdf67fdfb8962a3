"""The batched solver of several tendons: many windings of one several-tendon body, one compiled call.

``sweep(chain, windings_mm)`` solves a path of windings (one row of K motor windings each), each row
continued from the last accepted one (the first from the straight rod or a given state), for
example one motor's winding swept with the others fixed; a single solve is a path of one row. It
solves the same discrete equations as the reduced model's several-tendon solve
([`cr_design.models.ReducedModel`][cr_design.models.ReducedModel] on a design with ``tendons``:
frictionless, no gravity, inextensible tendons, thin discs, the default ``ReducedConfig``) with the
same active-set rule and checks, so the two agree to the solver tolerance
(tests/test_batch_several.py: <= 1e-6 mm); `applies`
says whether a design and configuration are covered (otherwise use the reduced model). The march is
`cr_design.models.batch.several_kernel`, the solve `cr_design.models.batch.several_newton`.

A failure is a status of that row (`STATUS`), never an exception; a row that fails from the last
state is tried again from the straight rod (``retry_cold``), as the reduced model solves it cold.

Known limit: two tendons on opposite sides both taut (co-contraction) can have several equilibria
at one set of windings (one body of benchmarks/bench_several_batch.py has at least four, with
elastic energies 91, 34, 24 and 12 EI / L); this solver and the reduced model each find one of
them, not always the same one, and neither looks for the one of least energy.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from cr_design.design import Design
from cr_design.errors import InputError
from cr_design.models.batch.several_newton import OK, STATUS, sweep_rows
from cr_design.models.reduced.config import ReducedConfig
from cr_design.models.reduced.several import several_grid
from cr_design.models.reduced.topology import scale_alpha
from cr_design.tendons import route_length_mm

__all__ = ["OK", "STATUS", "SeveralChain", "SeveralState", "SeveralSweep", "applies", "prepare", "sweep"]


def applies(design: Design, config: ReducedConfig) -> bool:
    """Whether the batched several-tendon solver covers ``design`` with ``config``: several tendons
    (not the one route that the reduced model solves as the legacy tendon), all frictionless, thin
    discs, no gravity, inextensible tendons, Newton or the default solver."""
    if not design.tendons or design.discs.rigid:
        return False
    routes = design.routes
    r = routes[0]
    if len(routes) == 1 and r.offset_mm == design.discs.radius_mm and r.end_disc == design.n_segments:
        return False  # the reduced model solves it as the legacy tendon (with its antagonist)
    return (all(t.friction_coefficient == 0.0 for t in routes) and not config.gravity
            and config.tendon == "inextensible" and config.solver in ("auto", "newton"))


@dataclass(frozen=True, eq=False)
class SeveralChain:
    """The arrays of one several-tendon body (scaled by L), windings apart."""

    design: Design
    s_mm: NDArray[np.float64]
    """Undeformed arc length of the stations, shape (K + 1,), mm."""
    spacing: NDArray[np.float64]
    """g_k / L, shape (K,)."""
    alpha2: float
    """alpha^2 = EI / (EA L^2) (0: inextensible rod)."""
    vertex_station: NDArray[np.int64]
    """Station of every vertex of the solved tendons (one per distinct route), tendon-major, shape (NV,)."""
    vertex_offset: NDArray[np.float64]
    """Signed offset / L of every vertex (0 at a crossing point), shape (NV,)."""
    vertex_start: NDArray[np.int64]
    """First vertex of each solved tendon, shape (G + 1,)."""
    tension_scale: NDArray[np.float64]
    """R_g / L, shape (G,) (the unknown of solved tendon g is its scaled tension times this)."""
    loaded: NDArray[np.int64]
    """The stations that carry a vertex other than a base guide, increasing, shape (S,)."""
    vertex_slot: NDArray[np.int64]
    """The index in ``loaded`` of each vertex's station (-1 for the base guides), shape (NV,)."""
    l0_mm: NDArray[np.float64]
    """Each tendon's path on the straight rod, shape (T,), mm."""
    motor: NDArray[np.int64]
    """The motor of each tendon, shape (T,)."""
    group: NDArray[np.int64]
    """The solved tendon of each tendon, shape (T,): tendons on one route (vertices and offsets) are
    one solved tendon of their summed tension, whose length is the shortest of theirs; the tendons
    at that length share the tension evenly (as the reduced model's least-squares steps from the
    straight rod share it), the others are slack."""
    straight: NDArray[np.float64]
    """The unknowns of the straight rod, shape (n,)."""
    tol: float
    """Convergence tolerance on the scaled residuals."""

    @property
    def length_mm(self) -> float:
        """L, mm."""
        return self.design.length_mm

    @property
    def force_scale(self) -> float:
        """EI / L^2, N."""
        return self.design.rod.bending_stiffness_Nmm2 / self.design.length_mm**2

    def targets(self, windings_mm: NDArray[np.float64]) -> NDArray[np.float64]:
        """(l0_t - w_motor(t)) / L, shape (W, T), for windings of shape (W, K)."""
        return (self.l0_mm[None, :] - windings_mm[:, self.motor]) / self.length_mm

    def solved_targets(self, windings_mm: NDArray[np.float64]) -> NDArray[np.float64]:
        """The shortest target of each solved tendon's tendons, shape (W, G)."""
        t = self.targets(windings_mm)
        out = np.full((t.shape[0], len(self.tension_scale)), np.inf)
        for i, g in enumerate(self.group):
            out[:, g] = np.minimum(out[:, g], t[:, i])
        return out

    def shares(self, windings_mm: NDArray[np.float64]) -> NDArray[np.float64]:
        """Each tendon's share of its solved tendon's tension, shape (W, T) (0: slack, at a longer length)."""
        t = self.targets(windings_mm)
        binding = t <= self.solved_targets(windings_mm)[:, self.group] + 1e-12
        count = np.zeros((t.shape[0], len(self.tension_scale)))
        for i, g in enumerate(self.group):
            count[:, g] += binding[:, i]
        return binding / count[:, self.group]

    @property
    def geometry(self) -> tuple:
        """The compiled solve's tuple of the tendons' arrays."""
        return (self.vertex_station, self.vertex_offset, self.vertex_start, self.tension_scale, self.loaded,
                self.vertex_slot)


def prepare(design: Design, config: ReducedConfig | None = None) -> SeveralChain:
    """The arrays of ``design`` (stations from the one mesher at every disc and every tendon's crossing).

    Raises:
        InputError: a design or configuration that `applies` does not cover.
    """
    config = config or ReducedConfig()
    if not applies(design, config):
        raise InputError("design: the batched several-tendon solver covers several frictionless tendons on thin "
                         "discs without gravity, inextensible (use ReducedModel)")
    _, grid, layout = several_grid(design, config.resolution_mm)  # the reduced model's stations and routes
    L = design.length_mm
    routes = [(tuple(int(v) for v in st), tuple(float(o) / L for o in off)) for st, off in layout]
    unique = list(dict.fromkeys(routes))  # tendons on one route: one solved tendon (their summed tension)
    group = np.array([unique.index(rt) for rt in routes], dtype=np.int64)
    vst = np.array([v for st, _ in unique for v in st], dtype=np.int64)
    voff = np.array([o for _, off in unique for o in off])
    vstart = np.cumsum([0] + [len(st) for st, _ in unique]).astype(np.int64)
    base = np.zeros(len(vst), dtype=bool)
    base[vstart[:-1]] = True
    loaded = np.unique(vst[~base])
    slot = np.where(base, -1, np.searchsorted(loaded, vst))
    s = grid.s_mm[vst] / L
    phi = [np.arctan2(np.diff(voff[a:b]), np.diff(s[a:b])) for a, b in zip(vstart[:-1], vstart[1:])]
    straight = np.concatenate([np.zeros(1 + len(unique)), *phi])
    radius = np.array([abs(off[0]) for _, off in unique])
    ei = design.rod.bending_stiffness_Nmm2
    a2 = scale_alpha(ei, design.rod.axial_stiffness_N, L) ** 2 if config.axial else 0.0
    return SeveralChain(design, grid.s_mm, grid.spacing_mm / L, float(a2), vst, voff, vstart, radius,
                        loaded.astype(np.int64), slot.astype(np.int64),
                        np.array([route_length_mm(design.segments_mm, r) for r in design.routes]),
                        np.array([r.motor for r in design.routes], dtype=np.int64), group, straight, float(config.tol))


@dataclass(frozen=True, eq=False)
class SeveralState:
    """An accepted equilibrium to continue from: the unknowns, the taut tendons and the windings."""

    z: NDArray[np.float64]
    """Shooting unknowns, shape (n,)."""
    taut: NDArray[np.bool_]
    """Which solved tendons are taut, shape (G,)."""
    windings_mm: NDArray[np.float64]
    """The motors' windings, shape (K,), mm."""


@dataclass(frozen=True, eq=False)
class SeveralSweep:
    """Equilibria of one body at W rows of windings."""

    chain: SeveralChain
    windings_mm: NDArray[np.float64]
    """Windings, shape (W, K), mm."""
    status: NDArray[np.int8]
    """0 where converged and accepted, else a code of `STATUS`, shape (W,)."""
    iterations: NDArray[np.int32]
    """Newton iterations spent on each row, shape (W,)."""
    z: NDArray[np.float64]
    """The unknowns of each row, shape (W, n) (NaN where failed)."""
    taut: NDArray[np.bool_]
    """Which solved tendons are taut, shape (W, G)."""
    xy_mm: NDArray[np.float64]
    """Station positions, shape (W, K + 1, 2), mm (NaN where failed)."""

    @property
    def converged(self) -> NDArray[np.bool_]:
        """Where the equilibrium was found and accepted, shape (W,)."""
        return self.status == OK

    @property
    def tensions_N(self) -> NDArray[np.float64]:
        """Each tendon's tension (0 when slack), shape (W, T), N (NaN where failed)."""
        ch = self.chain
        ng = len(ch.tension_scale)
        tau = np.where(self.taut, np.maximum(self.z[:, 1:1 + ng] / ch.tension_scale, 0.0), 0.0)
        return tau[:, ch.group] * ch.shares(self.windings_mm) * ch.force_scale

    @property
    def tendons_taut(self) -> NDArray[np.bool_]:
        """Which tendons are taut (the reduced model's ``info["taut"]``), shape (W, T)."""
        return self.taut[:, self.chain.group] & (self.chain.shares(self.windings_mm) > 0.0)

    def points_at(self, s_mm: NDArray[np.float64]) -> NDArray[np.float64]:
        """Centreline points at arc lengths ``s_mm`` (M,) by linear interpolation between stations (as
        `cr_design.shape.Shape.point_at`), shape (W, M, 2), mm (NaN where failed)."""
        s = self.chain.s_mm
        return np.stack([np.stack([np.interp(s_mm, s, xy[:, 0]), np.interp(s_mm, s, xy[:, 1])], axis=-1)
                         for xy in self.xy_mm])

    def state(self, w: int) -> SeveralState | None:
        """Row ``w``'s equilibrium to continue from (None where it failed)."""
        if self.status[w] != OK:
            return None
        return SeveralState(self.z[w].copy(), self.taut[w].copy(), self.windings_mm[w].copy())

    def message(self, w: int) -> str:
        """The status of row ``w`` in words."""
        return STATUS[int(self.status[w])]


def sweep(chain: SeveralChain, windings_mm: NDArray[np.float64] | list[list[float]],
          start: SeveralState | None = None, retry_cold: bool = True) -> SeveralSweep:
    """Equilibria at each row of ``windings_mm`` (shape (W, K), mm), in order, each continued from the
    last accepted one (the first from ``start``, default the straight rod).

    Raises:
        InputError: windings of the wrong shape or not finite.
    """
    n_motors = int(chain.motor.max()) + 1
    ws = np.atleast_2d(np.asarray(windings_mm, dtype=float))
    if ws.ndim != 2 or ws.shape[1] != n_motors or not np.all(np.isfinite(ws)):
        raise InputError(f"windings_mm: expected rows of {n_motors} finite windings (one per motor), mm")
    targets = chain.solved_targets(ws)
    ng = len(chain.tension_scale)
    t_straight = np.zeros(ng)
    t_straight[chain.group] = chain.l0_mm / chain.length_mm
    cold = targets < t_straight[None, :]  # a motor winds one of its tendons in (w > 0)
    if start is None:
        z0, taut0, t0 = chain.straight, cold[0].copy(), t_straight
    else:
        z0, taut0, t0 = start.z, start.taut, chain.solved_targets(start.windings_mm[None, :])[0]
    nw, n = ws.shape[0], chain.straight.shape[0]
    status = np.zeros(nw, dtype=np.int8)
    iters = np.zeros(nw, dtype=np.int32)
    z = np.full((nw, n), np.nan)
    taut = np.zeros((nw, ng), dtype=np.bool_)
    xy = np.full((nw, len(chain.s_mm), 2), np.nan)
    sweep_rows(np.ascontiguousarray(z0, dtype=float), np.ascontiguousarray(taut0, dtype=np.bool_), t0, targets,
               cold, chain.straight, t_straight, bool(retry_cold), chain.spacing, chain.alpha2, chain.geometry,
               chain.tol, status, iters, z, taut, xy)
    return SeveralSweep(chain, ws, status, iters, z, taut, xy * chain.length_mm)
