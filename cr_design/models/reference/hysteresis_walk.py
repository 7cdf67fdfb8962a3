"""The Python walk of the batched friction sweeps with reversals (test only): main's
`cr_design.models.batch.hysteresis.sweep_path` before the walk was compiled
(`cr_design.models.batch.path_kernel.walk`), kept as the reference the compiled walk must equal bit
for bit (gravity's settled start, the spring tendon's compliance, per-guide friction factors).

Each step's direction comes from the change of |w|; the first winding of a run is the slip branch
of its direction, reached from the straight rod (under gravity the rod settled under its weight);
at a reversal the tendon sticks at every guide; a failed step is retried in halvings. The solves
are compiled (`settle`); the loop over the windings runs in Python.
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import NDArray

from cr_design.design import Design, direction_sign
from cr_design.models.batch.friction import FrictionSweep, straight_start
from cr_design.models.batch.friction_kernel import evaluate_into, work
from cr_design.models.batch.friction_sweep import check, newton, newton_work
from cr_design.models.batch.hysteresis import path_inputs
from cr_design.models.batch.newton import NEGATIVE_TENSION, NO_CONVERGENCE, OK
from cr_design.models.batch.solver import settled_start
from cr_design.models.batch.sweep_kernel import REFRESH
from cr_design.models.batch.tendon import compliance, guide_laws
from cr_design.models.reduced.config import ReducedConfig
from cr_design.models.reduced.hysteresis import MAX_HALVINGS, SLIP_TOL

_RAMP_MM = 2.0  # the largest winding step on the way from the straight rod to a run's first winding
_DEGREE = 4  # the predictor's largest degree (through the last states solved in the same guide modes)


@njit(cache=True)
def settle(z, t, t_other, g, gc, vst, vside, R, a2, gw, mu, signs, stuck, beyond, tol, refresh, H, jok, r, W, D, cnt, wk,
           nk, ik=0.0):
    """Solve at target t with the guide modes (signs, stuck: 1.0 where stuck, beyond); where a
    stuck guide's log tension ratio passes +-mu_g phi_g by more than SLIP_TOL, the worst one slips
    (signs and stuck are updated in place) and the step is solved again. mu: each guide's
    coefficient (V - 1,); ik: EI / (k L^3) of a spring tendon (0: inextensible). A status code;
    z, W the state."""
    n = z.shape[0]
    nv = (n - 1) // 2
    cg = np.empty(max(nv - 1, 0))
    for _ in range(nv):
        for gi in range(nv - 1):
            cg[gi] = signs[gi] * mu[gi]
        conv, its = newton(z, t, g, gc, vst, vside, R, a2, gw, cg, stuck, beyond, tol, refresh, H, jok, r, W, D, cnt, wk,
                           nk, ik)
        if not conv:
            return NO_CONVERGENCE
        code = check(z, t_other, vst, vside, R, W, tol, g[0] - gc[0])
        if code != OK:
            return code
        worst, over, sgn = -1, SLIP_TOL, 0.0
        for gi in range(nv - 1):
            if stuck[gi] > 0.0:
                lr = np.log(max(z[2 + gi], 1e-300) / max(z[1 + gi], 1e-300))
                bound = mu[gi] * abs(z[2 + nv + gi] - z[1 + nv + gi])
                o = max(lr - bound, -bound - lr)
                if o > over:
                    worst, over, sgn = gi, o, 1.0 if lr > bound else -1.0
        if worst < 0:
            return OK
        stuck[worst] = 0.0
        signs[worst] = sgn
        jok[0] = False  # another system: its Jacobian
    return NO_CONVERGENCE


class _Path:
    """The compiled state of one design along its path (z, the inverse Jacobian, work spaces)."""

    def __init__(self, chain, b: int, mu: NDArray, config: ReducedConfig, refresh: float, ik: float = 0.0) -> None:
        self.g = np.ascontiguousarray(chain.spacing[:, b])
        self.gc = np.ascontiguousarray(chain.compliant[:, b])
        self.gw = chain.loads()[b]
        self.vst = np.ascontiguousarray(chain.vertex_station[:, b])
        self.side0 = chain.vertex_side.copy()
        self.R, self.a2 = float(chain.radius[b]), float(chain.alpha[b] ** 2)
        self.L, self.l0, self.mu, self.ik = float(chain.length_mm[b]), float(chain.l0_mm[b]), mu, ik
        self.tol, self.refresh = config.tol, refresh
        nv = len(self.side0) - 1
        n = 2 * nv + 1
        k = len(self.g)
        self.n, self.nv = n, nv
        self.H, self.jok, self.r = np.zeros((n, n)), np.zeros(1, dtype=np.bool_), np.zeros(n)
        self.W, self.D, self.cnt = np.zeros((6, k + 1)), np.zeros((6, k + 1, n)), np.zeros(2, dtype=np.int64)
        self.wk, self.nk = work(n), newton_work(n)
        self.chain, self.b = chain, b
        self.ramps: dict[tuple[float, float], list[tuple[float, NDArray]]] = {}

    def solve(self, z: NDArray, w: float, signs: NDArray, stuck: NDArray, beyond: NDArray) -> int:
        sides = np.sign(w) * self.side0
        return settle(z, (self.l0 - abs(w)) / self.L, (self.l0 + abs(w)) / self.L, self.g, self.gc, self.vst, sides,
                      self.R,
                      self.a2, self.gw, self.mu, signs, stuck, beyond, self.tol, self.refresh, self.H, self.jok, self.r, self.W,
                      self.D, self.cnt, self.wk, self.nk, self.ik)

    def slip_branch(self, w: float, sign: float) -> tuple[int, NDArray]:
        """The slip branch ``sign`` at w, from the straight rod in steps of at most _RAMP_MM (resumed
        from the furthest state of an earlier ramp of the same branch below |w|: a slip branch does
        not depend on the path that reached it)."""
        sides = np.sign(w) * self.side0
        ramp = self.ramps.setdefault((float(np.sign(w)), sign), [])  # (w, z) of increasing |w|
        below = [e for e in ramp if abs(e[0]) <= abs(w)]
        hist = below[-2:]
        if hist:
            w_from, z = hist[-1][0], hist[-1][1].copy()
        else:
            w_from, z = 0.0, self.settled(sides, sign)
            if z is None:
                return NEGATIVE_TENSION, straight_start(self.chain.take(np.array([self.b])), sides[None, :])[0]
        if w_from == w:
            return self.solve(z, w, np.full(self.nv - 1, sign), np.zeros(self.nv - 1), np.zeros(self.nv - 1)), z
        self.jok[0] = False
        signs, stuck, beyond = np.full(self.nv - 1, sign), np.zeros(self.nv - 1), np.zeros(self.nv - 1)
        steps = int(np.ceil(abs(w - w_from) / _RAMP_MM))
        for wi in w_from + (w - w_from) * np.arange(1, steps + 1) / steps:
            if len(hist) == 2:
                (wa, za), (wb, zb) = hist
                z = zb + (wi - wb) / (wb - wa) * (zb - za)
            code = self.solve(z, float(wi), signs, stuck, beyond)
            if code != OK:
                return code, z
            hist = [*hist[-1:], (float(wi), z.copy())]
            if not ramp or abs(wi) > abs(ramp[-1][0]):
                ramp.append(hist[-1])
        return OK, z

    def settled(self, sides: NDArray, sign: float) -> NDArray | None:
        """The state at w = 0 of the tendon of ``sides`` on the slip branch ``sign``: the straight rod,
        or under gravity the rod settled under its weight (`cr_design.models.batch.gravity`; None
        where it does not settle with that tendon taut)."""
        one = self.chain.take(np.array([self.b]))
        z0 = straight_start(one, sides[None, :])
        z, code, cnt = settled_start(one, z0, np.array([self.l0 / self.L]), self.tol, sides[None, :],
                                     np.full((1, self.nv - 1), sign * self.mu), np.array([self.ik]))
        self.cnt += cnt[0]
        return z[0] if code[0] == OK else None

    def beyond(self, z: NDArray, w: float) -> NDArray:
        """The length of the taut tendon beyond each guide at state z (scaled by L)."""
        sides = np.sign(w) * self.side0
        zero = np.zeros(self.nv - 1)
        evaluate_into(z, (self.l0 - abs(w)) / self.L, self.g, self.gc, self.vst, sides, self.R, self.a2, self.gw, zero,
                      zero, zero,
                      False, self.r, self.H, self.W, self.D, self.wk)  # H: not written without the Jacobian
        pieces = self.wk[0][7, :self.nv]
        return np.cumsum(pieces[::-1])[::-1][1:].copy()


def sweep_path_python(designs: list[Design], windings_mm: NDArray[np.float64] | list[list[float]],
               sample_s_mm: NDArray[np.float64] | list[float], direction: str = "wind",
               config: ReducedConfig | None = None, refresh: float = REFRESH,
               tendon_stiffness_N_mm: NDArray[np.float64] | None = None,
               guide_factors: NDArray[np.float64] | None = None) -> tuple[FrictionSweep, NDArray]:
    """Friction equilibria along each design's windings in order, with hysteresis
    (``ReducedModel(config).sweep(design, row, direction=direction)`` of every row).

    Args:
        designs: B designs of one topology class (thin or rigid discs, friction coefficient >= 0).
        windings_mm: shape (B, W), any order, |w| below l0 (0: the straight rod).
        sample_s_mm: arc lengths of the returned centreline points, shape (M,), mm.
        direction: the first step's (``wind`` or ``release``).
        tendon_stiffness_N_mm, guide_factors: each design's own k and per-guide friction factors
            (`cr_design.models.batch.friction.sweep_slip`).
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
    points = np.full((nb, nw, len(s), 2), np.nan)
    status = np.zeros((nb, nw), dtype=np.int8)
    tension = np.full((nb, nw, nv), np.nan)
    iters = np.zeros((nb, nw), dtype=np.int32)
    stuck_out = np.zeros((nb, nw, max(nv - 1, 0)), dtype=bool)
    cnt = np.zeros((nb, 2), dtype=np.int64)
    mus = guide_laws(designs, nv - 1, 1.0, config, guide_factors)  # each guide's mu, (B, V - 1)
    iks = compliance(designs, config, tendon_stiffness_N_mm)
    for b, d in enumerate(designs):
        p = _Path(chain, b, np.ascontiguousarray(mus[b]), config, refresh, float(iks[b]))
        scale = d.rod.bending_stiffness_Nmm2 / p.L**2 / p.R
        sb = chain.s_mm[:, b]
        for i, w, z, stuck, code in _walk(p, ws[b], direction):
            status[b, i] = code
            if code != OK:
                continue
            if z is None:  # the straight rod
                points[b, i, :, 0], points[b, i, :, 1] = s, 0.0
                tension[b, i] = 0.0
                continue
            X, Y = p.W[4] * p.L, p.W[5] * p.L
            points[b, i, :, 0], points[b, i, :, 1] = np.interp(s, sb, X), np.interp(s, sb, Y)
            tension[b, i] = z[1:1 + nv] * scale
            stuck_out[b, i] = stuck > 0.0
        cnt[b] = p.cnt
    pieces = tension[:, :, ~chain.hole_run]  # rigid discs: the pieces, not the runs inside the holes
    return FrictionSweep(ws, direction, points, status, pieces, iters, None, cnt, tension), stuck_out


def _walk(p: _Path, row: NDArray, direction: str):
    """(index, w, state z or None for the straight rod, stuck modes, status) of each winding of ``row``."""
    z = None
    signs = stuck = beyond = None
    hist: list[tuple[float, NDArray]] = []
    prev_w, prev_dir = 0.0, direction
    for i, w in enumerate(float(v) for v in row):
        step_dir = direction if i == 0 else ("wind" if abs(w) > abs(prev_w) else
                                             "release" if abs(w) < abs(prev_w) else prev_dir)
        if z is not None and np.sign(w) != np.sign(hist[-1][0]):
            z = None
        if w == 0.0:
            z = None
            yield i, w, None, np.zeros(p.nv - 1), OK
        elif z is None:
            code, zn = p.slip_branch(w, direction_sign(step_dir))
            if code == OK:
                z, hist = zn, [(w, zn.copy())]
                signs = np.full(p.nv - 1, direction_sign(step_dir))
                stuck, beyond = np.zeros(p.nv - 1), np.zeros(p.nv - 1)
            yield i, w, zn, np.zeros(p.nv - 1), code
        else:
            if step_dir != prev_dir:  # a reversal: the tendon sticks at every guide
                stuck, beyond = np.ones(p.nv - 1), p.beyond(z, hist[-1][0])
                hist = hist[-1:]
                p.jok[0] = False  # another system: its Jacobian
            code, zn, modes = _advance(p, w, z, hist, signs, stuck, beyond)
            if code == OK:
                same = np.array_equal(modes[0], signs) and np.array_equal(modes[1], stuck)
                z, (signs, stuck) = zn, modes
                hist = [*(hist[-_DEGREE:] if same else hist[-1:]), (w, zn.copy())]  # one mode set
            yield i, w, zn, modes[1], code
        prev_w, prev_dir = w, step_dir


def _predict(hist: list[tuple[float, NDArray]], w: float) -> NDArray:
    """The Lagrange extrapolation to w through the states of ``hist`` (distinct windings)."""
    z = np.zeros_like(hist[-1][1])
    for i, (wi, zi) in enumerate(hist):
        c = 1.0
        for k, (wk, _) in enumerate(hist):
            if k != i:
                c *= (w - wk) / (wi - wk)
        z += c * zi
    return z


def _advance(p: _Path, w: float, z: NDArray, hist: list, signs: NDArray, stuck: NDArray, beyond: NDArray):
    """One step from the last state to w in the current modes; on failure in halvings of the step
    (`cr_design.models.reduced.hysteresis._advance`). (status, state, (signs, stuck))."""
    z0 = _predict(hist, w) if len({h[0] for h in hist}) == len(hist) else z.copy()
    sg, st = signs.copy(), stuck.copy()
    code = p.solve(z0, w, sg, st, beyond)
    w_last = hist[-1][0]
    if code == OK or abs(w - w_last) < 1e-9:
        return code, z0, (sg, st)
    done, cur, mode = w_last, z.copy(), (signs.copy(), stuck.copy())
    step = 0.5 * (w - done)
    halvings = 1
    while halvings <= MAX_HALVINGS:
        wi = w if abs(w - (done + step)) < 1e-12 else done + step
        zi, sg, st = cur.copy(), mode[0].copy(), mode[1].copy()
        p.jok[0] = False
        code = p.solve(zi, wi, sg, st, beyond)
        if code != OK:
            step *= 0.5
            halvings += 1
            continue
        done, cur, mode = wi, zi, (sg, st)
        if wi == w:
            return OK, zi, mode
        step = w - done if abs(step) >= abs(w - done) else step
    return code, z, (signs, stuck)
