"""Friction sweeps with reversals on the batched kernel: the path-dependent sweep of
`cr_design.models.reduced.hysteresis.sweep`, step for step.

Each step's direction comes from the change of |w| (growing: ``wind``; shrinking: ``release``;
the first step's is the sweep's ``direction``). The first winding of a run (and any after a change
of the taut tendon or the straight rod, w = 0) is the slip branch of its direction, reached from
the straight rod. At a reversal the tendon sticks at every guide: the length of tendon beyond each
guide is frozen at its value there; each step is solved with the current guide modes, and where a
stuck guide's tension ratio passes its bound exp(+-mu phi_g) by more than SLIP_TOL (in log ratio)
the worst one slips with the law of the bound it reached and the step is solved again. A failed
step is retried in halvings of the winding step (at most MAX_HALVINGS), its modes settled at each
part, as the reduced model does. The whole walk, every design of the batch, is one compiled call
(`cr_design.models.batch.path_kernel.walk`; the Python walk it equals bit for bit is kept as a
test reference, `cr_design.models.reference.hysteresis_walk`).
Under gravity each run starts from the rod settled under its weight at w = 0 on its slip branch
(`cr_design.models.batch.gravity`); a path through w = 0 is refused there.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from cr_design.design import Design, check_direction, direction_sign
from cr_design.errors import InputError
from cr_design.models.batch.chain import Chain
from cr_design.models.batch.friction import FrictionSweep, straight_start
from cr_design.models.batch.path_kernel import MEMO, RAMP_MM, walk
from cr_design.models.batch.solver import applies, prepare_for
from cr_design.models.batch.sweep_kernel import REFRESH
from cr_design.models.batch.tendon import compliance, guide_laws
from cr_design.models.reduced.config import ReducedConfig

__all__ = ["path_inputs", "sweep_path", "walk"]


def path_inputs(designs: list[Design], windings_mm: NDArray[np.float64] | list[list[float]],
                sample_s_mm: NDArray[np.float64] | list[float], direction: str, config: ReducedConfig | None
                ) -> tuple[ReducedConfig, Chain, NDArray[np.float64], NDArray[np.float64]]:
    """The checked inputs of a path sweep (`sweep_path`): (config, the prepared friction batch,
    windings (B, W), arc lengths (M,)).

    Raises:
        InputError: a configuration the kernel does not cover, bad windings or arc lengths.
    """
    config = config or ReducedConfig()
    check_direction(direction)
    if not applies(config):
        raise InputError("config: the batched solver covers only the model with its "
                         "antagonist and the shooting solver (use ReducedModel)")
    chain = prepare_for(designs, config, friction=True)
    ws = np.atleast_2d(np.asarray(windings_mm, dtype=float))
    if ws.shape[0] != chain.size or not np.all(np.isfinite(ws)) or np.any(np.abs(ws) >= chain.l0_mm[:, None]):
        raise InputError(f"windings_mm: expected {chain.size} rows of finite windings with |w| below l0")
    if config.gravity and np.any(ws == 0.0):
        raise InputError("windings_mm: under gravity the batched path takes no w = 0 (the rod settled under its "
                         "weight there: use ReducedModel)")
    s = np.asarray(sample_s_mm, dtype=float).ravel()
    if len(s) == 0 or np.any(~np.isfinite(s)) or np.any(s < 0) or np.any(s > chain.length_mm.min() + 1e-9):
        raise InputError("sample_s_mm: expected arc lengths in [0, L] mm")
    return config, chain, ws, s


def sweep_path(designs: list[Design], windings_mm: NDArray[np.float64] | list[list[float]],
               sample_s_mm: NDArray[np.float64] | list[float], direction: str = "wind",
               config: ReducedConfig | None = None, refresh: float = REFRESH,
               tendon_stiffness_N_mm: NDArray[np.float64] | None = None,
               guide_factors: NDArray[np.float64] | None = None, memo_rows: int = MEMO
               ) -> tuple[FrictionSweep, NDArray]:
    """Friction equilibria along each design's windings in order, with hysteresis
    (``ReducedModel(config).sweep(design, row, direction=direction)`` of every row).

    Args:
        designs: B designs of one topology class (thin or rigid discs, friction coefficient >= 0).
        windings_mm: shape (B, W), any order, |w| below l0 (0: the straight rod).
        sample_s_mm: arc lengths of the returned centreline points, shape (M,), mm.
        direction: the first step's (``wind`` or ``release``).
        config: the reduced model's settings (`cr_design.models.batch.solver.applies`).
        refresh: Newton takes a fresh Jacobian after a step that reduced max |r| by less than this factor.
        tendon_stiffness_N_mm, guide_factors: each design's own k and per-guide friction factors
            (`cr_design.models.batch.friction.sweep_slip`).
        memo_rows: halving solves of a failed step remembered per last state
            (`cr_design.models.batch.path_kernel`; 0: none, each solved again: the same results).
    Returns:
        The sweep (a failed step leaves the state where it was, as the reduced model does: the
        next winding starts from the last converged one; its iterations are not counted, zeros;
        its evaluations are) and the stuck guides after each winding,
        shape (B, W, V - 1) bool.
    Raises:
        InputError: a configuration or design the kernel does not cover, or bad windings.
    """
    config, chain, ws, s = path_inputs(designs, windings_mm, sample_s_mm, direction, config)
    nb, nw, nv = chain.size, ws.shape[1], len(chain.vertex_side) - 1
    n = 2 * nv + 1
    z0 = np.zeros((2, nb, n))  # the straight starts of the antagonist (0) and the main tendon (1) taut
    for b in range(nb):
        one = chain.take(np.array([b]))
        for k, sign in ((0, -1.0), (1, 1.0)):
            z0[k, b] = straight_start(one, (sign * chain.vertex_side)[None, :])[0]
    points = np.full((nb, nw, len(s), 2), np.nan)
    status = np.zeros((nb, nw), dtype=np.int8)
    tension = np.full((nb, nw, nv), np.nan)
    stuck_out = np.zeros((nb, nw, max(nv - 1, 0)), dtype=bool)
    cnt = np.zeros((nb, 2), dtype=np.int64)
    L = chain.length_mm
    ei = np.array([d.rod.bending_stiffness_Nmm2 for d in designs])
    mu = np.ascontiguousarray(guide_laws(designs, nv - 1, 1.0, config, guide_factors), dtype=float)  # (B, V - 1)
    ik = np.ascontiguousarray(compliance(designs, config, tendon_stiffness_N_mm), dtype=float)
    ramp_cap = int(np.ceil(np.abs(ws).max(initial=0.0) / RAMP_MM)) + nw + 2
    walk(z0, ws, direction_sign(direction), np.ascontiguousarray(chain.spacing.T),
         np.ascontiguousarray(chain.compliant.T), np.ascontiguousarray(chain.vertex_station.T),
         chain.vertex_side.astype(float), chain.radius, chain.alpha**2, chain.loads(), L, chain.l0_mm, mu,
         config.tol, float(refresh), np.ascontiguousarray(chain.s_mm.T), s, ei / L**2 / chain.radius, points, status,
         tension, stuck_out, cnt, ramp_cap, ik, chain.weight_beyond is not None, int(memo_rows))
    iters = np.zeros((nb, nw), dtype=np.int32)
    pieces = tension[:, :, ~chain.hole_run]  # rigid discs: the pieces, not the runs inside the holes
    return FrictionSweep(ws, direction, points, status, pieces, iters, None, cnt, tension), stuck_out
