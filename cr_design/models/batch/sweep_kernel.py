"""Compiled w-continuation of the batched solver: every design of a batch wound from straight.

The designs are wound in groups of :data:`LANES` (the loop over the batch is compiled too, so a
batch costs one call): from the straight rod, each requested winding is reached by a predictor
(the tangent dz/dt = J^-1 e_V+2 for the first steps, then Lagrange extrapolation through the
last converged states, each stored after one further, unverified quasi-Newton step so that the
extrapolation, which amplifies their errors about 2^degree times, starts from states well inside
the tolerance) and Newton's method (the steps of :func:`cr_design.models.batch.newton.newton`:
Broyden updates of the inverse Jacobian, an exact Jacobian after a slow or failed step, a failed
step with an exact Jacobian halved up to 8 times).

Every residual of a group is evaluated by one march of all its lanes
(:func:`cr_design.models.batch.lanes.residual_group`, vectorized over the lanes); the Jacobians
one design at a time (:func:`cr_design.models.batch.kernel.evaluate`). The lanes do not wait for
each other: each march evaluates the point that each lane needs next (the predictor of its next
winding or the trial point of its Newton step). A design whose Newton fails with an exact
Jacobian does that winding alone: Newton with line search from its last state and, if that
fails, 2, 4, 8 and 16 sub-steps. A converged state passes the single-design model's checks
(tension >= 0, the antagonist no longer than l0 + w, no tendon piece reversed) or the design
stops there: every larger winding is past its reach (status PAST).
"""
from __future__ import annotations

import numpy as np
from numba import njit

from cr_design.models.batch.kernel import evaluate_into, invert
from cr_design.models.batch.lanes import NL, ROW, export, group_setup, residual_group
from cr_design.models.batch.newton import (NO_CONVERGENCE, OK, PAST, STATUS, broyden, check, limit_step, maxabs,
                                           newton, newton_step)

__all__ = ["OK", "PAST", "REFRESH", "STATUS", "LANES", "sweep_many"]

REFRESH = 0.3
"""Default: a step that reduces max |r| by less than this factor (and not below the tolerance) makes the
next one take the exact Jacobian."""
LANES = NL
"""Designs wound together (one group: the lanes of :func:`cr_design.models.batch.lanes.residual_group`)."""
_RING = 9  # converged states kept; the predictor extrapolates through up to _RING - 1 of them (degree 7:
#            on refined states the residual after a 1 mm step is ~1e-9, against 2e-5 with degree 3)


@njit(cache=True)
def _lagrange(t, ht, hz, nh, z):
    """z = the Lagrange extrapolation to t through the last min(nh, _RING - 1) states of the ring."""
    m = min(nh, _RING - 1)
    n = z.shape[0]
    z[:] = 0.0
    for i in range(m):
        ti = ht[(nh - 1 - i) % _RING]
        c = 1.0
        for k in range(m):
            if k != i:
                tk = ht[(nh - 1 - k) % _RING]
                c *= (t - tk) / (ti - tk)
        for q in range(n):
            z[q] += c * hz[(nh - 1 - i) % _RING, q]


@njit(cache=True)
def _alone(z, z_last, t_last, t_end, ht, hz, nh, g, vst, vside, R, a2, tol, refresh, H, Hsave, jsave, jok, r, rn,
           W, D, P, step, zn, Jn, V, cnt):
    """One winding of one design by itself: predictor and Newton, else 2, 4, 8, 16 sub-steps. (done, iterations)."""
    n = z.shape[0]
    total = 0
    for level in range(5):
        parts = 1 << level
        z[:] = z_last
        H[:, :] = Hsave
        jok[0] = jsave
        good = True
        for p in range(1, parts + 1):
            t = t_last + (t_end - t_last) * p / parts
            if nh >= 3 and level == 0:
                _lagrange(t, ht, hz, nh, z)
            else:  # tangent predictor with the current Jacobian: dz/dt = J^-1 e_n
                if not jok[0]:
                    evaluate_into(z, t - (t_end - t_last) / parts, g, vst, vside, R, a2, True, r, Jn, W, D, P)
                    cnt[1] += 1
                    jok[0] = invert(Jn, H)
                if jok[0]:
                    dt = t - (t_last + (t_end - t_last) * (p - 1) / parts)
                    for q in range(n):
                        z[q] += dt * H[q, n - 1]
            ok, it = newton(z, t, g, vst, vside, R, a2, tol, refresh, H, jok, r, rn, W, D, P, step, zn, Jn, V, cnt)
            total += it
            if not ok or z[1] < 0.0:
                good = False
                break
        if good:
            return True, total
    return False, total


@njit(cache=True)
def _accept(w, z, r, H, jok, t_end, t_ant, vst, vside, R, W, ht, hz, nh, s_idx, s_wt, L, points, tension, xy, step):
    """Checks of a converged winding w; if accepted, its outputs and the history. The status code."""
    code = check(z, t_ant, vst, vside, R, W)
    if code != OK:
        return code
    n = z.shape[0]
    ht[nh % _RING] = t_end
    hz[nh % _RING] = z
    if jok[0]:  # one more (unverified) step for the history: the predictor amplifies its errors
        if newton_step(H, r, step) and maxabs(step) < 1e-6:
            for i in range(n):
                hz[nh % _RING, i] += step[i]
    tension[w] = z[1]
    X, Y = W[4], W[5]
    for m in range(s_idx.shape[0]):
        i, f = s_idx[m], s_wt[m]
        points[w, m, 0] = (X[i] + (X[i + 1] - X[i]) * f) * L
        points[w, m, 1] = (Y[i] + (Y[i + 1] - Y[i]) * f) * L
    if xy.shape[0] == points.shape[0]:
        for k in range(X.shape[0]):
            xy[w, k, 0] = X[k] * L
            xy[w, k, 1] = Y[k] * L
    return OK


# what a lane of a group does next: start its next winding, a Newton step from Z (R_ = r(Z)), march
# Z + STEP (a new or a halved step), wind alone, or wait for the march of its predictor or of its trial point
_BEGIN, _STEP, _MOVE, _ALONE, _PREDICTOR, _TRIAL, _DONE = 0, 1, 2, 3, 4, 5, 6


@njit(cache=True)
def _sweep_group(idx, z0, t0, targets, ant_targets, g, vst, vside, R, a2, tol, refresh, s_idx, s_wt, L,
                 points, status, tension, iters, xy, cnt):
    """Wind the designs ``idx`` (at most LANES) from straight through their targets (decreasing).

    Every lane goes through its windings at its own pace: each march of the group evaluates the
    point that each lane waits for (the predictor of its next winding or the trial point of its
    Newton step), so that a lane that needs more iterations at a winding holds up no other.
    """
    G, n, K, nw = idx.shape[0], z0.shape[1], g.shape[1], targets.shape[1]
    pidx = np.empty(NL, dtype=np.int64)  # the group's lanes; those beyond G repeat the first design, never marched
    pidx[:G] = idx
    pidx[G:] = idx[0]
    gg, vv, RR, aa = g[pidx], vst[pidx], R[pidx], a2[pidx]
    M, IM = np.zeros((K + 1) * ROW), np.zeros((NL, K + 1), dtype=np.int64)
    group_setup(gg, vv, vside, RR, aa, M, IM)
    act, fresh, exact = np.zeros(NL, dtype=np.bool_), np.zeros(NL, dtype=np.bool_), np.zeros(NL, dtype=np.bool_)
    W, P, D = np.zeros((NL, 6, K + 1)), np.zeros((NL, 6, n)), np.zeros((6, K + 1, n))
    H, Hsave, Jn, V = np.zeros((NL, n, n)), np.zeros((NL, n, n)), np.zeros((n, n)), np.zeros((2, n))
    Z, ZN, ZL, R_, RN, STEP = (np.zeros((NL, n)), np.zeros((NL, n)), np.zeros((NL, n)), np.zeros((NL, n)),
                               np.zeros((NL, n)), np.zeros((NL, n)))
    jok = np.zeros((NL, 1), dtype=np.bool_)  # whether H[q] is (an update of) the inverse Jacobian at lane q's state
    jsave, stopped = np.zeros(NL, dtype=np.bool_), np.zeros(NL, dtype=np.bool_)
    ht, hz, nh = np.zeros((NL, _RING)), np.zeros((NL, _RING, n)), np.ones(NL, dtype=np.int64)
    TT, norms = np.zeros(NL), np.zeros(NL)
    phase, wq, its, tries, iters_w = (np.zeros(NL, dtype=np.int64), np.zeros(NL, dtype=np.int64),
                                      np.zeros(NL, dtype=np.int64), np.zeros(NL, dtype=np.int64),
                                      np.zeros(NL, dtype=np.int64))
    for q in range(G):
        b = idx[q]
        Z[q] = z0[b]
        evaluate_into(Z[q], t0[b], gg[q], vv[q], vside, RR[q], aa[q], True, R_[q], Jn, W[q], D, P[q])
        jok[q, 0] = invert(Jn, H[q])
        ht[q, 0] = t0[b]
        hz[q, 0] = Z[q]
    while True:
        nl = 0
        for q in range(G):
            act[q] = False
            b = idx[q]
            while phase[q] < _PREDICTOR:  # until the lane waits for a march or is done
                w = wq[q]
                if phase[q] == _BEGIN:
                    if w == nw:
                        phase[q] = _DONE
                        break
                    if stopped[q]:
                        status[b, w:] = PAST
                        phase[q] = _DONE
                        break
                    TT[q] = targets[b, w]
                    ZL[q] = hz[q, (nh[q] - 1) % _RING]
                    Hsave[q] = H[q]
                    jsave[q] = jok[q, 0]
                    exact[q] = False
                    its[q] = iters_w[q] = 0
                    phase[q] = _ALONE
                    if nh[q] < 3:  # the tangent predictor dz/dt = J^-1 e_n (as the lane alone would take it)
                        if not jok[q, 0]:
                            continue
                        dt = TT[q] - ht[q, (nh[q] - 1) % _RING]
                        for i in range(n):
                            ZN[q, i] = ZL[q, i] + dt * H[q, i, n - 1]
                    else:
                        _lagrange(TT[q], ht[q], hz[q], nh[q], ZN[q])
                    phase[q] = _PREDICTOR
                    if not jok[q, 0]:  # an exact Jacobian at the predictor (this lane alone)
                        Z[q] = ZN[q]
                        evaluate_into(Z[q], TT[q], gg[q], vv[q], vside, RR[q], aa[q], True, R_[q], Jn, W[q], D, P[q])
                        cnt[b, 1] += 1
                        jok[q, 0] = exact[q] = invert(Jn, H[q])
                        fresh[q] = False
                        phase[q] = _STEP if jok[q, 0] else _ALONE
                elif phase[q] == _STEP:
                    norm = maxabs(R_[q])
                    if not np.isfinite(norm) or its[q] >= 16:
                        phase[q] = _ALONE
                        continue
                    if norm <= tol:
                        if fresh[q]:  # the group's next march overwrites M
                            export(M, q, W[q])
                            fresh[q] = False
                        if Z[q, 1] < 0.0:
                            phase[q] = _ALONE
                            continue
                        _finish(q, b, w, Z, R_, H, jok, TT, ant_targets, vv, vside, RR, W, ht, hz, nh, s_idx, s_wt, L,
                                points, status, tension, xy, STEP, stopped, iters, iters_w)
                        wq[q] += 1
                        phase[q] = _BEGIN
                        continue
                    while phase[q] == _STEP:
                        if not jok[q, 0]:  # an exact Jacobian at Z (this lane alone)
                            evaluate_into(Z[q], TT[q], gg[q], vv[q], vside, RR[q], aa[q], True, R_[q], Jn, W[q], D,
                                          P[q])
                            cnt[b, 1] += 1
                            fresh[q] = False
                            jok[q, 0] = exact[q] = invert(Jn, H[q])
                            norm = maxabs(R_[q])
                            if not jok[q, 0] or not np.isfinite(norm):
                                phase[q] = _ALONE
                                break
                        if newton_step(H[q], R_[q], STEP[q]):
                            break
                        if exact[q]:
                            phase[q] = _ALONE
                        jok[q, 0] = False
                    if phase[q] != _STEP:
                        continue
                    limit_step(Z[q], STEP[q])
                    norms[q] = norm
                    tries[q] = 9 if exact[q] else 1
                    its[q] += 1
                    iters_w[q] += 1
                    phase[q] = _MOVE
                elif phase[q] == _MOVE:
                    for i in range(n):
                        ZN[q, i] = Z[q, i] + STEP[q, i]
                    phase[q] = _TRIAL
                else:  # _ALONE: Newton with line search from the last state, else 2, 4, 8 and 16 sub-steps
                    ok, it = _alone(Z[q], ZL[q], ht[q, (nh[q] - 1) % _RING], TT[q], ht[q], hz[q], nh[q], gg[q], vv[q],
                                    vside, RR[q], aa[q], tol, refresh, H[q], Hsave[q], jsave[q], jok[q], R_[q], RN[q],
                                    W[q], D, P[q], STEP[q], ZN[q], Jn, V, cnt[b])
                    iters_w[q] += it
                    if ok:
                        _finish(q, b, w, Z, R_, H, jok, TT, ant_targets, vv, vside, RR, W, ht, hz, nh, s_idx, s_wt, L,
                                points, status, tension, xy, STEP, stopped, iters, iters_w)
                    else:
                        status[b, w] = NO_CONVERGENCE
                        iters[b, w] = iters_w[q]
                        stopped[q] = True
                    wq[q] += 1
                    phase[q] = _BEGIN
            if phase[q] != _DONE:
                act[q] = True
                nl += 1
        if nl == 0:
            return
        residual_group(ZN, TT, RR, vv, vside, act, M, IM, P, RN)
        for q in range(G):
            b = idx[q]
            cnt[b, 3] += 1
            if not act[q]:
                continue
            cnt[b, 0] += 1
            nn = maxabs(RN[q])
            if phase[q] == _PREDICTOR or np.isfinite(nn) and (nn < norms[q] or nn <= tol):
                if phase[q] == _TRIAL and (nn > max(refresh * norms[q], tol) or not broyden(H[q], STEP[q], RN[q], R_[q], V)):
                    jok[q, 0] = False
                exact[q] = exact[q] and phase[q] == _PREDICTOR
                Z[q] = ZN[q]
                R_[q] = RN[q]
                fresh[q] = True
                phase[q] = _STEP
            else:
                fresh[q] = False
                tries[q] -= 1
                phase[q] = _STEP
                if tries[q] > 0:
                    for i in range(n):
                        STEP[q, i] *= 0.5
                    phase[q] = _MOVE
                elif exact[q]:
                    phase[q] = _ALONE
                else:
                    jok[q, 0] = False


@njit(cache=True)
def _finish(q, b, w, Z, R_, H, jok, TT, ant_targets, vv, vside, RR, W, ht, hz, nh, s_idx, s_wt, L, points, status,
            tension, xy, STEP, stopped, iters, iters_w):
    """Lane q has converged at winding w: the checks, its outputs and history (:func:`_accept`)."""
    code = _accept(w, Z[q], R_[q], H[q], jok[q], TT[q], ant_targets[b, w], vv[q], vside, RR[q], W[q], ht[q], hz[q],
                   nh[q], s_idx[b], s_wt[b], L[b], points[b], tension[b], xy[b], STEP[q])
    status[b, w] = code
    iters[b, w] = iters_w[q]
    if code == OK:
        nh[q] += 1
    else:
        stopped[q] = True


@njit(cache=True)
def sweep_many(z0, t0, targets, ant_targets, g, vst, vside, R, a2, tol, refresh, s_idx, s_wt, L,
               points, status, tension, iters, xy, cnt, lanes=LANES):
    """Every design b of a batch (batch on the first axis of every array) wound through targets[b].

    Fills points (B, W, M, 2) mm, status (B, W), tension T R L / EI... as z_1 (B, W), iterations
    (B, W), the work cnt (B, 4): residuals, Jacobians, residuals evaluated alone (of the first
    count, those not marched with the group) and the group's lockstep marches, and, if ``xy`` has W rows, the
    station positions (B, W, K + 1, 2) mm.
    """
    nb = z0.shape[0]
    lanes = max(1, min(lanes, NL))
    for start in range(0, nb, lanes):
        _sweep_group(np.arange(start, min(nb, start + lanes)), z0, t0, targets, ant_targets, g, vst, vside, R, a2,
                     tol, refresh, s_idx, s_wt, L, points, status, tension, iters, xy, cnt)
