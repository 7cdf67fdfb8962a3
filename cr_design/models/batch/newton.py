"""Newton's steps of the batched solver on the inverse Jacobian, and its acceptance checks.

The exact Jacobian of `cr_design.models.batch.kernel.evaluate` is kept as its inverse H
and reused through good Broyden updates (Sherman-Morrison, so that a step is a matrix-vector
product), like the single-design `cr_design.models.reduced.shooting.newton`; the iteration itself
(a failed step with an exact Jacobian halved up to 8 times) is run by the continuation
(`cr_design.models.batch.sweep_kernel`). A converged state passes the single-design model's
checks (`check`).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from cr_design.models.reduced import acceptance
from cr_design.models.reduced.acceptance import ACCEPT_TOL

OK, NO_CONVERGENCE, NEGATIVE_TENSION, ANTAGONIST_LONG, REVERSED, PAST = 0, 1, 2, 3, 4, 5
#: Meaning of each status code.
STATUS = ("ok", "newton: no convergence", acceptance.NEGATIVE_TENSION, acceptance.ANTAGONIST_LONG,
          "tendon piece reversed: two guide holes have passed each other, past the design's reach",
          "beyond the reach of this design (a smaller winding failed)")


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
def check(z, t_ant, vst, vside, R, W, b0):
    """The single-design model's acceptance of a converged state (geometry in W): a status code."""
    if z[1] / R < -ACCEPT_TOL:
        return NEGATIVE_TENSION
    return check_pieces(t_ant, vst, vside, R, W, ACCEPT_TOL, b0)


@njit(cache=True)
def check_pieces(t_other, vst, vside, R, W, tol, b0):
    """The geometric part of the acceptance, shared by the frictionless and the friction solvers:
    no straight piece of either tendon reversed (two guide holes passed each other), and the slack
    tendon (the one on the other side, the sides ``-vside``) not longer than its length
    ``t_other`` (scaled): a status code. Guide 0 sits at (b0, its offset), held by the clamp
    (b0 = g_0 - gc_0: 0, or with rigid discs the base disc's face; `cr_design.models.batch.kernel`)."""
    C, S, X, Y = W[1], W[2], W[4], W[5]
    nv = vst.shape[0] - 1
    path = 0.0
    for v in range(1, nv + 1):
        a, b = vst[v - 1], vst[v]
        cx, cy = X[b] - X[a], Y[b] - Y[a]
        for sign in (1.0, -1.0):
            oa, ob = sign * vside[v - 1] * R, sign * vside[v] * R
            ax, ay = (b0, oa) if v == 1 else (X[a] - oa * S[a], Y[a] + oa * C[a])
            dx = (X[b] - ob * S[b]) - ax
            dy = (Y[b] + ob * C[b]) - ay
            if dx * cx + dy * cy <= 0.0:
                return REVERSED
            if sign < 0.0:
                path += math.sqrt(dx * dx + dy * dy)
    if path > t_other + tol:
        return ANTAGONIST_LONG
    return OK
