"""Compiled continuation of the batched friction solver in groups of lanes (the fast path).

The lane scheme of `cr_design.models.batch.sweep_kernel.sweep_many` (each march of a group
evaluates the residual that each of its `cr_design.models.batch.lanes.NL` lanes needs next:
the predictor of its next winding or the trial point of its Newton step; Jacobians one design at a
time) on the friction shooting system of a slip branch
(`cr_design.models.batch.lanes.residual_group_friction`,
`cr_design.models.batch.friction_kernel.evaluate_into`), with the predictor, the checks and
the outputs of `cr_design.models.batch.friction_sweep` (the one-design-at-a-time reference
of the same continuation): every piece's tension must stay >= 0, the history starts afresh where
a turn changes sign.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from cr_design.models.batch.friction_kernel import evaluate_into, work
from cr_design.models.batch.friction_sweep import check, kinked, limit, record
from cr_design.models.batch.sweep_kernel import LEVELS, RING, lagrange
from cr_design.models.batch.kernel import invert
from cr_design.models.batch.lanes import NL, ROW, export, lane_loads, lane_setup, residual_group_friction
from cr_design.models.batch.newton import NO_CONVERGENCE, OK, PAST, broyden, maxabs, newton_step

# what a lane of a group does next (as in sweep_kernel): start its next winding, start a part of it,
# a Newton step from Z, march Z + STEP, give up the level, or wait for the march of its predictor or trial point
_BEGIN, _PART, _STEP, _MOVE, _FAIL, _PREDICTOR, _TRIAL, _DONE = 0, 1, 2, 3, 4, 5, 6, 7


@njit(cache=True, inline="always")
def _slack(z, nv):
    """Whether a piece's tension is negative."""
    for v in range(nv):
        if z[1 + v] < 0.0:
            return True
    return False


@njit(cache=True)
def sweep_lanes(z0, t0, targets, ant_targets, g, gc, vst, vside, R, a2, gw, cg, tol, refresh, s_idx, s_wt, L,
                points, status, tension, iters, xy, cnt, marches, lanes=NL, ik=None):
    """Every design b of a batch wound from straight (z0[b] at t0[b]) through targets[b] (the taut
    tendon's length / L, decreasing) on the slip branch of the guide laws cg[b] (V - 1,).

    The arrays as in `cr_design.models.batch.friction_sweep.sweep_slip` (gw: the weights, (B, 2, K + 1); vside: each design's
    taut tendon's sides, ant_targets: the slack tendon's lengths / L), and marches[0]: the marches of
    the group of lanes, ik (B,): each design's EI / (k L^3) of a spring tendon (None: inextensible).
    The designs take ``lanes`` (<= NL) lanes in turn; every lane goes through
    its windings at its own pace.
    """
    nb, n, K, nw = z0.shape[0], z0.shape[1], g.shape[1], targets.shape[1]
    G = max(1, min(lanes, NL))
    gg, vv, RR, aa = np.zeros((NL, K)), np.zeros((NL, vst.shape[1]), dtype=np.int64), np.ones(NL), np.zeros(NL)
    gk, kk = np.zeros((NL, K)), np.zeros(NL)
    nv = (n - 1) // 2
    ss, cc = np.zeros((NL, vst.shape[1])), np.zeros((NL, max(nv - 1, 0)))
    zero = np.zeros(max(nv - 1, 0))
    wk = work(n)
    M, IM = np.zeros((K + 1) * ROW), np.zeros((NL, K + 1), dtype=np.int64)
    for q in range(NL):  # the lanes never marched: the first design's stations
        lane_setup(q, g[0], gc[0], vst[0], vside[0], R[0], a2[0], M, IM)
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
                    gg[q], vv[q], ss[q], cc[q], RR[q], aa[q] = g[b], vst[b], vside[b], cg[b], R[b], a2[b]
                    gk[q] = gc[b]
                    kk[q] = 0.0 if ik is None else ik[b]
                    lane_setup(q, gg[q], gk[q], vv[q], ss[q], RR[q], aa[q], M, IM)
                    lane_loads(q, gw[b], M)
                    Z[q] = z0[b]
                    evaluate_into(Z[q], t0[b], gg[q], gk[q], vv[q], ss[q], RR[q], aa[q], gw[b], cc[q], zero, zero, True,
                                  R_[q], Jn,
                                  W[q], D, wk, kk[q])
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
                                evaluate_into(Z[q], TT[q] - (t_end - t_last) / parts, gg[q], gk[q], vv[q], ss[q],
                                              RR[q], aa[q], gw[b],
                                              cc[q], zero, zero, True, R_[q], Jn, W[q], D, wk, kk[q])
                                cnt[b, 1] += 1
                                jok[q, 0] = invert(Jn, H[q])
                            dt = (t_end - t_last) / parts if jok[q, 0] else 0.0
                            for i in range(n):
                                ZN[q, i] = Z[q, i] + dt * H[q, i, nv + 1]
                        if not jok[q, 0]:  # an exact Jacobian at the predictor (this lane alone)
                            Z[q] = ZN[q]
                            evaluate_into(Z[q], TT[q], gg[q], gk[q], vv[q], ss[q], RR[q], aa[q], gw[b], cc[q], zero, zero,
                                          True,
                                          R_[q], Jn, W[q], D, wk, kk[q])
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
                            if _slack(Z[q], nv):
                                phase[q] = _FAIL
                                continue
                            if part[q] < 1 << level[q]:
                                part[q] += 1
                                phase[q] = _PART
                                continue
                            if fresh[q]:  # the group's next march overwrites M
                                export(M, q, W[q])
                                fresh[q] = False
                            _finish(q, b, w, Z, R_, H, jok, TT, ant_targets, vv, ss, RR, W, gg, gk, ht, hz, nh,
                                    s_idx, s_wt,
                                    L, points, status, tension, xy, STEP, stopped, iters, iters_w, tol)
                            wq[q] += 1
                            phase[q] = _BEGIN
                            continue
                        while phase[q] == _STEP:
                            if not jok[q, 0]:  # an exact Jacobian at Z (this lane alone)
                                evaluate_into(Z[q], TT[q], gg[q], gk[q], vv[q], ss[q], RR[q], aa[q], gw[b], cc[q], zero, zero,
                                              True, R_[q], Jn, W[q], D, wk, kk[q])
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
                        limit(Z[q], STEP[q], nv)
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
        residual_group_friction(ZN, TT, RR, vv, ss, act, M, IM, P, RN, cc, kk)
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
def _finish(q, b, w, Z, R_, H, jok, TT, others, vv, ss, RR, W, gg, gk, ht, hz, nh, s_idx, s_wt, L, points, status,
            tension, xy, STEP, stopped, iters, iters_w, tol):
    """Lane q has converged at winding w: the checks, its outputs and history."""
    nv = (Z.shape[1] - 1) // 2
    code = check(Z[q], others[b, w], vv[q], ss[q], RR[q], W[q], tol, gg[q, 0] - gk[q, 0])
    status[b, w] = code
    iters[b, w] = iters_w[q]
    if code != OK:
        stopped[q] = True
        return
    if kinked(Z[q], hz[q, (nh[q] - 1) % RING], nv):
        nh[q] = 0
    record(b, w, Z[q], R_[q], H[q], jok[q], TT[q], ht[q], hz[q], nh[q], STEP[q], W[q], s_idx[b], s_wt[b], L[b], RR[q],
           points, tension, xy)
    nh[q] += 1
