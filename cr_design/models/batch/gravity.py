"""Gravity on the batched solver: every design settles under its weight before it is wound.

Under gravity the straight rod is no equilibrium at w = 0. The single-design model's cold path
(`cr_design.models.reduced.continuation.settle`) lets the straight rod settle under its weight by
continuation in the load factor (0 -> 1, steps of at most LOADED_STEP_RAD predicted change of an
angle, adapted by the same rule, halved on failure), and then winds it; `settle` does the same for
a batch of designs, compiled, on the batched kernels' shooting systems (frictionless,
`cr_design.models.batch.kernel`, or on one slip branch, `cr_design.models.batch.friction_kernel`),
so that the w-continuations of `cr_design.models.batch.solver.sweep` and
`cr_design.models.batch.friction.sweep_slip` start from the settled state and follow the branch
that the single-design model follows. Each load step is Newton's method with an exact Jacobian
(steps limited as the sweeps', a failed one halved up to 8 times).

Where the taut tendon's tension turns negative while the rod settles (gravity pulls the rod
toward that tendon's side: the other tendon holds it, and the single-design model's Newton fails
there too and leaves the state to IPOPT), the design fails with NEGATIVE_TENSION at every winding.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from cr_design.models.batch import friction_kernel, kernel
from cr_design.models.batch.friction_sweep import limit
from cr_design.models.batch.kernel import invert
from cr_design.models.batch.newton import NEGATIVE_TENSION, NO_CONVERGENCE, OK, limit_step, maxabs, newton_step
from cr_design.models.reduced.continuation import LOADED_STEP_RAD

_MAX_ITER = 30  # Newton steps per load step (as the single-design model's)


@njit(cache=True)
def _evaluate(fr, z, t, g, gc, vst, vside, R, a2, gw, cg, zero, need_jac, r, J, W, D, P, wk, ik):
    """The residual (and Jacobian) of the frictionless system or, with ``fr``, the friction one (slip branch cg)."""
    if fr:
        friction_kernel.evaluate_into(z, t, g, gc, vst, vside, R, a2, gw, cg, zero, zero, need_jac, r, J, W, D, wk, ik)
    else:
        kernel.evaluate_into(z, t, g, gc, vst, vside, R, a2, gw, need_jac, r, J, W, D, P, ik)


@njit(cache=True)
def _slack(fr, z):
    """Whether the taut tendon's tension (any piece's, with friction) is negative."""
    if not fr:
        return z[1] < 0.0
    nv = (z.shape[0] - 1) // 2
    for v in range(nv):
        if z[1 + v] < 0.0:
            return True
    return False


@njit(cache=True)
def _newton(fr, z, t, g, gc, vst, vside, R, a2, gw, cg, zero, tol, r, J, H, W, D, P, wk, step, zn, rn, cnt, ik):
    """Newton's method with an exact Jacobian from z (overwritten); True where max |r| <= tol."""
    n = z.shape[0]
    nv = (n - 1) // 2 if fr else n - 2
    _evaluate(fr, z, t, g, gc, vst, vside, R, a2, gw, cg, zero, True, r, J, W, D, P, wk, ik)
    cnt[1] += 1
    for _ in range(_MAX_ITER):
        norm = maxabs(r)
        if not np.isfinite(norm):
            return False
        if norm <= tol:
            return True
        if not invert(J, H) or not newton_step(H, r, step):
            return False
        if fr:
            limit(z, step, nv)
        else:
            limit_step(z, step)
        moved = False
        for _ in range(9):
            for i in range(n):
                zn[i] = z[i] + step[i]
            _evaluate(fr, zn, t, g, gc, vst, vside, R, a2, gw, cg, zero, False, rn, J, W, D, P, wk, ik)
            cnt[0] += 1
            nn = maxabs(rn)
            if np.isfinite(nn) and (nn < norm or nn <= tol):
                moved = True
                break
            for i in range(n):
                step[i] *= 0.5
        if not moved:
            return False
        z[:] = zn
        if nn <= tol:
            return True
        _evaluate(fr, z, t, g, gc, vst, vside, R, a2, gw, cg, zero, True, r, J, W, D, P, wk, ik)
        cnt[1] += 1
    return False


@njit(cache=True)
def _angle_change(fr, a, b):
    """The largest change of an angle (theta_1 and the pieces' directions) from b to a."""
    n = a.shape[0]
    first = 1 + (n - 1) // 2 if fr else 2
    big = abs(a[0] - b[0])
    for i in range(first, n):
        big = max(big, abs(a[i] - b[i]))
    return big


@njit(cache=True)
def settle_one(fr, z, t0, g, gc, vst, vside, R, a2, gw, cg, tol, cnt, ik=0.0):
    """The equilibrium at w = 0 (target t0) under the loads gw (2, K + 1), from the straight rod's
    z (overwritten with the settled state) by continuation in the load factor: a status code."""
    n, K = z.shape[0], g.shape[0]
    nv = (n - 1) // 2 if fr else n - 2
    zero = np.zeros(max(nv - 1, 0))
    r, rn, step, zn, dz = np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n)
    J, H = np.zeros((n, n)), np.zeros((n, n))
    W, D, P = np.zeros((6, K + 1)), np.zeros((6, K + 1, n)), np.zeros((6, n))
    wk = friction_kernel.work(n)
    gwf = np.zeros((2, K + 1))
    _evaluate(fr, z, t0, g, gc, vst, vside, R, a2, gw, cg, zero, True, r, J, W, D, P, wk, ik)
    cnt[1] += 1
    if not invert(J, H) or not newton_step(H, r, dz):  # the straight rod balances at factor 0
        return NO_CONVERGENCE
    big = _angle_change(fr, dz, np.zeros(n))
    n_steps = max(1, int(math.ceil(big / LOADED_STEP_RAD)))
    frac_step = 1.0 / n_steps
    smallest = min(1.0 / 256, frac_step / 8)
    done = 0.0
    z_done, z_prev = z.copy(), z.copy()
    d_prev = -1.0
    slack = False
    for _ in range(4 * n_steps + 64):
        if done >= 1.0 - 1e-12:
            z[:] = z_done
            return OK
        frac = min(1.0, done + frac_step)
        for i in range(n):
            if d_prev < 0.0:
                z[i] = z_done[i] + (frac - done) * dz[i]
            else:  # secant predictor
                z[i] = z_done[i] + (frac - done) / (done - d_prev) * (z_done[i] - z_prev[i])
        gwf[:] = gw
        if frac != 1.0:
            for k in range(2):
                for j in range(K + 1):
                    gwf[k, j] = frac * gw[k, j]
        ok = _newton(fr, z, t0, g, gc, vst, vside, R, a2, gwf, cg, zero, tol, r, J, H, W, D, P, wk, step, zn, rn, cnt, ik)
        if ok and not _slack(fr, z):
            change = _angle_change(fr, z, z_done)
            z_prev[:] = z_done
            d_prev = done
            z_done[:] = z
            done = frac
            frac_step *= min(2.0, max(0.5, LOADED_STEP_RAD / max(change, 1e-12)))
        else:
            slack = slack or ok
            frac_step *= 0.5
            if frac_step < smallest:
                break
    return NEGATIVE_TENSION if slack else NO_CONVERGENCE


@njit(cache=True)
def settle_many(fr, z0, t0, g, gc, vst, vside, R, a2, gw, cg, tol, status, cnt, ik):
    """`settle_one` for every design b (batch on the first axis; vside (B, V + 1), cg (B, V - 1)
    with friction, else unused; ik (B,) the spring compliances, 0: inextensible): z0 (B, n)
    overwritten, status (B,), cnt (B, 2)."""
    for b in range(z0.shape[0]):
        status[b] = settle_one(fr, z0[b], t0[b], g[b], gc[b], vst[b], vside[b], R[b], a2[b], gw[b], cg[b], tol,
                               cnt[b], ik[b])
