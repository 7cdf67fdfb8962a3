"""Compiled kernel of the batched solver: the shooting march with forward-mode derivatives.

The same equations as `cr_design.models.reference.batch_march.march` (and so as the single-design
fast path `cr_design.models.reduced.shooting.build`), written as scalar loops that Numba compiles:
the march carries the derivatives of every station quantity with respect to the n = V + 2
shooting unknowns (forward mode), so that one pass gives the residual and the exact Jacobian.
Plain NumPy needs ~50 array operations per station (about 90 us per design and residual on this
project's machine); compiled, one residual of a 150 mm rod (120 stations) costs about 10 us and
the residual with the Jacobian about 30 us. The march is latency bound (each station's angle
waits for the previous one's): the series of the rotations is evaluated in Estrin's form, the
strain's second fixed-point pass and the station's final rotation are applied as tiny corrections
of the first pass's rotation (`nudge`, exact to rounding), and the residual alone is
compiled without the derivative code.

Unknowns z: theta_1, T R L / EI, the directions phi_1..phi_V of the tendon's straight pieces.
Residuals: the free-end moment, u_i x (chord i) for i = 1..V, path length - (l0 - w) / L, less
T / (k L) for a spring tendon of stiffness k (``ik`` = EI / (k L^3), as the reduced model scales it).

Gravity (the weights of rod and discs lumped at the stations, `cr_design.models.reduced.grid.station_loads_N`):
the weights are known, so the force beyond interval j is the tendon's (which changes only at its
vertices) plus the known weight beyond it, ``gw[:, j]`` (`cr_design.models.batch.chain.Chain.weight_beyond`):
the march from the clamp carries it with no further unknown (the moment's recursion adds the lever
of that force at each station, as for the tendon's) and its derivatives are the tendon's alone.

Rigid discs (`cr_design.models.reduced.shooting`): ``gc`` is g_k times the interval's compliance
(0 inside a disc's span): the angle steps by gc_k M there while the strain's fixed point and the
positions use g_k, as the reference does. The first interval is rigid then (theta_1 = 0), so the
first unknown is g_0 M_1/2 / EI (theta_1 = z_0 gc_0 / g_0), and guide 0, the base disc's tip-side
face, sits at (g_0 - gc_0, 0) unstretched (the clamp, (0, 0), with thin discs, where gc = g).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

# fastmath without nnan / ninf (non-finite values stay detectable) and without reassoc: a reassociated
# sum depends on the arrays' alignment, so a design's result would differ in its last bits from one
# process (or batch) to another, and a GA run with a process pool from one without
FAST_MATH = {"contract", "arcp", "nsz"}


@njit(cache=True, inline="always", fastmath=FAST_MATH)
def rotate(c, s, d):
    """cos and sin of (theta + d) from c = cos theta, s = sin theta (series for |d| <= 0.25, error < 1e-17)."""
    if abs(d) > 0.25:
        return c * math.cos(d) - s * math.sin(d), s * math.cos(d) + c * math.sin(d)
    return rotate_series(c, s, d)


@njit(cache=True, inline="always", fastmath=FAST_MATH)
def rotate_series(c, s, d):
    """The series of `rotate` (|d| <= 0.25), in Estrin's form (short dependency chains: the
    march is latency bound)."""
    u = d * d
    u2 = u * u
    u4 = u2 * u2
    sd = d * ((1.0 - u / 6.0) + u2 * (1.0 / 120.0 - u / 5040.0)
              + u4 * ((1.0 / 362880.0 - u / 39916800.0) + u2 * (1.0 / 6227020800.0)))
    cd = ((1.0 - u / 2.0) + u2 * (1.0 / 24.0 - u / 720.0)
          + u4 * ((1.0 / 40320.0 - u / 3628800.0) + u2 * (1.0 / 479001600.0 - u / 87178291200.0)))
    return c * cd - s * sd, s * cd + c * sd


@njit(cache=True, inline="always", fastmath=FAST_MATH)
def nudge(c, s, d):
    """`rotate` for a tiny d (|d| <= 1e-3: error < 1e-17; else the full rotation)."""
    if abs(d) > 1e-3:
        return rotate(c, s, d)
    return nudge_series(c, s, d)


@njit(cache=True, inline="always", fastmath=FAST_MATH)
def nudge_series(c, s, d):
    """The short series of `nudge` (|d| <= 1e-3)."""
    u = d * d
    sd = d * (1.0 - u / 6.0)
    cd = 1.0 - u * (0.5 - u / 24.0)
    return c * cd - s * sd, s * cd + c * sd


@njit(cache=True, inline="always", fastmath=FAST_MATH)
def integrate_positions(g, EPS, C, S, X, Y, dEPS, dC, dS, dX, dY, need_jac, n):
    """The stations' positions X, Y (K + 1,) from their cos C, sin S and the intervals' strains
    EPS (trapezoid rule from the clamp at the origin) and, with ``need_jac``, their derivatives
    dX, dY (K + 1, n) from dC, dS, dEPS: the one step of the marches of one tendon, of the friction
    system and of several tendons."""
    X[0], Y[0] = 0.0, 0.0
    if need_jac:
        for i in range(n):
            dX[0, i] = 0.0
            dY[0, i] = 0.0
    for k in range(g.shape[0]):
        h = 0.5 * g[k] * (1.0 + EPS[k])
        X[k + 1] = X[k] + h * (C[k] + C[k + 1])
        Y[k + 1] = Y[k] + h * (S[k] + S[k + 1])
        if need_jac:
            hk = 0.5 * g[k]
            for i in range(n):
                dh = hk * dEPS[k, i]
                dX[k + 1, i] = dX[k, i] + dh * (C[k] + C[k + 1]) + h * (dC[k, i] + dC[k + 1, i])
                dY[k + 1, i] = dY[k, i] + dh * (S[k] + S[k + 1]) + h * (dS[k, i] + dS[k + 1, i])


@njit(cache=True, fastmath=FAST_MATH)
def evaluate(z, t_main, g, gc, vst, vside, R, a2, need_jac, r, J, W, D, gw=None, ik=0.0):
    """Residual ``r`` (n,) at ``z`` and, with ``need_jac``, the Jacobian ``J`` (n, n).

    Args:
        z: unknowns (n,). t_main: (l0 - w) / L. g: g_k / L (K,). gc: g_k / L times the interval's
            compliance (1, or 0 inside a rigid disc) (K,). vst: vertex stations (V + 1,).
        vside: main tendon's side at each vertex, 0 at a crossing (V + 1,). R: R / L.
        a2: alpha^2 (0: inextensible rod). W: (6, K + 1) work space, filled with theta, cos,
            sin, strain, x, y of the stations. D: (6, K + 1, n) their derivatives.
        gw: gravity, the weight beyond each interval (2, K + 1), scaled (None: no gravity).
        ik: EI / (k L^3) of a spring tendon of stiffness k (0: inextensible): the length row is
            path / L - t_main - (T L^2 / EI) ik, the reduced model's spring law.
    """
    loads = np.zeros((2, g.shape[0] + 1)) if gw is None else gw
    evaluate_into(z, t_main, g, gc, vst, vside, R, a2, loads, need_jac, r, J, W, D, np.zeros((6, z.shape[0])), ik)


@njit(cache=True, fastmath=FAST_MATH)
def evaluate_into(z, t_main, g, gc, vst, vside, R, a2, gw, need_jac, r, J, W, D, P, ik=0.0):
    """`evaluate` with the loads ``gw`` (2, K + 1) and its work space P (shape (6, n)) given: a
    residual alone allocates nothing."""
    if need_jac:
        _jacobian(z, t_main, g, gc, vst, vside, R, a2, gw, r, J, W, D, P, ik)
    else:
        _residual(z, t_main, g, gc, vst, vside, R, a2, gw, r, J, W, D, P, ik)


@njit(cache=True, fastmath=FAST_MATH)
def _residual(z, t_main, g, gc, vst, vside, R, a2, gw, r, J, W, D, P, ik):
    """The residual alone (the march compiled without its derivative code)."""
    _march(z, t_main, g, gc, vst, vside, R, a2, gw, False, r, J, W, D, P, ik)


@njit(cache=True, fastmath=FAST_MATH)
def _jacobian(z, t_main, g, gc, vst, vside, R, a2, gw, r, J, W, D, P, ik):
    """Residual and Jacobian."""
    _march(z, t_main, g, gc, vst, vside, R, a2, gw, True, r, J, W, D, P, ik)


@njit(cache=True, inline="always", fastmath=FAST_MATH)
def _march(z, t_main, g, gc, vst, vside, R, a2, gw, need_jac, r, J, W, D, P, ik):
    """The body of `evaluate` (inlined, so that a constant ``need_jac`` removes the unused branch)."""
    K = g.shape[0]
    nv = vst.shape[0] - 1
    n = nv + 2
    tau = z[1] / R
    ux, uy, fx, fy, qsx, qsy = P[0], P[1], P[2], P[3], P[4], P[5]
    m = n if need_jac else 0  # derivative work space: fresh arrays, which the compiler knows not to alias
    dfx, dfy, dqsx, dqsy = np.empty((nv + 1, m)), np.empty((nv + 1, m)), np.empty((nv + 2, m)), np.empty((nv + 2, m))
    dth, dc, ds, dmom, dbase = np.empty(m), np.empty(m), np.empty(m), np.empty(m), np.empty(m)
    dqx, dqy, de, dlev, dnxt = np.empty(m), np.empty(m), np.empty(m), np.empty(m), np.empty(m)
    for v in range(nv):
        ux[v] = math.cos(z[2 + v])
        uy[v] = math.sin(z[2 + v])
    fx[0] = fy[0] = 0.0
    if need_jac:
        for v in range(nv + 1):
            for i in range(n):
                dfx[v, i] = 0.0
                dfy[v, i] = 0.0
    for v in range(1, nv + 1):
        nx = ux[v] if v < nv else 0.0
        ny = uy[v] if v < nv else 0.0
        fx[v] = tau * (nx - ux[v - 1])
        fy[v] = tau * (ny - uy[v - 1])
        if need_jac:
            dfx[v, 1] = (nx - ux[v - 1]) / R
            dfy[v, 1] = (ny - uy[v - 1]) / R
            dfx[v, 1 + v] = tau * uy[v - 1]
            dfy[v, 1 + v] = -tau * ux[v - 1]
            if v < nv:
                dfx[v, 2 + v] = -tau * uy[v]
                dfy[v, 2 + v] = tau * ux[v]
    qsx[nv + 1] = qsy[nv + 1] = 0.0
    if need_jac:
        for i in range(n):
            dqsx[nv + 1, i] = 0.0
            dqsy[nv + 1, i] = 0.0
    for v in range(nv, 0, -1):
        qsx[v] = qsx[v + 1] + fx[v]
        qsy[v] = qsy[v + 1] + fy[v]
        if need_jac:
            for i in range(n):
                dqsx[v, i] = dqsx[v + 1, i] + dfx[v, i]
                dqsy[v, i] = dqsy[v + 1, i] + dfy[v, i]
    TH, C, S, EPS, X, Y = W[0], W[1], W[2], W[3], W[4], W[5]
    dTH, dC, dS, dEPS, dX, dY = D[0], D[1], D[2], D[3], D[4], D[5]
    TH[0], C[0], S[0] = 0.0, 1.0, 0.0
    cp0 = 1.0 if gc[0] != 0.0 else 0.0  # 0 where the first interval is rigid (no division: fastmath's arcp)
    th = cp0 * z[0]
    c, s = math.cos(th), math.sin(th)
    if need_jac:
        for i in range(n):
            dTH[0, i] = 0.0
            dC[0, i] = 0.0
            dS[0, i] = 0.0
            dth[i] = dc[i] = ds[i] = dmom[i] = 0.0
        dth[0] = cp0
        dc[0] = -s * cp0
        ds[0] = c * cp0
        dmom[0] = 1.0 / g[0]
        for i in range(n):
            dqx[i] = dqsx[1, i]
            dqy[i] = dqsy[1, i]
    mom = z[0] / g[0]
    ptr = 1  # the first vertex beyond the current interval
    gwx, gwy = gw[0], gw[1]
    tqx, tqy = qsx[1], qsy[1]  # the tendon's part of the force beyond the interval; the weights' is gw
    qx, qy = tqx + gwx[0], tqy + gwy[0]
    EPS[0] = a2 * (0.5 * (1.0 + c) * qx + 0.5 * s * qy)
    if need_jac:
        for i in range(n):
            dEPS[0, i] = a2 * (0.5 * dc[i] * qx + 0.5 * (1.0 + c) * dqx[i] + 0.5 * ds[i] * qy + 0.5 * s * dqy[i])
    for j in range(1, K + 1):
        TH[j], C[j], S[j] = th, c, s
        b = 0.5 * g[j - 1] * (1.0 + EPS[j - 1])
        lev = s * qx - c * qy  # lever of the previous interval's force
        base = mom + b * lev
        if need_jac:
            hb = 0.5 * g[j - 1]
            for i in range(n):
                dTH[j, i], dC[j, i], dS[j, i] = dth[i], dc[i], ds[i]
                dbase[i] = dmom[i] + hb * dEPS[j - 1, i] * lev + b * (ds[i] * qx + s * dqx[i] - dc[i] * qy - c * dqy[i])
        if ptr <= nv and vst[ptr] == j:  # a vertex: the moment of its force about the disc centre; Q drops it
            arm = vside[ptr] * R
            base += arm * (s * fy[ptr] + c * fx[ptr])
            if need_jac:
                for i in range(n):
                    dbase[i] += arm * (ds[i] * fy[ptr] + s * dfy[ptr, i] + dc[i] * fx[ptr] + c * dfx[ptr, i])
            ptr += 1
            tqx, tqy = qsx[ptr], qsy[ptr]
            if need_jac:
                for i in range(n):
                    dqx[i] = dqsx[ptr, i]
                    dqy[i] = dqsy[ptr, i]
        qx, qy = tqx + gwx[j], tqy + gwy[j]
        if j == K:
            mom = base
            if need_jac:
                for i in range(n):
                    dmom[i] = dbase[i]
            break
        gj = g[j]
        lev = s * qx - c * qy
        if need_jac:
            for i in range(n):
                dlev[i] = ds[i] * qx + s * dqx[i] - dc[i] * qy - c * dqy[i]
        e = a2 * (c * qx + s * qy)
        if need_jac:
            for i in range(n):
                de[i] = a2 * (dc[i] * qx + c * dqx[i] + ds[i] * qy + s * dqy[i])
        cn, sn, prev = c, s, 0.0
        if a2 > 0.0:  # two fixed-point passes; the second rotation differs from the first by ~1e-10
            for p in range(2):
                a = 0.5 * gj * (1.0 + e)
                step = gj * (base + a * lev)
                cn, sn = rotate(c, s, step) if p == 0 else nudge(cn, sn, step - prev)
                prev = step
                if need_jac:
                    for i in range(n):
                        dnxt[i] = dth[i] + gj * (dbase[i] + 0.5 * gj * de[i] * lev + a * dlev[i])
                        de[i] = a2 * (0.5 * (dc[i] - sn * dnxt[i]) * qx + 0.5 * (c + cn) * dqx[i]
                                      + 0.5 * (ds[i] + cn * dnxt[i]) * qy + 0.5 * (s + sn) * dqy[i])
                e = a2 * (0.5 * (c + cn) * qx + 0.5 * (s + sn) * qy)
        EPS[j] = e
        a = 0.5 * gj * (1.0 + e)
        mom = base + a * lev
        gcj = gc[j]
        step = gcj * mom
        th = th + step
        c2, s2 = nudge(cn, sn, step - prev) if a2 > 0.0 else rotate(c, s, step)
        rigid = gcj == 0.0  # the angle stays
        c = c if rigid else c2
        s = s if rigid else s2
        if need_jac:
            for i in range(n):
                dEPS[j, i] = de[i]
                dmom[i] = dbase[i] + 0.5 * gj * de[i] * lev + a * dlev[i]
                dth[i] = dth[i] + gcj * dmom[i]
                dc[i] = -s * dth[i]
                ds[i] = c * dth[i]
    r[0] = mom
    if need_jac:
        for i in range(n):
            J[0, i] = dmom[i]
    integrate_positions(g, EPS, C, S, X, Y, dEPS, dC, dS, dX, dY, need_jac, n)
    length = 0.0
    st = 0  # guide 0 is held by the clamp: station 0's (zero) derivatives
    off = vside[0] * R
    px, py = X[0] + (g[0] - gc[0]) - off * S[0], Y[0] + off * C[0]
    if need_jac:
        for i in range(n):
            J[nv + 1, i] = 0.0
    for v in range(1, nv + 1):
        sv = vst[v]
        offv = vside[v] * R
        qxv, qyv = X[sv] - offv * S[sv], Y[sv] + offv * C[sv]
        cx, cy = qxv - px, qyv - py
        r[v] = ux[v - 1] * cy - uy[v - 1] * cx
        ln = math.sqrt(cx * cx + cy * cy)
        length += ln
        if need_jac:
            for i in range(n):
                dcx = (dX[sv, i] - offv * dS[sv, i]) - (dX[st, i] - off * dS[st, i])
                dcy = (dY[sv, i] + offv * dC[sv, i]) - (dY[st, i] + off * dC[st, i])
                J[v, i] = ux[v - 1] * dcy - uy[v - 1] * dcx
                J[nv + 1, i] += (cx * dcx + cy * dcy) / ln
            J[v, 1 + v] += -uy[v - 1] * cy - ux[v - 1] * cx
        px, py, st, off = qxv, qyv, sv, offv
    r[nv + 1] = length - t_main
    if ik != 0.0:  # a spring tendon: it stretches by T / k
        r[nv + 1] -= tau * ik
        if need_jac:
            J[nv + 1, 1] -= ik / R


@njit(cache=True)
def invert(A, H):
    """H = A^-1 by Gauss-Jordan elimination with partial pivoting (A is overwritten); False if singular."""
    n = A.shape[0]
    for i in range(n):
        for j in range(n):
            H[i, j] = 1.0 if i == j else 0.0
    for k in range(n):
        p = k
        big = abs(A[k, k])
        for i in range(k + 1, n):
            if abs(A[i, k]) > big:
                big, p = abs(A[i, k]), i
        if big == 0.0 or not np.isfinite(big):
            return False
        if p != k:
            for j in range(n):
                A[k, j], A[p, j] = A[p, j], A[k, j]
                H[k, j], H[p, j] = H[p, j], H[k, j]
        f = 1.0 / A[k, k]
        for j in range(n):
            A[k, j] *= f
            H[k, j] *= f
        for i in range(n):
            if i != k:
                m = A[i, k]
                if m != 0.0:
                    for j in range(n):
                        A[i, j] -= m * A[k, j]
                        H[i, j] -= m * H[k, j]
    for i in range(n):
        for j in range(n):
            if not np.isfinite(H[i, j]):
                return False
    return True
