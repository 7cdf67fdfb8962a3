"""Compiled walk of the batched friction sweeps with reversals (`cr_design.models.batch.hysteresis`).

Every design of a batch is walked through its windings in one compiled call, step for step as
`cr_design.models.reduced.hysteresis.sweep` takes them: each step's direction from the change of
|w|; the first winding of a run (and any after a change of the taut tendon or the straight rod)
on the slip branch of its direction, ramped from the straight rod in steps of at most RAMP_MM
(resumed from the furthest state of an earlier ramp of the same branch below |w|); at a reversal
the tendon sticks at every guide (the length beyond each guide frozen); each step solved in the
current guide modes (`settle`: a stuck guide past its bound slips, the worst first), its
predictor the Lagrange extrapolation through the last states of one mode set (at most DEGREE + 1);
a failed step retried in halvings of the winding step (at most MAX_HALVINGS).

The halvings of a failed step re-solve from the last state (or from a state reached from it by
earlier halvings of the same step) with a fresh Jacobian, so such a solve is a function of its
start, its winding and the guide modes alone: while the last state and its modes stay (a run of
failed windings past the design's reach, each retried in halvings toward the same state), each
one is solved once and then taken from a table with every output that later steps read
(the state, the modes, the inverse Jacobian, the geometry; `cr_design.models.batch.path_memo`):
the same results as solving it again.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from cr_design.models.batch.friction_kernel import evaluate_into, work
from cr_design.models.batch.friction_sweep import check, newton, newton_work
from cr_design.models.batch.gravity import settle_one
from cr_design.models.batch.newton import NEGATIVE_TENSION, NO_CONVERGENCE, OK
from cr_design.models.batch.path_memo import memo_clear, memo_find, memo_put, memo_tables, memo_take
from cr_design.models.reduced.hysteresis import MAX_HALVINGS, SLIP_TOL

RAMP_MM = 2.0  # the largest winding step on the way from the straight rod to a run's first winding
DEGREE = 4  # the predictor's largest degree (through the last states solved in the same guide modes)
MEMO = 64  # halving solves remembered per last state (a run of failures needs a few dozen; 0: none)


@njit(cache=True)
def settle(z, t, t_other, g, gc, vst, vside, R, a2, gw, mu, signs, stuck, beyond, tol, refresh, H, jok, r, W, D, cnt,
           wk, nk, ik=0.0):
    """Solve at target t with the guide modes (signs, stuck: 1.0 where stuck, beyond); where a
    stuck guide's log tension ratio passes +-mu_g phi_g by more than SLIP_TOL, the worst one slips
    (signs and stuck are updated in place) and the step is solved again. gw: the weights beyond
    each interval (2, K + 1); mu: each guide's coefficient (V - 1,); ik: EI / (k L^3) of a spring
    tendon (0: inextensible). A status code; z, W the state."""
    n = z.shape[0]
    nv = (n - 1) // 2
    cg = np.empty(max(nv - 1, 0))
    for _ in range(nv):
        for gi in range(nv - 1):
            cg[gi] = signs[gi] * mu[gi]
        conv, its = newton(z, t, g, gc, vst, vside, R, a2, gw, cg, stuck, beyond, tol, refresh, H, jok, r, W, D, cnt,
                           wk, nk, ik)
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


@njit(cache=True)
def _solve(z, w, signs, stuck, beyond, g, gc, vst, side0, R, a2, gw, L, l0, mu, tol, refresh, H, jok, r, W, D, cnt,
           wk, nk, sides, ik):
    """`settle` at winding w (the taut tendon's sides from the sign of w)."""
    sw = np.sign(w)
    for v in range(side0.shape[0]):
        sides[v] = sw * side0[v]
    return settle(z, (l0 - abs(w)) / L, (l0 + abs(w)) / L, g, gc, vst, sides, R, a2, gw, mu, signs, stuck, beyond,
                  tol, refresh, H, jok, r, W, D, cnt, wk, nk, ik)


@njit(cache=True)
def _predict(hw, hz, nh, w, z):
    """z = the Lagrange extrapolation to w through the nh states (hw, hz) (distinct windings)."""
    z[:] = 0.0
    for i in range(nh):
        c = 1.0
        for k in range(nh):
            if k != i:
                c *= (w - hw[k]) / (hw[i] - hw[k])
        for q in range(z.shape[0]):
            z[q] += c * hz[i, q]


@njit(cache=True)
def walk(z0, rows, first_sign, g, gc, vst, side0, R, a2, gw, L, l0, mu, tol, refresh, s_mm, sample, scale, points,
         status, tension, stuck_out, cnt, ramp_cap, ik, grav, memo_rows=MEMO):
    """Every design b walked through rows[b] (`cr_design.models.batch.hysteresis.sweep_path`).

    Args:
        z0: straight starts per taut tendon (main: 1, antagonist: 0), shape (2, B, n).
        rows: windings, shape (B, W), mm. first_sign: the first step's slip law (-1 wind, +1 release).
        g, gc: (B, K). vst: (B, V + 1). side0: the main tendon's sides (V + 1,). R, a2, L, l0, ik
            (spring compliances, 0: inextensible): (B,). gw: the weights beyond each interval
            (B, 2, K + 1). mu: each guide's coefficient (B, V - 1). grav: under gravity (each ramp
            from w = 0 starts at the rod settled under its weight, `cr_design.models.batch.gravity`). s_mm: stations' arc lengths (B, K + 1), mm. sample: sample arc lengths (M,), mm.
        scale: piece tension per tau, N (B,). ramp_cap: rows of each ramp table. memo_rows: of the
            table of halving solves (0: none; the same results, solved again).
        points (B, W, M, 2), status (B, W), tension (B, W, V), stuck_out (B, W, V - 1), cnt (B, 2): filled.
    """
    nb, nw = rows.shape
    n = z0.shape[2]
    nv = (n - 1) // 2
    ng = max(nv - 1, 0)
    K = g.shape[1]
    H, jok, r = np.zeros((n, n)), np.zeros(1, dtype=np.bool_), np.zeros(n)
    W, D = np.zeros((6, K + 1)), np.zeros((6, K + 1, n))
    c2 = np.zeros(2, dtype=np.int64)
    wk, nk = work(n), newton_work(n)
    sides = np.zeros(side0.shape[0])
    z, zn, cur, zi = np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n)
    signs, stuck, beyond = np.zeros(ng), np.zeros(ng), np.zeros(ng)
    sg, st, msg, mst = np.zeros(ng), np.zeros(ng), np.zeros(ng), np.zeros(ng)
    hw, hz = np.zeros(DEGREE + 2), np.zeros((DEGREE + 2, n))
    rw, rz, rn = np.zeros((4, ramp_cap)), np.zeros((4, ramp_cap, n)), np.zeros(4, dtype=np.int64)
    memo = memo_tables(n, ng, K, memo_rows)
    for b in range(nb):
        gb, gcb, vb, Rb, ab, Lb, lb, mb = g[b], gc[b], vst[b], R[b], a2[b], L[b], l0[b], mu[b]
        gwb, ikb = gw[b], ik[b]
        H[:] = 0.0
        jok[0] = False
        W[:] = 0.0
        c2[:] = 0
        rn[:] = 0
        has = False  # a state z (else None: start afresh)
        nh = 0
        prev_w, prev_dir = 0.0, first_sign
        memo_clear(memo)
        for i in range(nw):
            w = rows[b, i]
            step_dir = first_sign if i == 0 else (-1.0 if abs(w) > abs(prev_w) else
                                                  1.0 if abs(w) < abs(prev_w) else prev_dir)
            if has and np.sign(w) != np.sign(hw[nh - 1]):
                has = False
            code = OK
            if w == 0.0:
                has = False
                for m in range(sample.shape[0]):
                    points[b, i, m, 0], points[b, i, m, 1] = sample[m], 0.0
                tension[b, i] = 0.0
            elif not has:
                code = _slip_branch(w, step_dir, b, z0, zn, rw, rz, rn, gb, gcb, vb, side0, Rb, ab, gwb, Lb, lb, mb,
                                    tol, refresh, H, jok, r, W, D, c2, wk, nk, sides, zi, ikb, grav)
                if code == OK:
                    has = True
                    z[:] = zn
                    hw[0], hz[0] = w, zn
                    nh = 1
                    signs[:] = step_dir
                    stuck[:] = 0.0
                    beyond[:] = 0.0
                    memo_clear(memo)
            else:
                if step_dir != prev_dir:  # a reversal: the tendon sticks at every guide
                    stuck[:] = 1.0
                    _beyond(z, hw[nh - 1], gb, gcb, vb, side0, Rb, ab, gwb, Lb, lb, r, H, W, D, wk, sides, beyond)
                    hw[0], hz[0] = hw[nh - 1], hz[nh - 1]
                    nh = 1
                    jok[0] = False  # another system: its Jacobian
                    memo_clear(memo)
                code = _advance(w, z, hw, hz, nh, signs, stuck, beyond, zn, cur, zi, sg, st, msg, mst, memo, gb, gcb,
                                vb, side0, Rb, ab, gwb, Lb, lb, mb, tol, refresh, H, jok, r, W, D, c2, wk, nk, sides,
                                ikb)
                if code == OK:
                    same = True
                    for gi in range(ng):
                        same = same and sg[gi] == signs[gi] and st[gi] == stuck[gi]
                    z[:] = zn
                    signs[:] = sg
                    stuck[:] = st
                    if not same:  # one mode set: the history starts at the last state
                        hw[0], hz[0] = hw[nh - 1], hz[nh - 1]
                        nh = 1
                    elif nh > DEGREE:
                        for k in range(DEGREE):
                            hw[k], hz[k] = hw[nh - DEGREE + k], hz[nh - DEGREE + k]
                        nh = DEGREE
                    hw[nh], hz[nh] = w, zn
                    nh += 1
                    memo_clear(memo)
                    for gi in range(ng):
                        stuck_out[b, i, gi] = st[gi] > 0.0
            status[b, i] = code
            if code == OK and w != 0.0:
                _record(b, i, zn, W, s_mm[b], sample, Lb, scale[b], points, tension)
            prev_w, prev_dir = w, step_dir
        cnt[b] = c2


@njit(cache=True)
def _record(b, i, z, W, sb, sample, L, scale, points, tension):
    """The outputs of an accepted winding: the centreline at the sample arc lengths (as
    ``np.interp(sample, sb, W[4] L)``, the same operations) and the piece tensions."""
    nv = (z.shape[0] - 1) // 2
    for v in range(nv):
        tension[b, i, v] = z[1 + v] * scale
    last = sb.shape[0] - 1
    for q in range(2):
        row = W[4 + q]
        for m in range(sample.shape[0]):
            x = sample[m]
            if x < sb[0]:
                val = row[0] * L
            elif x >= sb[last]:
                val = row[last] * L
            else:
                j = np.searchsorted(sb, x, side="right") - 1
                fj = row[j] * L
                if sb[j] == x:
                    val = fj
                else:
                    fj1 = row[j + 1] * L
                    slope = (fj1 - fj) / (sb[j + 1] - sb[j])
                    val = slope * (x - sb[j]) + fj
            points[b, i, m, q] = val


@njit(cache=True)
def _beyond(z, w, g, gc, vst, side0, R, a2, gw, L, l0, r, H, W, D, wk, sides, out):
    """The length of the taut tendon beyond each guide at state z (scaled by L), into out."""
    nv = (z.shape[0] - 1) // 2
    sw = np.sign(w)
    for v in range(side0.shape[0]):
        sides[v] = sw * side0[v]
    zero = np.zeros(max(nv - 1, 0))
    evaluate_into(z, (l0 - abs(w)) / L, g, gc, vst, sides, R, a2, gw, zero, zero, zero, False, r, H, W, D, wk)
    pieces = wk[0][7]
    acc = 0.0
    for j in range(nv - 1, 0, -1):
        acc = pieces[j] if j == nv - 1 else acc + pieces[j]
        out[j - 1] = acc


@njit(cache=True)
def _slip_branch(w, sign, b, z0, zn, rw, rz, rn, g, gc, vst, side0, R, a2, gw, L, l0, mu, tol, refresh, H, jok, r, W,
                 D, cnt, wk, nk, sides, zb, ik, grav):
    """The slip branch ``sign`` at w into zn, from the straight rod in steps of at most RAMP_MM
    (resumed from the furthest state of an earlier ramp of the same branch below |w|: a slip
    branch does not depend on the path that reached it); the ramp tables (rw, rz, rn: windings,
    states, counts per taut tendon and branch) grow. A status code."""
    n = zn.shape[0]
    ng = max((n - 1) // 2 - 1, 0)
    key = (2 if w > 0.0 else 0) + (1 if sign > 0.0 else 0)
    m = 0
    while m < rn[key] and abs(rw[key, m]) <= abs(w):
        m += 1
    nhist = min(m, 2)
    if m > 0:
        w_from = rw[key, m - 1]
        zn[:] = rz[key, m - 1]
    else:
        w_from = 0.0
        zn[:] = z0[1 if w > 0.0 else 0, b]
        if grav:  # the rod settled under its weight at w = 0 on this branch with this tendon taut
            sw = np.sign(w)
            for v in range(side0.shape[0]):
                sides[v] = sw * side0[v]
            if settle_one(True, zn, l0 / L, g, gc, vst, sides, R, a2, gw, sign * mu, tol, cnt, ik) != OK:
                return NEGATIVE_TENSION
    signs, stuck, beyond = np.full(ng, sign), np.zeros(ng), np.zeros(ng)
    if w_from == w:
        return _solve(zn, w, signs, stuck, beyond, g, gc, vst, side0, R, a2, gw, L, l0, mu, tol, refresh, H, jok, r,
                      W, D, cnt, wk, nk, sides, ik)
    jok[0] = False
    wa, wb = 0.0, 0.0
    za = np.zeros(n)
    if nhist == 2:
        wa, wb = rw[key, m - 2], rw[key, m - 1]
        za[:] = rz[key, m - 2]
        zb[:] = rz[key, m - 1]
    steps = int(np.ceil(abs(w - w_from) / RAMP_MM))
    for k in range(1, steps + 1):
        wi = w_from + (w - w_from) * k / steps
        if nhist == 2:
            c = (wi - wb) / (wb - wa)
            for q in range(n):
                zn[q] = zb[q] + c * (zb[q] - za[q])
        code = _solve(zn, wi, signs, stuck, beyond, g, gc, vst, side0, R, a2, gw, L, l0, mu, tol, refresh, H, jok, r,
                      W, D, cnt, wk, nk, sides, ik)
        if code != OK:
            return code
        wa = wb
        za[:] = zb
        wb = wi
        zb[:] = zn
        nhist = min(nhist + 1, 2)
        if rn[key] == 0 or abs(wi) > abs(rw[key, rn[key] - 1]):
            if rn[key] < rw.shape[1]:
                rw[key, rn[key]] = wi
                rz[key, rn[key]] = zn
                rn[key] += 1
    return OK


@njit(cache=True)
def _advance(w, z, hw, hz, nh, signs, stuck, beyond, zn, cur, zi, sg, st, msg, mst, memo, g, gc, vst, side0, R, a2, gw,
             L, l0, mu, tol, refresh, H, jok, r, W, D, cnt, wk, nk, sides, ik):
    """One step from the last state z to w in the current modes (signs, stuck) into zn and (sg, st);
    on failure in halvings of the step (`cr_design.models.reduced.hysteresis._advance`), each
    halving's solve taken from ``memo`` where it was solved before from the same state. A status code."""
    distinct = True
    for i in range(nh):
        for k in range(i):
            distinct = distinct and hw[i] != hw[k]
    if distinct:
        _predict(hw, hz, nh, w, zn)
    else:
        zn[:] = z
    sg[:] = signs
    st[:] = stuck
    code = _solve(zn, w, sg, st, beyond, g, gc, vst, side0, R, a2, gw, L, l0, mu, tol, refresh, H, jok, r, W, D, cnt,
                  wk, nk, sides, ik)
    w_last = hw[nh - 1]
    if code == OK or abs(w - w_last) < 1e-9:
        return code
    done = w_last
    cur[:] = z
    msg[:] = signs
    mst[:] = stuck
    parent = -1  # the memo's entry of cur (-1: the last state)
    step = 0.5 * (w - done)
    halvings = 1
    while halvings <= MAX_HALVINGS:
        wi = w if abs(w - (done + step)) < 1e-12 else done + step
        zi[:] = cur
        sg[:] = msg
        st[:] = mst
        e = memo_find(memo, parent, wi)
        if e >= 0:
            code = memo_take(memo, e, zi, sg, st, H, jok, W)
        else:
            jok[0] = False
            code = _solve(zi, wi, sg, st, beyond, g, gc, vst, side0, R, a2, gw, L, l0, mu, tol, refresh, H, jok, r, W,
                          D, cnt, wk, nk, sides, ik)
            e = memo_put(memo, parent, wi, code, zi, sg, st, H, jok, W)
        if code != OK:
            step *= 0.5
            halvings += 1
            continue
        done = wi
        cur[:] = zi
        msg[:] = sg
        mst[:] = st
        parent = e
        if wi == w:
            zn[:] = zi
            return OK
        step = w - done if abs(step) >= abs(w - done) else step
    return code
