"""Compiled w-continuation of the batched solver: every design of a batch wound from straight.

The designs are wound in groups of `LANES` (the loop over the batch is compiled too, so a
batch costs one call): from the straight rod, each requested winding is reached by a predictor
(the tangent dz/dt = J^-1 e_V+2 for the first steps, then Lagrange extrapolation through the
last converged states, each stored after one further, unverified quasi-Newton step so that the
extrapolation, which amplifies their errors about 2^degree times, starts from states well inside
the tolerance) and Newton's method (Broyden updates of the inverse Jacobian, `cr_design.models.batch.newton`;
an exact Jacobian after a slow or failed step; a failed step with an exact Jacobian halved up to
8 times).

Every residual of a group is evaluated by one march of all its lanes
(`cr_design.models.batch.lanes.residual_group`, vectorized over the lanes); the Jacobians
one design at a time (`cr_design.models.batch.kernel.evaluate`). The lanes do not wait for
each other: each march evaluates the point that each lane needs next (the predictor of its next
winding or the trial point of its Newton step). A design whose Newton fails takes that winding
again from its last state in 2, 4, 8 and 16 sub-steps (their residuals marched with the group
too). A converged state passes the single-design model's checks
(tension >= 0, the antagonist no longer than l0 + w, no tendon piece reversed) or the design
stops there: every larger winding is past its reach (status PAST).
"""
from __future__ import annotations

import numpy as np
from numba import njit

from cr_design.models.batch.kernel import evaluate_into, invert
from cr_design.models.batch.lanes import NL, ROW, export, lane_loads, lane_setup, residual_group
from cr_design.models.batch.newton import (NO_CONVERGENCE, OK, PAST, STATUS, broyden, check, limit_step, maxabs,
                                           newton_step)

__all__ = ["OK", "PAST", "REFRESH", "STATUS", "LANES", "sweep_many"]

REFRESH = 0.3
"""Default: a step that reduces max |r| by less than this factor (and not below the tolerance) makes the
next one take the exact Jacobian."""
LANES = NL
"""Designs wound together (one group: the lanes of `cr_design.models.batch.lanes.residual_group`)."""
RING = 9  # converged states kept; the predictor extrapolates through up to RING - 1 of them (degree 7:
#            on refined states the residual after a 1 mm step is ~1e-9, against 2e-5 with degree 3)


@njit(cache=True)
def lagrange(t, ht, hz, nh, z):
    """z = the Lagrange extrapolation to t through the last min(nh, RING - 1) states of the ring."""
    m = min(nh, RING - 1)
    n = z.shape[0]
    z[:] = 0.0
    for i in range(m):
        ti = ht[(nh - 1 - i) % RING]
        c = 1.0
        for k in range(m):
            if k != i:
                tk = ht[(nh - 1 - k) % RING]
                c *= (t - tk) / (ti - tk)
        for q in range(n):
            z[q] += c * hz[(nh - 1 - i) % RING, q]


@njit(cache=True)
def _accept(w, z, r, H, jok, t_end, t_ant, vst, vside, R, W, b0, ht, hz, nh, s_idx, s_wt, L, points, tension, xy, step):
    """Checks of a converged winding w; if accepted, its outputs and the history. The status code."""
    code = check(z, t_ant, vst, vside, R, W, b0)
    if code != OK:
        return code
    n = z.shape[0]
    ht[nh % RING] = t_end
    hz[nh % RING] = z
    if jok[0]:  # one more (unverified) step for the history: the predictor amplifies its errors
        if newton_step(H, r, step) and maxabs(step) < 1e-6:
            for i in range(n):
                hz[nh % RING, i] += step[i]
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


# what a lane of a group does next: start its next winding, start a part of it (a sub-step), a Newton
# step from Z (R_ = r(Z)), march Z + STEP (a new or a halved step), give up the level (more sub-steps),
# or wait for the march of its predictor or of its trial point
_BEGIN, _PART, _STEP, _MOVE, _FAIL, _PREDICTOR, _TRIAL, _DONE = 0, 1, 2, 3, 4, 5, 6, 7
LEVELS = 5  # a winding in 1 step, else in 2, 4, 8 and 16 sub-steps from the last state


@njit(cache=True)
def sweep_many(z0, t0, targets, ant_targets, g, gc, vst, vside, R, a2, gw, tol, refresh, s_idx, s_wt, L,
               points, status, tension, iters, xy, cnt, marches, lanes=LANES, ik=None):
    """Every design b of a batch (batch on the first axis of every array) wound from straight
    through targets[b] (decreasing).

    gw: gravity, the weights beyond each interval (B, 2, K + 1) (zeros without;
    `cr_design.models.batch.chain.Chain.loads`), z0 the equilibria at t0 (under gravity: settled,
    `cr_design.models.batch.gravity`). Fills points (B, W, M, 2) mm, status (B, W), tension T R L / EI... as z_1 (B, W), iterations
    (B, W), the residuals and Jacobians (evaluated for the design alone) cnt (B, 2), the marches of
    the group of lanes marches[0] and, if ``xy`` has W rows, the station positions (B, W, K + 1, 2)
    mm; ``ik`` (B,): each design's EI / (k L^3) of a spring tendon (None: inextensible;
    `cr_design.models.batch.kernel.evaluate`). The designs take ``lanes`` (<= LANES) lanes in turn: a lane that is done with its design
    takes the next one. Every lane goes through its windings at its own pace: each march of the
    group evaluates the point that each lane waits for (the predictor of its next winding or
    sub-step, or the trial point of its Newton step), so that a lane that needs more iterations
    holds up no other.
    """
    nb, n, K, nw = z0.shape[0], z0.shape[1], g.shape[1], targets.shape[1]
    G = max(1, min(lanes, NL))
    gg, vv, RR, aa = np.zeros((NL, K)), np.zeros((NL, vst.shape[1]), dtype=np.int64), np.ones(NL), np.zeros(NL)
    cc, kk = np.zeros((NL, K)), np.zeros(NL)
    M, IM = np.zeros((K + 1) * ROW), np.zeros((NL, K + 1), dtype=np.int64)
    for q in range(NL):  # the lanes never marched: the first design's stations
        lane_setup(q, g[0], gc[0], vst[0], vside, R[0], a2[0], M, IM)
    act, fresh, exact = np.zeros(NL, dtype=np.bool_), np.zeros(NL, dtype=np.bool_), np.zeros(NL, dtype=np.bool_)
    W, P, D = np.zeros((NL, 6, K + 1)), np.zeros((NL, 6, n)), np.zeros((6, K + 1, n))
    H, Hsave, Jn, V = np.zeros((NL, n, n)), np.zeros((NL, n, n)), np.zeros((n, n)), np.zeros((2, n))
    Z, ZN, ZL, R_, RN, STEP = (np.zeros((NL, n)), np.zeros((NL, n)), np.zeros((NL, n)), np.zeros((NL, n)),
                               np.zeros((NL, n)), np.zeros((NL, n)))
    jok = np.zeros((NL, 1), dtype=np.bool_)  # whether H[q] is (an update of) the inverse Jacobian at lane q's state
    jsave, stopped = np.zeros(NL, dtype=np.bool_), np.zeros(NL, dtype=np.bool_)
    ht, hz, nh = np.zeros((NL, RING)), np.zeros((NL, RING, n)), np.ones(NL, dtype=np.int64)
    TT, norms = np.zeros(NL), np.zeros(NL)
    LS = np.zeros((8, NL), dtype=np.int64)  # per lane: design, phase, winding, iterations (of this Newton, of the
    lane_b, phase, wq, its, iters_w, tries, level, part = LS[0], LS[1], LS[2], LS[3], LS[4], LS[5], LS[6], LS[7]
    phase[:] = _DONE  # winding), tries, level, part
    nxt = 0
    while True:
        nl = 0
        for q in range(G):
            act[q] = False
            while True:
                if phase[q] == _DONE:  # the lane takes the next design
                    if nxt == nb:
                        break
                    b = lane_b[q] = nxt
                    nxt += 1
                    gg[q], cc[q], vv[q], RR[q], aa[q] = g[b], gc[b], vst[b], R[b], a2[b]
                    kk[q] = 0.0 if ik is None else ik[b]
                    lane_setup(q, gg[q], cc[q], vv[q], vside, RR[q], aa[q], M, IM)
                    lane_loads(q, gw[b], M)
                    Z[q] = z0[b]
                    evaluate_into(Z[q], t0[b], gg[q], cc[q], vv[q], vside, RR[q], aa[q], gw[b], True, R_[q], Jn, W[q], D, P[q], kk[q])
                    jok[q, 0] = invert(Jn, H[q])
                    ht[q, 0] = t0[b]
                    hz[q, 0] = Z[q]
                    nh[q] = 1
                    stopped[q] = fresh[q] = False
                    wq[q] = 0
                    phase[q] = _BEGIN
                b = lane_b[q]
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
                        Z[q] = ZL[q] = hz[q, (nh[q] - 1) % RING]
                        Hsave[q] = H[q]
                        jsave[q] = jok[q, 0]
                        iters_w[q] = level[q] = 0
                        part[q] = 1
                        phase[q] = _PART
                    elif phase[q] == _PART:
                        t_last, t_end = ht[q, (nh[q] - 1) % RING], targets[b, w]
                        parts = 1 << level[q]
                        TT[q] = t_end if part[q] == parts else t_last + (t_end - t_last) * part[q] / parts
                        exact[q] = False
                        its[q] = 0
                        phase[q] = _PREDICTOR
                        if nh[q] >= 3 and level[q] == 0:
                            lagrange(TT[q], ht[q], hz[q], nh[q], ZN[q])
                        else:  # the tangent predictor dz/dt = J^-1 e_n, J at the last state
                            if not jok[q, 0]:
                                evaluate_into(Z[q], TT[q] - (t_end - t_last) / parts, gg[q], cc[q], vv[q], vside,
                                              RR[q], aa[q], gw[b],
                                              True, R_[q], Jn, W[q], D, P[q], kk[q])
                                cnt[b, 1] += 1
                                jok[q, 0] = invert(Jn, H[q])
                            dt = (t_end - t_last) / parts if jok[q, 0] else 0.0
                            for i in range(n):
                                ZN[q, i] = Z[q, i] + dt * H[q, i, n - 1]
                        if not jok[q, 0]:  # an exact Jacobian at the predictor (this lane alone)
                            Z[q] = ZN[q]
                            evaluate_into(Z[q], TT[q], gg[q], cc[q], vv[q], vside, RR[q], aa[q], gw[b], True, R_[q], Jn,
                                          W[q], D,
                                          P[q], kk[q])
                            cnt[b, 1] += 1
                            jok[q, 0] = exact[q] = invert(Jn, H[q])
                            fresh[q] = False
                            phase[q] = _STEP if jok[q, 0] else _FAIL
                    elif phase[q] == _STEP:
                        norm = maxabs(R_[q])
                        if not np.isfinite(norm) or its[q] >= 16:
                            phase[q] = _FAIL
                            continue
                        if norm <= tol:
                            if Z[q, 1] < 0.0:
                                phase[q] = _FAIL
                                continue
                            if part[q] < 1 << level[q]:
                                part[q] += 1
                                phase[q] = _PART
                                continue
                            if fresh[q]:  # the group's next march overwrites M
                                export(M, q, W[q])
                                fresh[q] = False
                            _finish(q, b, w, Z, R_, H, jok, TT, ant_targets, vv, vside, RR, W, gg, cc, ht, hz, nh,
                                    s_idx, s_wt,
                                    L, points, status, tension, xy, STEP, stopped, iters, iters_w)
                            wq[q] += 1
                            phase[q] = _BEGIN
                            continue
                        while phase[q] == _STEP:
                            if not jok[q, 0]:  # an exact Jacobian at Z (this lane alone)
                                evaluate_into(Z[q], TT[q], gg[q], cc[q], vv[q], vside, RR[q], aa[q], gw[b], True, R_[q], Jn,
                                              W[q], D,
                                              P[q], kk[q])
                                cnt[b, 1] += 1
                                fresh[q] = False
                                jok[q, 0] = exact[q] = invert(Jn, H[q])
                                norm = maxabs(R_[q])
                                if not jok[q, 0] or not np.isfinite(norm):
                                    phase[q] = _FAIL
                                    break
                            if newton_step(H[q], R_[q], STEP[q]):
                                break
                            if exact[q]:
                                phase[q] = _FAIL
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
                    else:  # _FAIL: the next level's sub-steps from the last state, else no convergence
                        level[q] += 1
                        if level[q] == LEVELS:
                            status[b, w] = NO_CONVERGENCE
                            iters[b, w] = iters_w[q]
                            stopped[q] = True
                            wq[q] += 1
                            phase[q] = _BEGIN
                            continue
                        Z[q] = ZL[q]
                        H[q] = Hsave[q]
                        jok[q, 0] = jsave[q]
                        part[q] = 1
                        phase[q] = _PART
                if phase[q] != _DONE:
                    break
            if phase[q] != _DONE:
                act[q] = True
                nl += 1
        if nl == 0:
            return
        residual_group(ZN, TT, RR, vv, vside, act, M, IM, P, RN, kk)
        marches[0] += 1
        for q in range(G):
            if not act[q]:
                continue
            b = lane_b[q]
            cnt[b, 0] += 1
            nn = maxabs(RN[q])
            if phase[q] == _PREDICTOR or np.isfinite(nn) and (nn < norms[q] or nn <= tol):
                if phase[q] == _TRIAL and (nn > max(refresh * norms[q], tol)
                                           or not broyden(H[q], STEP[q], RN[q], R_[q], V)):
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
                    phase[q] = _FAIL
                else:
                    jok[q, 0] = False


@njit(cache=True)
def _finish(q, b, w, Z, R_, H, jok, TT, ant_targets, vv, vside, RR, W, gg, cc, ht, hz, nh, s_idx, s_wt, L, points,
            status,
            tension, xy, STEP, stopped, iters, iters_w):
    """Lane q has converged at winding w: the checks, its outputs and history (`_accept`)."""
    code = _accept(w, Z[q], R_[q], H[q], jok[q], TT[q], ant_targets[b, w], vv[q], vside, RR[q], W[q],
                   gg[q, 0] - cc[q, 0], ht[q], hz[q],
                   nh[q], s_idx[b], s_wt[b], L[b], points[b], tension[b], xy[b], STEP[q])
    status[b, w] = code
    iters[b, w] = iters_w[q]
    if code == OK:
        nh[q] += 1
    else:
        stopped[q] = True
