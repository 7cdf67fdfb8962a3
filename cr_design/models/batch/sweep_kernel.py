"""Compiled w-continuation of the batched solver: every design of a batch wound from straight.

One design at a time inside the compiled loop (the loop over the batch is compiled too, so a
batch costs one call): from the straight rod, each requested winding is reached by a predictor
(the tangent dz/dt = J^-1 e_V+2 for the first steps, then Lagrange extrapolation through the
last converged states, each stored after one further, unverified quasi-Newton step so that the
extrapolation, which amplifies their errors about 2^degree times, starts from states well inside
the tolerance) and Newton's method with the exact Jacobian of
:func:`cr_design.models.batch.kernel.evaluate`, reused through Broyden updates like the
single-design :func:`cr_design.models.shooting.newton` (but refreshed sooner: an exact Jacobian
costs about three residuals, a slow Broyden iteration one residual per winding). A step that fails is retried in 2, 4, 8
and 16 sub-steps. A converged state passes the single-design model's checks (tension >= 0, the
antagonist no longer than l0 + w, no tendon piece reversed) or the design stops there: every
larger winding is past its reach (status PAST).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from cr_design.models.batch.kernel import evaluate_into, solve_small

OK, NO_CONVERGENCE, NEGATIVE_TENSION, ANTAGONIST_LONG, REVERSED, PAST = 0, 1, 2, 3, 4, 5
#: Meaning of each status code.
STATUS = ("ok", "newton: no convergence", "negative tension", "antagonist longer than l0 + w",
          "tendon piece reversed: two guide holes have passed each other, past the design's reach",
          "beyond the reach of this design (a smaller winding failed)")
_ACCEPT_TOL = 1e-7
REFRESH = 0.3
"""Default: a step that reduces max |r| by less than this factor makes the next one take the exact Jacobian."""
_RING = 9  # converged states kept; the predictor extrapolates through up to _RING - 1 of them (degree 7:
#            on refined states the residual after a 1 mm step is ~1e-9, against 2e-5 with degree 3)


@njit(cache=True, inline="always")
def _maxabs(v):
    """max |v_i| (NaN if any v_i is NaN)."""
    big = 0.0
    for x in v:
        a = abs(x)
        if a > big:
            big = a
        elif not a <= big:
            return a
    return big


@njit(cache=True)
def _broyden(J, step, rn, r):
    """Good Broyden rank-one update of J after ``step`` changed the residual from r to rn (no BLAS)."""
    n = step.shape[0]
    ss = 0.0
    for i in range(n):
        ss += step[i] * step[i]
    if ss <= 0.0:
        return
    for i in range(n):
        acc = rn[i] - r[i]
        for j in range(n):
            acc -= J[i, j] * step[j]
        acc /= ss
        for j in range(n):
            J[i, j] += acc * step[j]


@njit(cache=True)
def _newton(z, t, g, vst, vside, R, a2, tol, refresh, J, jok, r, rn, W, D, P, step, zn, Jn, cnt):
    """Newton from z (in place) at target t; J (valid if jok[0]) is reused and updated. Returns (ok, iters)."""
    n = z.shape[0]
    exact = not jok[0]
    evaluate_into(z, t, g, vst, vside, R, a2, exact, r, J, W, D, P)
    cnt[1 if exact else 0] += 1
    jok[0] = True
    norm = _maxabs(r)
    for it in range(16):
        if not np.isfinite(norm):
            return False, it
        if norm <= tol:
            return True, it
        if not jok[0]:
            evaluate_into(z, t, g, vst, vside, R, a2, True, r, Jn, W, D, P)
            cnt[1] += 1
            J[:, :] = Jn
            jok[0], exact = True, True
        for i in range(n):
            rn[i] = -r[i]
        if not solve_small(J, rn, step):
            if exact:
                return False, it
            jok[0] = False
            continue
        big = 0.0
        for i in range(n):
            lim = max(0.5, abs(z[1])) if i == 1 else 0.5
            big = max(big, abs(step[i]) / lim)
        if big > 1.0:
            step /= big
        good = False
        nn = norm
        for _ in range(9 if exact else 1):
            for i in range(n):
                zn[i] = z[i] + step[i]
            evaluate_into(zn, t, g, vst, vside, R, a2, False, rn, Jn, W, D, P)
            cnt[0] += 1
            nn = _maxabs(rn)
            if np.isfinite(nn) and (nn < norm or nn <= tol):
                good = True
                break
            step *= 0.5
        if not good:
            if exact:
                return False, it
            jok[0] = False
            evaluate_into(z, t, g, vst, vside, R, a2, False, r, Jn, W, D, P)  # geometry back at z
            cnt[0] += 1
            continue
        if nn > refresh * norm:
            jok[0] = False
        else:
            _broyden(J, step, rn, r)
        exact = False
        z[:] = zn
        r[:] = rn
        norm = nn
    return norm <= tol, 16


@njit(cache=True)
def _check(z, t_ant, vst, vside, R, W):
    """The single-design model's acceptance of a converged state (geometry in W): a status code."""
    if z[1] / R < -_ACCEPT_TOL:
        return NEGATIVE_TENSION
    C, S, X, Y = W[1], W[2], W[4], W[5]
    nv = vst.shape[0] - 1
    path = 0.0
    for v in range(1, nv + 1):
        a, b = vst[v - 1], vst[v]
        cx, cy = X[b] - X[a], Y[b] - Y[a]
        for sign in (1.0, -1.0):
            oa, ob = sign * vside[v - 1] * R, sign * vside[v] * R
            dx = (X[b] - ob * S[b]) - (X[a] - oa * S[a])
            dy = (Y[b] + ob * C[b]) - (Y[a] + oa * C[a])
            if dx * cx + dy * cy <= 0.0:
                return REVERSED
            if sign < 0.0:
                path += math.sqrt(dx * dx + dy * dy)
    if path > t_ant + _ACCEPT_TOL:
        return ANTAGONIST_LONG
    return OK


@njit(cache=True)
def sweep_design(z0, t0, targets, ant_targets, g, vst, vside, R, a2, tol, refresh, s_idx, s_wt, L,
                 points, status, tension, iters, xy, cnt):
    """Wind one design from straight (unknowns z0 at target t0) through ``targets`` (decreasing).

    Fills points (W, M, 2) mm, status (W,), tension T R L / EI... as z_1 (W,), iterations (W,) and,
    if ``xy`` has W rows, the station positions (W, K + 1, 2) mm.
    """
    n = z0.shape[0]
    K = g.shape[0]
    W = np.zeros((6, K + 1))
    D = np.zeros((6, K + 1, n))
    P = np.zeros((6, n))
    J = np.zeros((n, n))
    Jn = np.zeros((n, n))
    r, rn, step, zn, e, tang = np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n)
    jok = np.zeros(1, dtype=np.bool_)  # whether J is a (possibly updated) Jacobian of the current state
    z = z0.copy()
    evaluate_into(z, t0, g, vst, vside, R, a2, True, r, J, W, D, P)
    jok[0] = True
    ht = np.zeros(_RING)
    hz = np.zeros((_RING, n))
    ht[0] = t0
    hz[0] = z
    nh = 1
    e[n - 1] = 1.0
    stopped = False
    z_last = np.zeros(n)
    Jsave = np.zeros((n, n))
    for w in range(targets.shape[0]):
        if stopped:
            status[w] = PAST
            continue
        t_end = targets[w]
        t_last = ht[(nh - 1) % _RING]
        z_last[:] = hz[(nh - 1) % _RING]
        Jsave[:, :] = J
        jsave = jok[0]
        done = False
        total = 0
        for level in range(5):
            parts = 1 << level
            z[:] = z_last
            J[:, :] = Jsave
            jok[0] = jsave
            good = True
            for p in range(1, parts + 1):
                t = t_last + (t_end - t_last) * p / parts
                if nh >= 3 and level == 0:  # Lagrange extrapolation through the last states
                    m = min(nh, _RING - 1)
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
                else:  # tangent predictor with the current Jacobian
                    if not jok[0]:
                        evaluate_into(z, t - (t_end - t_last) / parts, g, vst, vside, R, a2, True, r, J, W, D, P)
                        cnt[1] += 1
                        jok[0] = True
                    if solve_small(J, e, tang):
                        z += (t - (t_last + (t_end - t_last) * (p - 1) / parts)) * tang
                ok, it = _newton(z, t, g, vst, vside, R, a2, tol, refresh, J, jok, r, rn, W, D, P, step, zn, Jn, cnt)
                total += it
                if not ok or z[1] < 0.0:
                    good = False
                    break
            if good:
                done = True
                break
        iters[w] = total
        if not done:
            status[w] = NO_CONVERGENCE
            stopped = True
            continue
        code = _check(z, ant_targets[w], vst, vside, R, W)
        status[w] = code
        if code != OK:
            stopped = True
            continue
        ht[nh % _RING] = t_end
        hz[nh % _RING] = z
        if jok[0]:  # one more (unverified) step for the history: the predictor amplifies its errors
            for i in range(n):
                rn[i] = -r[i]
            if solve_small(J, rn, step) and _maxabs(step) < 1e-6:
                for i in range(n):
                    hz[nh % _RING, i] += step[i]
        nh += 1
        tension[w] = z[1]
        X, Y = W[4], W[5]
        for m in range(s_idx.shape[0]):
            i, f = s_idx[m], s_wt[m]
            points[w, m, 0] = (X[i] + (X[i + 1] - X[i]) * f) * L
            points[w, m, 1] = (Y[i] + (Y[i + 1] - Y[i]) * f) * L
        if xy.shape[0] == targets.shape[0]:
            for k in range(K + 1):
                xy[w, k, 0] = X[k] * L
                xy[w, k, 1] = Y[k] * L


@njit(cache=True)
def sweep_many(z0, t0, targets, ant_targets, g, vst, vside, R, a2, tol, refresh, s_idx, s_wt, L,
               points, status, tension, iters, xy, cnt):
    """:func:`sweep_design` for every design b of a batch (batch on the first axis of every array)."""
    for b in range(z0.shape[0]):
        sweep_design(z0[b], t0[b], targets[b], ant_targets[b], g[b], vst[b], vside, R[b], a2[b], tol, refresh,
                     s_idx[b], s_wt[b], L[b], points[b], status[b], tension[b], iters[b], xy[b], cnt[b])
