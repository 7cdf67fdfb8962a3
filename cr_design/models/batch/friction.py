"""The batched equilibrium solver with capstan friction, on one slip branch.

``sweep_slip(designs, windings_mm, sample_s_mm, direction)`` winds every design from the straight
rod through its windings on the slip branch ``direction`` (every guide slides: toward the motor,
``wind``, c = -mu, or toward the tip, ``release``, c = +mu; NOTES.md, "Friction and rigid discs")
and returns, per design and winding, the centreline at the given arc lengths, the tension of each
piece of the taut tendon and a status. It solves the same discrete equations as the single-design
reduced model's friction shooting system (`cr_design.models.reduced.friction`, thin or rigid discs, with
or without gravity, inextensible or spring tendon, any per-guide friction factors
(`cr_design.models.batch.tendon`), the antagonist taut and under friction where w < 0) to the same
tolerance, so that each converged winding agrees with
``ReducedModel(config).solve(design at w, direction=direction)`` to rounding
(tests/test_batch_friction.py: <= 1e-6 mm, 1e-6 relative on the piece tensions). A slip branch
does not depend on the path that reached it, so a row of increasing |w| is also the reduced
model's monotonic sweep: ``ReducedModel.sweep(design, row, direction="wind")``, and for
``release`` the sweep of the reversed row (|w| falling) read backwards.

A failure is a status of that design and winding, never an exception; after one, every larger
|w| of the row is PAST (the reach of the design, as in [`cr_design.models.batch.solver`][cr_design.models.batch.solver]).
Sweeps with reversals (the tendon sticking at the guides, `cr_design.models.reduced.hysteresis`)
are `cr_design.models.batch.hysteresis.sweep_path`.

Rigid discs (the guides at the disc faces; `cr_design.models.batch.chain`) are covered: the
runs inside the holes carry their own tensions and guide laws in the kernel, as in the reduced
model, and the returned tensions are those of the pieces (the runs outside the holes). Gravity is
(`cr_design.models.batch.gravity`: each design first settles under its weight at w = 0 on the slip
branch, then is wound).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from cr_design.design import Design, direction_sign
from cr_design.errors import InputError
from cr_design.models.batch.chain import Chain, sample_stations
from cr_design.models.batch.friction_lanes import sweep_lanes
from cr_design.models.batch.friction_sweep import sweep_slip as _sweep_slip
from cr_design.models.batch.lanes import NL
from cr_design.models.batch.newton import OK, STATUS
from cr_design.models.batch.solver import LOADED_STEP_MM, applies, check_chain, prepare_for, refine, settled_start
from cr_design.models.batch.sweep_kernel import REFRESH
from cr_design.models.batch.tendon import compliance, guide_laws
from cr_design.models.reduced.config import ReducedConfig


@dataclass(frozen=True, eq=False)
class FrictionSweep:
    """Friction equilibria of B designs at W windings each, on one slip branch."""

    windings_mm: NDArray[np.float64]
    """Windings, shape (B, W), mm (negative: the antagonist is taut)."""
    direction: str
    """The slip branch: ``wind`` or ``release``."""
    points_mm: NDArray[np.float64]
    """Centreline points at the sample arc lengths, shape (B, W, M, 2), mm (NaN where failed)."""
    status: NDArray[np.int8]
    """0 where converged and accepted, else a code of `cr_design.models.batch.newton.STATUS`, (B, W)."""
    tension_N: NDArray[np.float64]
    """Tension of each piece of the taut tendon (the antagonist's where w < 0), base to tip,
    shape (B, W, P), N (NaN where failed); P = V, or with rigid discs the runs outside the holes."""
    iterations: NDArray[np.int32]
    """Newton iterations spent on each winding, shape (B, W)."""
    xy_mm: NDArray[np.float64] | None
    """Station positions, shape (B, W, K + 1, 2), mm (only when asked for)."""
    evaluations: NDArray[np.int64]
    """Residual evaluations without and with the Jacobian spent on each design, shape (B, 2)."""
    run_tension_N: NDArray[np.float64] | None = None
    """Tension of every straight run of the taut tendon, the runs inside rigid discs' holes
    included, shape (B, W, V), N (the reduced model's Shape.info ``run_tensions_N``)."""

    @property
    def converged(self) -> NDArray[np.bool_]:
        """Where the equilibrium was found and accepted, shape (B, W)."""
        return self.status == OK

    def message(self, b: int, w: int) -> str:
        """The status of design ``b`` at winding ``w`` in words."""
        return STATUS[int(self.status[b, w])]


def straight_start(chain: Chain, sides: NDArray[np.float64]) -> NDArray[np.float64]:
    """Friction shooting unknowns of the straight rod (theta_1 = 0, every tau = 0, the taut tendon's
    pieces' directions), shape (B, 2 V + 1); ``sides`` are the taut tendon's, shape (B, V + 1)."""
    st = chain.vertex_station
    cols = np.arange(chain.size)
    s = chain.s_mm[st, cols] / chain.length_mm  # (V + 1, B)
    y = sides.T * chain.radius
    phi = np.arctan2(np.diff(y, axis=0), np.diff(s, axis=0))
    nv = phi.shape[0]
    return np.concatenate([np.zeros((1 + nv, chain.size)), phi]).T.copy()


def sweep_slip(designs: list[Design], windings_mm: NDArray[np.float64] | list[list[float]],
               sample_s_mm: NDArray[np.float64] | list[float], direction: str = "wind",
               config: ReducedConfig | None = None, keep_xy: bool = False, chain: Chain | None = None,
               refresh: float = REFRESH, lanes: int = NL, tendon_stiffness_N_mm: NDArray[np.float64] | None = None,
               guide_factors: NDArray[np.float64] | None = None) -> FrictionSweep:
    """Friction equilibria of every design at each of its windings on the slip branch ``direction``.

    Args:
        designs: B designs of one topology class (thin or rigid discs; any friction coefficient >= 0).
        windings_mm: shape (B, W); each row non-zero, of one sign, |w| increasing and below l0.
        sample_s_mm: arc lengths at which to return the centreline, shape (M,), mm (in [0, L]).
        direction: ``wind`` (c = -mu at every guide) or ``release`` (c = +mu).
        config: the reduced model's settings (resolution, axial, tol); must satisfy
            [`cr_design.models.batch.solver.applies`][cr_design.models.batch.solver.applies].
        keep_xy: also return every station's position (memory B x W x (K + 1) x 2).
        chain: the prepared batch (``prepare_for(designs, config, friction=True)``), if the caller has it already.
        refresh: Newton takes a fresh Jacobian after a step that reduced max |r| by less than this factor.
        lanes: designs wound together, their residuals marched at once
            (`cr_design.models.batch.friction_lanes`, 1..NL); 0: one design at a time
            (`cr_design.models.batch.friction_sweep`, the reference of the same continuation).
        tendon_stiffness_N_mm: with ``config.tendon == "spring"``, each design's own k, shape (B,),
            N/mm (default: ``config.tendon_stiffness_N_mm``).
        guide_factors: each design's own per-guide friction factors, shape (B, V - 1) (default:
            ``config.guide_friction_factors``; `cr_design.models.batch.tendon.guide_laws`).
    Raises:
        InputError: a configuration or design the kernel does not cover, or bad windings / arc lengths.
    """
    config = config or ReducedConfig()
    if not applies(config):
        raise InputError("config: the batched solver covers only the model with its "
                         "antagonist and the shooting solver (use ReducedModel)")
    sign = direction_sign(direction)
    chain = chain or prepare_for(designs, config, friction=True)
    check_chain(chain, config)
    ws = np.atleast_2d(np.asarray(windings_mm, dtype=float))
    nb = chain.size
    if ws.shape[0] != nb:
        raise InputError(f"windings_mm: expected {nb} rows (one per design), got {ws.shape[0]}")
    row_sign = np.sign(ws[:, :1])
    if (not np.all(np.isfinite(ws)) or np.any(ws == 0) or np.any(np.sign(ws) != row_sign)
            or np.any(np.diff(np.abs(ws), axis=1) <= 0)):
        raise InputError("windings_mm: every row must be finite, non-zero, of one sign and increasing in |w|")
    if np.any(np.abs(ws) >= chain.l0_mm[:, None]):
        raise InputError("windings_mm: every |winding| must be below the design's tendon path l0")
    mu = np.array([d.tendon.friction_coefficient for d in designs])
    if np.any(mu < 0) or not np.all(np.isfinite(mu)):
        raise InputError("designs: tendon.friction_coefficient must be >= 0")
    if chain.weight_beyond is not None:  # under gravity: in steps of at most LOADED_STEP_MM
        fine, cols = refine(ws, LOADED_STEP_MM)
        if fine.shape[1] > ws.shape[1]:
            r = sweep_slip(designs, fine, sample_s_mm, direction, config, keep_xy, chain, refresh, lanes,
                           tendon_stiffness_N_mm, guide_factors)
            return FrictionSweep(ws, direction, r.points_mm[:, cols], r.status[:, cols], r.tension_N[:, cols],
                                 r.iterations[:, cols], None if r.xy_mm is None else r.xy_mm[:, cols], r.evaluations,
                                 None if r.run_tension_N is None else r.run_tension_N[:, cols])
    s, idx, wt = sample_stations(chain, sample_s_mm)
    k = chain.topology.n_intervals
    L = chain.length_mm
    sides = row_sign * chain.vertex_side[None, :]  # the taut tendon's sides: the antagonist's where w < 0
    nv = len(chain.vertex_side) - 1
    targets = np.concatenate([chain.l0_mm[:, None], chain.l0_mm[:, None] - np.abs(ws)], axis=1) / L[:, None]
    others = (chain.l0_mm[:, None] + np.abs(ws)) / L[:, None]
    cg = guide_laws(designs, nv - 1, sign, config, guide_factors)
    ik = compliance(designs, config, tendon_stiffness_N_mm)
    points = np.full((nb, ws.shape[1], len(s), 2), np.nan)
    status = np.zeros(ws.shape, dtype=np.int8)
    tension = np.full((nb, ws.shape[1], nv), np.nan)
    iters = np.zeros(ws.shape, dtype=np.int32)
    xy = np.zeros((nb, ws.shape[1] if keep_xy else 0, k + 1, 2))
    cnt = np.zeros((nb, 2), dtype=np.int64)
    sides = np.ascontiguousarray(sides)
    z0, settled, cnt0 = settled_start(chain, straight_start(chain, sides), targets[:, 0], config.tol, sides, cg, ik)
    on = np.flatnonzero(settled == OK)  # the designs that settled under their weight (all without gravity)
    status[settled != OK] = settled[settled != OK, None]
    sub = chain if len(on) == nb else chain.take(on)
    parts = [points[on], status[on], tension[on], iters[on], xy[on], cnt[on]]
    g, vst = np.ascontiguousarray(sub.spacing.T), np.ascontiguousarray(sub.vertex_station.T)
    gc, gw = np.ascontiguousarray(sub.compliant.T), sub.loads()
    if not len(on):
        pass
    elif lanes <= 0:
        _sweep_slip(z0[on], targets[on], others[on], g, gc, vst, sides[on], sub.radius, sub.alpha**2, gw, cg[on],
                    config.tol, float(refresh), idx[on], wt[on], L[on], *parts, ik[on])
    else:
        marches = np.zeros(1, dtype=np.int64)
        sweep_lanes(z0[on], targets[on, 0].copy(), np.ascontiguousarray(targets[on, 1:]), others[on], g, gc, vst,
                    sides[on], sub.radius, sub.alpha**2, gw, cg[on], config.tol, float(refresh), idx[on], wt[on],
                    L[on], *parts, marches, min(int(lanes), NL), ik[on])
    points[on], status[on], tension[on], iters[on], xy[on], cnt[on] = parts
    cnt += cnt0
    ei = np.array([d.rod.bending_stiffness_Nmm2 for d in designs])
    runs = tension * (ei / L**2)[:, None, None]
    return FrictionSweep(ws, direction, points, status, runs[:, :, ~chain.hole_run], iters, xy if keep_xy else None,
                         cnt, runs)
