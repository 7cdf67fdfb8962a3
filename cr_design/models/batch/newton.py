"""Newton's method of the batched solver for one design at one target, and its acceptance checks.

Newton with the exact Jacobian of :func:`cr_design.models.batch.kernel.evaluate`, kept as its
inverse H and reused through good Broyden updates (Sherman-Morrison, so that a step is a
matrix-vector product), like the single-design :func:`cr_design.models.shooting.newton`: a step
that fails with an exact Jacobian is halved up to 8 times; a converged state passes the
single-design model's checks (:func:`check`).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from cr_design.models.batch.kernel import evaluate_into, invert

OK, NO_CONVERGENCE, NEGATIVE_TENSION, ANTAGONIST_LONG, REVERSED, PAST = 0, 1, 2, 3, 4, 5
#: Meaning of each status code.
STATUS = ("ok", "newton: no convergence", "negative tension", "antagonist longer than l0 + w",
          "tendon piece reversed: two guide holes have passed each other, past the design's reach",
          "beyond the reach of this design (a smaller winding failed)")
_ACCEPT_TOL = 1e-7


@njit(cache=True, inline="always")
def maxabs(v):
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
def broyden(H, step, rn, r, V):
    """Good Broyden rank-one update, applied to H = J^-1 (Sherman-Morrison), after ``step`` changed
    the residual from r to rn; False where the update is degenerate (then take an exact Jacobian)."""
    n = step.shape[0]
    hy, sh = V[0], V[1]
    den = 0.0
    for i in range(n):
        acc = 0.0
        for j in range(n):
            acc += H[i, j] * (rn[j] - r[j])
        hy[i] = acc
        den += step[i] * acc
    for j in range(n):
        acc = 0.0
        for i in range(n):
            acc += step[i] * H[i, j]
        sh[j] = acc
    if not abs(den) > 0.0 or not np.isfinite(den):
        return False
    for i in range(n):
        f = (step[i] - hy[i]) / den
        for j in range(n):
            H[i, j] += f * sh[j]
    return True


@njit(cache=True, inline="always")
def newton_step(H, r, step):
    """step = -H r; False if not finite."""
    n = r.shape[0]
    for i in range(n):
        acc = 0.0
        for j in range(n):
            acc -= H[i, j] * r[j]
        step[i] = acc
    return np.isfinite(maxabs(step))


@njit(cache=True, inline="always")
def limit_step(z, step):
    """Scale ``step`` down to |step_i| <= 0.5 (the tension's to max(0.5, |z_1|))."""
    big = 0.0
    for i in range(step.shape[0]):
        lim = max(0.5, abs(z[1])) if i == 1 else 0.5
        big = max(big, abs(step[i]) / lim)
    if big > 1.0:
        for i in range(step.shape[0]):
            step[i] /= big


@njit(cache=True)
def newton(z, t, g, vst, vside, R, a2, tol, refresh, H, jok, r, rn, W, D, P, step, zn, Jn, V, cnt):
    """Newton from z (in place) at target t; H = J^-1 (valid if jok[0]) is reused and updated. Returns (ok, iters).

    cnt: residuals, Jacobians, residuals (of those) evaluated here (one design alone), counted up."""
    n = z.shape[0]
    exact = not jok[0]
    evaluate_into(z, t, g, vst, vside, R, a2, exact, r, Jn, W, D, P)
    cnt[1 if exact else 0] += 1
    cnt[2] += 0 if exact else 1
    if exact and not invert(Jn, H):
        return False, 0
    jok[0] = True
    norm = maxabs(r)
    for it in range(16):
        if not np.isfinite(norm):
            return False, it
        if norm <= tol:
            return True, it
        if not jok[0]:
            evaluate_into(z, t, g, vst, vside, R, a2, True, r, Jn, W, D, P)
            cnt[1] += 1
            if not invert(Jn, H):
                return False, it
            jok[0], exact = True, True
        if not newton_step(H, r, step):
            if exact:
                return False, it
            jok[0] = False
            continue
        limit_step(z, step)
        good = False
        nn = norm
        for _ in range(9 if exact else 1):
            for i in range(n):
                zn[i] = z[i] + step[i]
            evaluate_into(zn, t, g, vst, vside, R, a2, False, rn, Jn, W, D, P)
            cnt[0] += 1
            cnt[2] += 1
            nn = maxabs(rn)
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
            cnt[2] += 1
            continue
        if nn > refresh * norm or not broyden(H, step, rn, r, V):
            jok[0] = False
        exact = False
        z[:] = zn
        r[:] = rn
        norm = nn
    return norm <= tol, 16


@njit(cache=True)
def check(z, t_ant, vst, vside, R, W):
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
