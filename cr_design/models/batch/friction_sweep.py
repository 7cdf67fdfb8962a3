"""Compiled continuation of the batched solver with capstan friction, one design at a time.

Every design is wound from the straight rod through its windings (increasing |w|) on one slip
branch: each winding's predictor extrapolates through the last converged states (Lagrange, as in
`cr_design.models.batch.sweep_kernel`; the tangent dz/dt = J^-1 e_len after a failure), and
Newton's method corrects it on the inverse Jacobian with good Broyden updates
(`cr_design.models.batch.newton`; an exact Jacobian after a slow or failed step, a failed
step with an exact Jacobian halved up to 8 times). A winding whose Newton fails is taken again from
the last state in 2, 4, 8 and 16 sub-steps. A converged state passes the single-design friction
model's checks (`check`: every piece's tension >= -tol, the slack tendon no longer than its
length, no piece of either tendon reversed) or the design stops there: every larger |w| is past
its reach (status PAST).
"""
from __future__ import annotations

import numpy as np
from numba import njit

from cr_design.models.batch.friction_kernel import evaluate_into, work
from cr_design.models.batch.kernel import invert
from cr_design.models.batch.newton import (NEGATIVE_TENSION, NO_CONVERGENCE, OK, PAST, broyden, check_pieces, maxabs,
                                           newton_step)
# the frictionless continuation's sub-step levels, ring of converged states and predictor
from cr_design.models.batch.sweep_kernel import LEVELS, RING, lagrange

_MAX_STEPS = 16  # Newton steps per (sub-)step
_STRAIGHT = 1e-8  # a turn below this, rad, is straight through (its sign is rounding)


@njit(cache=True, inline="always")
def limit(z, step, nv):
    """Scale ``step`` down to |step_i| <= 0.5 (the tensions' to max(0.5, |z_i|))."""
    big = 0.0
    for i in range(step.shape[0]):
        lim = max(0.5, abs(z[i])) if 1 <= i <= nv else 0.5
        big = max(big, abs(step[i]) / lim)
    if big > 1.0:
        for i in range(step.shape[0]):
            step[i] /= big


@njit(cache=True)
def newton_work(n):
    """The work space of `newton` for n unknowns."""
    return np.empty((n, n)), np.empty(n), np.empty(n), np.empty(n), np.empty((2, n))


@njit(cache=True)
def newton(z, t, g, gc, vst, vside, R, a2, gw, cg, stuck, beyond, tol, refresh, H, jok, r, W, D, cnt, wk, nk, ik=0.0):
    """Newton's method from z (overwritten) at target t; jok[0]: whether H holds (an update of) the
    inverse Jacobian at z. Returns (converged, steps); r holds the residual at z, W its geometry.
    wk: the march's work (`cr_design.models.batch.friction_kernel.work`), nk: Newton's
    (`newton_work`). ik: EI / (k L^3) of a spring tendon (0: inextensible)."""
    n = z.shape[0]
    nv = (n - 1) // 2
    Jn, step, zn, rn, V = nk
    if jok[0]:
        evaluate_into(z, t, g, gc, vst, vside, R, a2, gw, cg, stuck, beyond, False, r, Jn, W, D, wk, ik)
        cnt[0] += 1
        exact = False
    else:
        evaluate_into(z, t, g, gc, vst, vside, R, a2, gw, cg, stuck, beyond, True, r, Jn, W, D, wk, ik)
        cnt[1] += 1
        jok[0] = exact = invert(Jn, H)
        if not exact:
            return False, 0
    norm = maxabs(r)
    for it in range(_MAX_STEPS):
        if not np.isfinite(norm):
            return False, it
        if norm <= tol:
            return True, it
        if not jok[0]:
            evaluate_into(z, t, g, gc, vst, vside, R, a2, gw, cg, stuck, beyond, True, r, Jn, W, D, wk, ik)
            cnt[1] += 1
            jok[0] = exact = invert(Jn, H)
            norm = maxabs(r)
            if not exact or not np.isfinite(norm):
                return False, it
        if not newton_step(H, r, step):
            if exact:
                return False, it
            jok[0] = False
            continue
        limit(z, step, nv)
        moved = False
        nn = norm
        for _ in range(9 if exact else 1):
            for i in range(n):
                zn[i] = z[i] + step[i]
            evaluate_into(zn, t, g, gc, vst, vside, R, a2, gw, cg, stuck, beyond, False, rn, Jn, W, D, wk, ik)
            cnt[0] += 1
            nn = maxabs(rn)
            if np.isfinite(nn) and (nn < norm or nn <= tol):
                moved = True
                break
            for i in range(n):
                step[i] *= 0.5
        if not moved:
            if exact:
                return False, it + 1
            jok[0] = False
            continue
        if nn > max(refresh * norm, tol) or not broyden(H, step, rn, r, V):
            jok[0] = False
        exact = False
        z[:] = zn
        r[:] = rn
        norm = nn
    if norm <= tol:  # the last step's residual: W holds its geometry
        return True, _MAX_STEPS
    return False, _MAX_STEPS


@njit(cache=True)
def check(z, t_other, vst, vside, R, W, tol, b0):
    """The single-design friction model's acceptance of a converged state (geometry in W): a status
    code (`cr_design.models.reduced.friction.accept`: the taut tendon's pieces pull, the slack one
    is not longer than its length t_other, no piece of either tendon reversed; guide 0 at b0,
    `cr_design.models.batch.newton.check_pieces`)."""
    nv = vst.shape[0] - 1
    for v in range(nv):
        if z[1 + v] < -tol:
            return NEGATIVE_TENSION
    return check_pieces(t_other, vst, vside, R, W, tol, b0)


@njit(cache=True)
def sweep_slip(z0, targets, others, g, gc, vst, vside, R, a2, gw, cg, tol, refresh, s_idx, s_wt, L,
               points, status, tension, iters, xy, cnt, ik=None):
    """Every design b wound from straight (z0[b], target t0 = targets[b, 0]) through targets[b, 1:]
    (decreasing) on the slip branch of the guide laws cg[b] (V - 1,).

    Args:
        z0: straight starts (B, n). targets: the taut tendon's length / L, the straight rod's
            first (B, W + 1). others: the slack tendon's length / L (B, W). g, gc: (B, K). vst:
            (B, V + 1). vside: the taut tendon's sides per design (B, V + 1). R, a2, L: (B,).
            gw: the weights beyond each interval (gravity, (B, 2, K + 1); zeros without).
            cg: (B, V - 1). s_idx, s_wt: sample stations and weights (B, M).
        points: (B, W, M, 2) mm. status, iters: (B, W). tension: tau / R per piece (B, W, V).
        xy: (B, W, K + 1, 2) mm if it has W columns. cnt: residuals and Jacobians per design (B, 2).
        ik: EI / (k L^3) of each design's spring tendon (B,) (None: inextensible).
    """
    nb, n, K, nw = z0.shape[0], z0.shape[1], g.shape[1], targets.shape[1] - 1
    nv = (n - 1) // 2
    W, D = np.zeros((6, K + 1)), np.zeros((6, K + 1, n))
    H, Hsave, Jn, r = np.zeros((n, n)), np.zeros((n, n)), np.zeros((n, n)), np.zeros(n)
    z, zl, zp, step = np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n)
    ht, hz = np.zeros(RING), np.zeros((RING, n))
    jok = np.zeros(1, dtype=np.bool_)
    zero = np.zeros(max(nv - 1, 0))
    wk, nk = work(n), newton_work(n)
    for b in range(nb):
        gb, gcb, vb, sb, Rb, ab, cb = g[b], gc[b], vst[b], vside[b], R[b], a2[b], cg[b]
        kb = 0.0 if ik is None else ik[b]
        gwb = gw[b]
        z[:] = z0[b]
        evaluate_into(z, targets[b, 0], gb, gcb, vb, sb, Rb, ab, gwb, cb, zero, zero, True, r, Jn, W, D, wk, kb)
        cnt[b, 1] += 1
        jok[0] = invert(Jn, H)
        ht[0] = targets[b, 0]
        hz[0] = z
        nh = 1
        stopped = False
        for w in range(nw):
            if stopped:
                status[b, w] = PAST
                continue
            t_end = targets[b, w + 1]
            t_last = ht[(nh - 1) % RING]
            zl[:] = hz[(nh - 1) % RING]
            Hsave[:] = H
            jsave = jok[0]
            ok = False
            spent = 0
            for level in range(LEVELS):
                parts = 1 << level
                z[:] = zl
                H[:] = Hsave
                jok[0] = jsave
                ok = True
                for part in range(1, parts + 1):
                    tt = t_end if part == parts else t_last + (t_end - t_last) * part / parts
                    dt = (t_end - t_last) / parts
                    if nh >= 3 and level == 0:
                        lagrange(tt, ht, hz, nh, zp)
                    else:  # the tangent dz/dt = J^-1 e_len at the current state
                        if not jok[0]:
                            evaluate_into(z, tt - dt, gb, gcb, vb, sb, Rb, ab, gwb, cb, zero, zero, True, r, Jn, W, D, wk, kb)
                            cnt[b, 1] += 1
                            jok[0] = invert(Jn, H)
                        for i in range(n):
                            zp[i] = z[i] + (dt * H[i, nv + 1] if jok[0] else 0.0)
                    z[:] = zp
                    conv, its = newton(z, tt, gb, gcb, vb, sb, Rb, ab, gwb, cb, zero, zero, tol, refresh, H, jok, r, W, D,
                                       cnt[b], wk, nk, kb)
                    spent += its
                    if conv:
                        for v in range(nv):
                            if z[1 + v] < 0.0:
                                conv = False
                    if not conv:
                        ok = False
                        break
                if ok:
                    break
            iters[b, w] = spent
            if not ok:
                status[b, w] = NO_CONVERGENCE
                stopped = True
                continue
            code = check(z, others[b, w], vb, sb, Rb, W, tol, gb[0] - gcb[0])
            status[b, w] = code
            if code != OK:
                stopped = True
                continue
            if kinked(z, hz[(nh - 1) % RING], nv):
                nh = 0  # the history starts afresh: no extrapolation across a kink of the solution path
            record(b, w, z, r, H, jok, t_end, ht, hz, nh, step, W, s_idx[b], s_wt[b], L[b], Rb, points, tension, xy)
            nh += 1


@njit(cache=True)
def kinked(z, last, nv):
    """Whether a turn phi_{g+1} - phi_g changed sign from ``last`` to ``z``: the slip law's
    exp(c |turn|) has a kink there, across which the predictor's polynomial would extrapolate badly
    (a turn that stays zero, as at a crossing hole on the centreline, changes its sign by rounding)."""
    ph = 1 + nv
    for gi in range(nv - 1):
        a, b = z[ph + gi + 1] - z[ph + gi], last[ph + gi + 1] - last[ph + gi]
        if a * b < 0.0 and max(abs(a), abs(b)) > _STRAIGHT:
            return True
    return False


@njit(cache=True)
def record(b, w, z, r, H, jok, t, ht, hz, nh, step, W, s_idx, s_wt, L, R, points, tension, xy):
    """A converged and accepted winding: the history (with one more unverified Newton step: the
    predictor amplifies its errors) and the outputs."""
    n = z.shape[0]
    nv = (n - 1) // 2
    ht[nh % RING] = t
    hz[nh % RING] = z
    if jok[0] and newton_step(H, r, step) and maxabs(step) < 1e-6:
        for i in range(n):
            hz[nh % RING, i] += step[i]
    for v in range(nv):
        tension[b, w, v] = z[1 + v] / R
    X, Y = W[4], W[5]
    for m in range(s_idx.shape[0]):
        i, f = s_idx[m], s_wt[m]
        points[b, w, m, 0] = (X[i] + (X[i + 1] - X[i]) * f) * L
        points[b, w, m, 1] = (Y[i] + (Y[i + 1] - Y[i]) * f) * L
    if xy.shape[1] == points.shape[1]:
        for k in range(X.shape[0]):
            xy[b, w, k, 0] = X[k] * L
            xy[b, w, k, 1] = Y[k] * L
