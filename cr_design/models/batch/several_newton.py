"""Compiled solve of several tendons: Newton, continuation in the windings, the active set, a path of windings.

The equations are `cr_design.models.batch.several_kernel`'s. One equilibrium is found as the reduced
model's several-tendon solve finds it (`cr_design.models.reduced.several_solve`): continued from a
start state (the straight rod, or the last equilibrium of a path) to the asked windings in steps
that halve on a failed Newton run (down to 1/512 of the change), the first step predicted along the
tangent, the later ones by the secant, the active-set rule applied at every step (unlike the
reduced model, whose Newton keeps the start's taut set up to the end and leaves a failure to IPOPT); Newton with exact Jacobians, steps limited to 0.5 (a
tension's to max(0.5, |z|)) and halved on a growing max |r|. Then the active-set rule: a taut tendon
whose tension is below -`SLACK` goes slack, a slack one longer than its length goes taut, and the
state is solved again, at most 2 T + 1 times; an accepted state has no piece reversed (a piece
running backward along the disc it starts at: two guide holes met, past the reach).

`sweep_rows` solves a path of windings (rows), each from the last accepted state, retrying a failed
row from the straight rod when asked: with the tendons that its windings wind taut, as the reduced
model starts, and where Newton fails there (not past the reach), with every other taut set (two
tendons sharing their first pieces can have a second, spurious root with one pushing, to which
the first start may lead, and the active set then cycles).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from cr_design.models.batch.newton import maxabs
from cr_design.models.batch.several_kernel import evaluate_several

OK, NO_CONVERGENCE, ACTIVE_SET, REVERSED = 0, 1, 2, 3
#: Meaning of each status code of `sweep_rows`.
STATUS = ("ok", "newton: no convergence", "active set: the taut tendons did not settle",
          "tendon piece reversed (two guide holes met: past the reach)")
#: Slack of the active-set rule (scaled tensions and lengths), the reduced model's.
SLACK = 1e-9
#: Smallest continuation step (a fraction of the change of the windings), the reduced model's.
MIN_STEP = 1.0 / 512
#: Newton iterations of one run.
MAX_ITER = 40


@njit(cache=True)
def solve_linear(A, b, x):
    """x = A^-1 b by Gaussian elimination with partial pivoting (A and b are overwritten); False if singular."""
    n = A.shape[0]
    for k in range(n):
        p = k
        big = abs(A[k, k])
        for i in range(k + 1, n):
            if abs(A[i, k]) > big:
                big, p = abs(A[i, k]), i
        if not big > 0.0 or not np.isfinite(big):
            return False
        if p != k:
            for j in range(n):
                A[k, j], A[p, j] = A[p, j], A[k, j]
            b[k], b[p] = b[p], b[k]
        for i in range(k + 1, n):
            f = A[i, k] / A[k, k]
            if f != 0.0:
                for j in range(k, n):
                    A[i, j] -= f * A[k, j]
                b[i] -= f * b[k]
    for i in range(n - 1, -1, -1):
        acc = b[i]
        for j in range(i + 1, n):
            acc -= A[i, j] * x[j]
        x[i] = acc / A[i, i]
    return np.isfinite(maxabs(x))


@njit(cache=True)
def newton(z, tgt, taut, g, a2, geo, tol, ws):
    """Newton's method from ``z`` (updated in place) at targets ``tgt``; (converged, iterations)."""
    vst, voff, vstart, rt, lst, vslot = geo
    r, J, W, D, paths, A, b, step, zn, rn = ws
    T = tgt.shape[0]
    n = z.shape[0]
    evaluate_several(z, tgt, taut, g, a2, vst, voff, vstart, rt, lst, vslot, True, r, J, W, D, paths)
    norm = maxabs(r)
    for it in range(MAX_ITER):
        if not np.isfinite(norm):
            return False, it
        if norm <= tol:
            return True, it
        A[:] = J
        for i in range(n):
            b[i] = -r[i]
        if not solve_linear(A, b, step):
            return False, it
        big = 0.0
        for i in range(n):
            lim = max(0.5, abs(z[i])) if 1 <= i <= T else 0.5
            big = max(big, abs(step[i]) / lim)
        if big > 1.0:
            for i in range(n):
                step[i] /= big
        accepted = False
        trial = 0
        for _ in range(10):
            for i in range(n):
                zn[i] = z[i] + step[i]
            evaluate_several(zn, tgt, taut, g, a2, vst, voff, vstart, rt, lst, vslot, trial == 0, rn, J, W, D, paths)
            nn = maxabs(rn)
            if np.isfinite(nn) and (nn < norm or nn <= tol):
                accepted = True
                break
            trial += 1
            for i in range(n):
                step[i] *= 0.5
        if not accepted:
            return False, it + 1
        z[:] = zn
        norm = nn
        if trial > 0 or not nn <= tol:
            evaluate_several(z, tgt, taut, g, a2, vst, voff, vstart, rt, lst, vslot, True, r, J, W, D, paths)
        else:
            r[:] = rn
    evaluate_several(z, tgt, taut, g, a2, vst, voff, vstart, rt, lst, vslot, False, r, J, W, D, paths)
    return maxabs(r) <= tol, MAX_ITER


@njit(cache=True)
def flip(z, tgt, taut, rt, paths):
    """The active-set rule on a converged state (``paths`` its tendons' paths): a taut tendon below
    -`SLACK` goes slack, a slack one longer than its target goes taut (``taut`` updated); whether any flipped."""
    changed = False
    for t in range(tgt.shape[0]):
        if taut[t] and z[1 + t] / rt[t] < -SLACK:
            taut[t] = False
            changed = True
        elif not taut[t] and paths[t] > tgt[t] + SLACK:
            taut[t] = True
            changed = True
    return changed


@njit(cache=True)
def tangent_at(z, tgt, dt, taut, g, a2, geo, ws, tangent):
    """tangent = dz/ds at (z, targets tgt) where the targets change by dt per unit s (0 if singular)."""
    vst, voff, vstart, rt, lst, vslot = geo
    r, J, W, D, paths, A, b, step, zn, rn = ws
    evaluate_several(z, tgt, taut, g, a2, vst, voff, vstart, rt, lst, vslot, True, r, J, W, D, paths)
    A[:] = J
    b[:] = 0.0
    for t in range(tgt.shape[0]):
        if taut[t]:
            b[1 + t] = dt[t]
    if not solve_linear(A, b, tangent):
        tangent[:] = 0.0


@njit(cache=True)
def continue_to(z, t_from, t_to, taut, g, a2, geo, tol, ws):
    """Newton continued from (``z`` at targets t_from) to t_to, ``z`` and ``taut`` updated; (converged,
    iterations). The active-set rule is applied at every accepted step (a tendon that a taut start
    would have to push goes slack on the way rather than at the end)."""
    rt = geo[3]
    paths = ws[4]
    T = t_from.shape[0]
    n = z.shape[0]
    tangent, dt = np.zeros(n), t_to - t_from
    tangent_at(z, t_from, dt, taut, g, a2, geo, ws, tangent)
    s, ds, iters = 0.0, 1.0, 0
    sp, have_prev = 0.0, False
    zp, guess, tgt, keep = np.zeros(n), np.zeros(n), np.zeros(T), taut.copy()
    while s < 1.0:
        s1 = min(1.0, s + ds)
        for i in range(n):
            guess[i] = z[i] + ((z[i] - zp[i]) * (s1 - s) / (s - sp) if have_prev else (s1 - s) * tangent[i])
        for t in range(T):
            tgt[t] = t_from[t] + s1 * dt[t]
        keep[:] = taut
        ok, it = newton(guess, tgt, taut, g, a2, geo, tol, ws)
        iters += it
        flipped = ok and flip(guess, tgt, taut, rt, paths)
        if flipped:
            ok, it = newton(guess, tgt, taut, g, a2, geo, tol, ws)
            iters += it
        if ok:
            zp[:] = z
            sp = s
            z[:] = guess
            s = s1
            have_prev = not flipped
            if flipped:
                tangent_at(z, tgt, dt, taut, g, a2, geo, ws, tangent)
            ds = min(2.0 * ds, 1.0)
        else:
            taut[:] = keep
            ds /= 2.0
            if ds < MIN_STEP:
                return False, iters
    return True, iters


@njit(cache=True)
def reversed_piece(vst, voff, vstart, W):
    """Whether a piece of a tendon runs backward along the disc it starts at (the reduced model's check)."""
    TH, X, Y = W[0], W[4], W[5]
    C, SN = W[1], W[2]
    for t in range(vstart.shape[0] - 1):
        for v in range(vstart[t], vstart[t + 1] - 1):
            a, e = vst[v], vst[v + 1]
            dx = (X[e] - voff[v + 1] * SN[e]) - (X[a] - voff[v] * SN[a])
            dy = (Y[e] + voff[v + 1] * C[e]) - (Y[a] + voff[v] * C[a])
            if dx * np.cos(TH[a]) + dy * np.sin(TH[a]) <= 0.0:
                return True
    return False


@njit(cache=True)
def solve_point(z, t_from, t_to, taut, g, a2, geo, tol, ws):
    """The equilibrium at targets t_to from (``z``, ``taut``) at t_from (both updated); (status, iterations)."""
    vst, voff, vstart, rt, lst, vslot = geo
    r, J, W, D, paths, A, b, step, zn, rn = ws
    T = t_to.shape[0]
    ok, iters = continue_to(z, t_from, t_to, taut, g, a2, geo, tol, ws)
    if not ok:
        return NO_CONVERGENCE, iters
    for _ in range(2 * T + 1):
        evaluate_several(z, t_to, taut, g, a2, vst, voff, vstart, rt, lst, vslot, False, r, J, W, D, paths)
        if not flip(z, t_to, taut, rt, paths):
            if reversed_piece(vst, voff, vstart, W):
                return REVERSED, iters
            return OK, iters
        ok, it = newton(z, t_to, taut, g, a2, geo, tol, ws)
        iters += it
        if not ok:
            return NO_CONVERGENCE, iters
    return ACTIVE_SET, iters


@njit(cache=True)
def sweep_rows(z0, taut0, t0, targets, cold_taut, straight, t_straight, retry_cold, g, a2, geo, tol,
               status, iters, zs, tauts, xy):
    """Solve every row of ``targets`` (W, T) in order, each from the last accepted state (first from
    (z0, taut0) at t0); a failed row from the straight rod (taut tendons ``cold_taut[w]``) when
    ``retry_cold``. Fills status, iterations (W,), states (W, n), taut sets (W, T) and the station
    positions / L (W, K + 1, 2) of the accepted rows."""
    n = z0.shape[0]
    K = g.shape[0]
    T = t0.shape[0]
    ws = (np.zeros(n), np.zeros((n, n)), np.zeros((6, K + 1)), np.empty((6, K + 1, n)), np.zeros(T),
          np.zeros((n, n)), np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n))
    W = ws[2]
    z, taut, tcur = z0.copy(), taut0.copy(), t0.copy()
    for w in range(targets.shape[0]):
        zt, tt = z.copy(), taut.copy()
        code, it = solve_point(zt, tcur, targets[w], tt, g, a2, geo, tol, ws)
        if code != OK and retry_cold:
            zt, tt = straight.copy(), cold_taut[w].copy()
            code, it2 = solve_point(zt, t_straight, targets[w], tt, g, a2, geo, tol, ws)
            it += it2
            cold = 0
            for t in range(T):
                cold += (1 << t) * cold_taut[w, t]
            for mask in range(1 << T):  # Newton failed: the other taut sets at the start
                if code == OK or code == REVERSED:
                    break
                if mask == cold:
                    continue
                zt = straight.copy()
                for t in range(T):
                    tt[t] = (mask >> t) & 1 == 1
                code, it2 = solve_point(zt, t_straight, targets[w], tt, g, a2, geo, tol, ws)
                it += it2
        status[w] = code
        iters[w] = it
        if code != OK:
            continue
        z, taut = zt, tt
        tcur = targets[w].copy()
        zs[w] = z
        tauts[w] = taut
        for k in range(K + 1):
            xy[w, k, 0] = W[4, k]
            xy[w, k, 1] = W[5, k]
