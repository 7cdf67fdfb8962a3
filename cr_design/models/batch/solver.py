"""The batched equilibrium solver: many designs of one topology class wound through many windings.

``sweep(designs, windings_mm, sample_s_mm)`` returns, for every design and winding, the
centreline points at the given arc lengths, the tension and a status; a failure is a status of
that design and winding, never an exception. It solves the same discrete equations as the
single-design reduced model ([`cr_design.models.ReducedModel`][cr_design.models.ReducedModel], frictionless,
inextensible or spring tendon (``ReducedConfig.tendon``; `cr_design.models.batch.tendon`), with or
without gravity; thin or rigid discs) to the same tolerance, so the two agree to rounding
(tests/test_batch_solver.py, tests/test_batch_rigid.py, tests/test_batch_spring.py,
tests/test_batch_gravity.py: <= 1e-6 mm);
[`applies`][cr_design.models.batch.solver.applies] says whether a configuration is covered (otherwise
use the single-design model).

Gravity (``config.gravity``; `cr_design.models.batch.gravity`): each design first settles under its weight
at w = 0 (load continuation from the straight rod, as the single-design model's cold path), then is wound
in steps of at most `LOADED_STEP_MM`; a design whose tendon goes slack as it settles fails with
NEGATIVE_TENSION at every winding (the reduced model's Newton fails there too and leaves it to IPOPT).

Cost: one compiled call per batch; in a w-sweep each further winding is one predictor and one or
two Newton corrections, their residuals marched for a group of eight designs at once
(benchmarks/bench_batch.py prints equilibria per second and the work per equilibrium).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from cr_design.design import Design
from cr_design.errors import InputError
from cr_design.models.batch.chain import Chain, prepare, sample_stations
from cr_design.models.batch.sweep_kernel import OK, REFRESH, STATUS, sweep_many
from cr_design.models.batch.tendon import compliance
from cr_design.models.reduced.config import ReducedConfig


def compiled() -> bool:
    """Whether Numba's cache holds the compiled kernel; if not, the first sweep of this installation
    compiles it (about 1-1.5 min of CPU), which a command line announces."""
    from pathlib import Path

    stats = getattr(sweep_many, "stats", None)  # Numba's public compile statistics: where it caches
    if stats is None or not getattr(stats, "cache_path", None):
        return True  # another Numba: say nothing
    name = f"{Path(sweep_many.py_func.__code__.co_filename).stem}.{sweep_many.py_func.__name__}-*.nbi"
    return any(Path(stats.cache_path).glob(name))


def applies(config: ReducedConfig) -> bool:
    """Whether the batched solver covers the reduced model with ``config`` (else: single-design solver):
    the antagonist, the shooting solver; an inextensible or a spring tendon, any per-guide friction
    factors, with or without gravity (any in-plane direction)."""
    return config.antagonist and config.solver in ("auto", "newton")


def prepare_for(designs: list[Design], config: ReducedConfig, friction: bool = False) -> Chain:
    """The batch arrays of ``designs`` for the reduced model's ``config`` (its resolution, axial
    stretch and gravity; `cr_design.models.batch.chain.prepare`)."""
    return prepare(designs, config.resolution_mm, config.axial, friction,
                   config.gravity_direction_deg if config.gravity else None)


def check_chain(chain: Chain, config: ReducedConfig) -> None:
    """Refuse a prepared batch whose gravity is not the config's.

    Raises:
        InputError: ``chain`` prepared with gravity for a config without, or the other way round.
    """
    if config.gravity != (chain.weight_beyond is not None):
        raise InputError(f"chain: prepared {'without' if config.gravity else 'with'} gravity, but config.gravity is "
                         f"{config.gravity} (prepare it with prepare_for(designs, config))")


LOADED_STEP_MM = 2.0
"""Under gravity a long, heavy rod can have several stable equilibria at one winding: the sweeps wind
in steps of at most this much (mm; intermediate windings are solved and dropped), so that the
continuation stays on the branch that the rod reached by settling at w = 0 (the single-design model
steps by the predicted change of the tendon's angles, `cr_design.models.reduced.continuation`)."""


def refine(ws: NDArray[np.float64], step_mm: float) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """The rows ``ws`` (B, W) with windings inserted (evenly, the same count in every row) so that no
    row moves by more than ``step_mm`` in |w| from 0 or between two windings: (rows (B, W'), the columns
    of the given windings in them (W,))."""
    ws = np.asarray(ws, dtype=float)
    prev = np.zeros(ws.shape[0])
    cols, parts, at = [], [], -1
    for j in range(ws.shape[1]):
        n = max(1, int(np.ceil(float(np.abs(np.abs(ws[:, j]) - np.abs(prev)).max(initial=0.0)) / step_mm - 1e-9)))
        parts.append(prev[:, None] + (ws[:, j] - prev)[:, None] * (np.arange(1, n + 1) / n)[None, :])
        parts[-1][:, -1] = ws[:, j]
        at += n
        cols.append(at)
        prev = ws[:, j]
    return np.concatenate(parts, axis=1), np.array(cols, dtype=np.int64)


def settled_start(chain: Chain, z0: NDArray[np.float64], t0: NDArray[np.float64], tol: float,
                  sides: NDArray[np.float64] | None = None, cg: NDArray[np.float64] | None = None,
                  ik: NDArray[np.float64] | None = None) -> tuple[NDArray[np.float64], NDArray[np.int8], NDArray[np.int64]]:
    """Under gravity, the straight starts z0 (B, n) at the targets t0 (B,) settled under the weight
    (`cr_design.models.batch.gravity.settle`; with ``sides`` (B, V + 1) and ``cg`` (B, V - 1): the
    friction system of those sides on that slip branch; ``ik`` (B,): each design's spring compliance,
    `cr_design.models.batch.tendon.compliance`): (z, status per design, evaluations (B, 2))."""
    from cr_design.models.batch.gravity import settle_many

    nb = chain.size
    z = np.ascontiguousarray(z0, dtype=float).copy()
    status = np.zeros(nb, dtype=np.int8)
    cnt = np.zeros((nb, 2), dtype=np.int64)
    if chain.weight_beyond is None:
        return z, status, cnt
    fr = cg is not None
    vs = sides if fr else np.broadcast_to(chain.vertex_side, (nb, len(chain.vertex_side)))
    settle_many(fr, z, np.ascontiguousarray(t0, dtype=float), np.ascontiguousarray(chain.spacing.T),
                np.ascontiguousarray(chain.compliant.T), np.ascontiguousarray(chain.vertex_station.T),
                np.ascontiguousarray(vs, dtype=float), chain.radius, chain.alpha**2, chain.loads(),
                np.ascontiguousarray(cg if fr else np.zeros((nb, 0))), tol, status, cnt,
                np.zeros(nb) if ik is None else np.ascontiguousarray(ik, dtype=float))
    return z, status, cnt


@dataclass(frozen=True, eq=False)
class BatchSweep:
    """Equilibria of B designs at W windings each."""

    windings_mm: NDArray[np.float64]
    """Windings, shape (B, W), mm."""
    points_mm: NDArray[np.float64]
    """Centreline points at the sample arc lengths, shape (B, W, M, 2), mm (NaN where failed)."""
    status: NDArray[np.int8]
    """0 where converged and accepted, else a code of `cr_design.models.batch.sweep_kernel.STATUS`, (B, W)."""
    tension_N: NDArray[np.float64]
    """Tendon tension, shape (B, W), N (NaN where failed)."""
    iterations: NDArray[np.int32]
    """Newton iterations spent on each winding, shape (B, W)."""
    xy_mm: NDArray[np.float64] | None
    """Station positions, shape (B, W, K + 1, 2), mm (only when asked for)."""
    evaluations: NDArray[np.int64]
    """Residual evaluations without and with the Jacobian spent on each design, shape (B, 2)."""
    marches: int
    """Marches of the group of lanes (each evaluates the residual of every lane at once,
    `cr_design.models.batch.sweep_kernel.LANES` of them)."""

    @property
    def converged(self) -> NDArray[np.bool_]:
        """Where the equilibrium was found and accepted, shape (B, W)."""
        return self.status == OK

    def message(self, b: int, w: int) -> str:
        """The status of design ``b`` at winding ``w`` in words."""
        return STATUS[int(self.status[b, w])]


def straight_start(chain: Chain) -> NDArray[np.float64]:
    """Shooting unknowns of the straight rod (theta_1 = 0, T = 0, the pieces' directions), shape (B, V + 2)."""
    st = chain.vertex_station
    cols = np.arange(chain.size)
    s = chain.s_mm[st, cols] / chain.length_mm  # (V + 1, B)
    y = chain.vertex_side[:, None] * chain.radius
    phi = np.arctan2(np.diff(y, axis=0), np.diff(s, axis=0))
    return np.concatenate([np.zeros((2, chain.size)), phi]).T.copy()


def sweep(designs: list[Design], windings_mm: NDArray[np.float64] | list[list[float]],
          sample_s_mm: NDArray[np.float64] | list[float], config: ReducedConfig | None = None,
          keep_xy: bool = False, chain: Chain | None = None, refresh: float = REFRESH,
          tendon_stiffness_N_mm: NDArray[np.float64] | None = None) -> BatchSweep:
    """Equilibria of every design at each of its windings (continuation from the straight rod).

    Args:
        designs: B designs of one topology class (`cr_design.models.batch.chain.prepare`).
        windings_mm: shape (B, W), each row > 0, increasing, below the design's l0.
        sample_s_mm: arc lengths at which to return the centreline, shape (M,), mm (in [0, L]).
        config: the reduced model's settings (resolution, axial,
                                              tol); must satisfy [`applies`][cr_design.models.batch.solver.applies].
        keep_xy: also return every station's position (memory B x W x (K + 1) x 2).
        chain: the prepared batch, if the caller has it already.
        refresh: Newton takes a fresh Jacobian after a step that reduced max |r| by less than this factor.
        tendon_stiffness_N_mm: with ``config.tendon == "spring"``, each design's own k, shape (B,),
            N/mm (default: ``config.tendon_stiffness_N_mm`` for all).
    Raises:
        InputError: a configuration the batch does not cover, or bad windings / arc lengths.
    """
    config = config or ReducedConfig()
    if not applies(config):
        raise InputError("config: the batched solver covers only the frictionless model with its "
                         "antagonist and the shooting solver (use ReducedModel)")
    chain = chain or prepare_for(designs, config)
    check_chain(chain, config)
    ws = np.atleast_2d(np.asarray(windings_mm, dtype=float))
    nb = chain.size
    if ws.shape[0] != nb:
        raise InputError(f"windings_mm: expected {nb} rows (one per design), got {ws.shape[0]}")
    if not np.all(np.isfinite(ws)) or np.any(ws <= 0) or np.any(np.diff(ws, axis=1) <= 0):
        raise InputError("windings_mm: every row must be finite, > 0 and increasing")
    if np.any(ws >= chain.l0_mm[:, None]):
        raise InputError("windings_mm: every winding must be below the design's tendon path l0")
    if chain.weight_beyond is not None:  # under gravity: in steps of at most LOADED_STEP_MM
        fine, cols = refine(ws, LOADED_STEP_MM)
        if fine.shape[1] > ws.shape[1]:
            r = sweep(designs, fine, sample_s_mm, config, keep_xy, chain, refresh, tendon_stiffness_N_mm)
            return BatchSweep(ws, r.points_mm[:, cols], r.status[:, cols], r.tension_N[:, cols], r.iterations[:, cols],
                              None if r.xy_mm is None else r.xy_mm[:, cols], r.evaluations, r.marches)
    s, idx, wt = sample_stations(chain, sample_s_mm)
    k = chain.topology.n_intervals
    L = chain.length_mm
    t0 = chain.l0_mm / L
    targets = (chain.l0_mm[:, None] - ws) / L[:, None]
    ant = (chain.l0_mm[:, None] + ws) / L[:, None]
    points = np.full((nb, ws.shape[1], len(s), 2), np.nan)
    status = np.zeros(ws.shape, dtype=np.int8)
    tension = np.full(ws.shape, np.nan)
    iters = np.zeros(ws.shape, dtype=np.int32)
    xy = np.zeros((nb, ws.shape[1] if keep_xy else 0, k + 1, 2))
    cnt = np.zeros((nb, 2), dtype=np.int64)
    marches = np.zeros(1, dtype=np.int64)
    ik = compliance(designs, config, tendon_stiffness_N_mm)
    z0, settled, cnt0 = settled_start(chain, straight_start(chain), t0, config.tol, ik=ik)
    on = np.flatnonzero(settled == OK)  # the designs that settled under their weight (all without gravity)
    status[settled != OK] = settled[settled != OK, None]
    if len(on) == nb:
        sweep_many(z0, t0, targets, ant, np.ascontiguousarray(chain.spacing.T),
                   np.ascontiguousarray(chain.compliant.T), np.ascontiguousarray(chain.vertex_station.T),
                   chain.vertex_side, chain.radius, chain.alpha**2, chain.loads(), config.tol, float(refresh), idx, wt,
                   L, points, status, tension, iters, xy, cnt, marches, ik=ik)
    elif len(on):
        sub = chain.take(on)
        parts = [points[on], status[on], tension[on], iters[on], xy[on], cnt[on]]
        sweep_many(z0[on], t0[on], targets[on], ant[on], np.ascontiguousarray(sub.spacing.T),
                   np.ascontiguousarray(sub.compliant.T), np.ascontiguousarray(sub.vertex_station.T),
                   sub.vertex_side, sub.radius, sub.alpha**2, sub.loads(), config.tol, float(refresh), idx[on], wt[on],
                   L[on], *parts, marches, ik=ik[on])
        points[on], status[on], tension[on], iters[on], xy[on], cnt[on] = parts
    cnt += cnt0
    ei = np.array([d.rod.bending_stiffness_Nmm2 for d in designs]) if designs else np.ones(nb)
    tension = tension / chain.radius[:, None] * (ei / L**2)[:, None]
    return BatchSweep(ws, points, status, tension, iters, xy if keep_xy else None, cnt, int(marches[0]))
