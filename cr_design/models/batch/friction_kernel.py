"""Compiled kernel of the batched solver with capstan friction: the shooting march with one tension
per tendon piece and its forward-mode derivatives.

The same discrete equations as the single-design friction shooting system
(`cr_design.models.reduced.shooting.build` with ``friction=True``, thin or rigid discs, with or
without gravity, inextensible or spring tendon; `cr_design.models.reduced.friction`): each piece
pulls its two end points toward each other with its own tension, the chain is marched from the
clamp as in the frictionless kernel (`cr_design.models.batch.kernel`, whose rotations it shares,
and so the weights beyond each interval, ``gw``) and the residual gains one row per guide point.

Unknowns z (n = 2 V + 1): theta_1, tau_1..tau_V (tau_g = T_g R L / EI), the directions
phi_1..phi_V of the taut tendon's straight pieces. Residuals: the free-end moment, u_g x (chord g)
for g = 1..V, path length - target (less the stretch of a spring tendon, its pieces' length-weighted
mean tension / k), then per guide g = 1..V-1 (between pieces g and g + 1) the slip
law tau_{g+1} - tau_g exp(c_g |phi_{g+1} - phi_g|) (c_g = -mu winding, +mu releasing) or, where
the tendon sticks there, (length of tendon beyond the guide) - its frozen value.

The taut tendon is the main one (sides ``vside``) or, for a negative winding, the antagonist: the
caller passes the mirrored sides -vside, which is all that changes (the holes' offsets and the
moment arms; NOTES.md: the antagonist is the main tendon's mirror).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from cr_design.models.batch.kernel import FAST_MATH, integrate_positions, nudge, rotate


@njit(cache=True, fastmath=FAST_MATH)
def evaluate(z, target, g, gc, vst, vside, R, a2, cg, stuck, beyond, need_jac, r, J, W, D, gw=None, ik=0.0):
    """Residual ``r`` (n,) at ``z`` and, with ``need_jac``, the Jacobian ``J`` (n, n).

    Args:
        z: unknowns (n,) = (theta_1, tau_1..tau_V, phi_1..phi_V). target: the taut tendon's
            length / L, (l0 - |w|) / L. g: g_k / L (K,). gc: g_k / L times the compliance (K,). vst: (V + 1,).
            vside: the taut tendon's side at each vertex, 0 at a crossing (V + 1,). R: R / L.
            a2: alpha^2 (0: inextensible rod). cg: the slip law's c_g per guide (V - 1,).
            stuck: 1.0 where the tendon sticks at the guide (V - 1,). beyond: frozen scaled
            length beyond each stuck guide (V - 1,). W: (6, K + 1) work space, filled with
            theta, cos, sin, strain, x, y of the stations. D: (6, K + 1, n) their derivatives.
        gw: gravity, the weight beyond each interval (2, K + 1), scaled (None: no gravity).
        ik: EI / (k L^3) of a spring tendon of stiffness k (0: inextensible): the length row is
            path / L - target - (mean T L^2 / EI) ik, the mean weighted by the pieces' lengths
            (the reduced model's spring law, `cr_design.models.reduced.shooting`).
    """
    loads = np.zeros((2, g.shape[0] + 1)) if gw is None else gw
    evaluate_into(z, target, g, gc, vst, vside, R, a2, loads, cg, stuck, beyond, need_jac, r, J, W, D, work(z.shape[0]), ik)


@njit(cache=True)
def work(n):
    """The work space of `evaluate_into` for n unknowns: (P (8, V + 2), Q (4, V + 2, n), E (10 + V, n))."""
    nv = (n - 1) // 2
    return np.zeros((8, nv + 2)), np.zeros((4, nv + 2, n)), np.zeros((10 + nv, n))


@njit(cache=True, fastmath=FAST_MATH)
def evaluate_into(z, target, g, gc, vst, vside, R, a2, gw, cg, stuck, beyond, need_jac, r, J, W, D, wk, ik=0.0):
    """`evaluate` with the loads ``gw`` (2, K + 1) and its work space ``wk`` (`work`) given: nothing is allocated."""
    if need_jac:
        _jacobian(z, target, g, gc, vst, vside, R, a2, gw, cg, stuck, beyond, r, J, W, D, wk, ik)
    else:
        _residual(z, target, g, gc, vst, vside, R, a2, gw, cg, stuck, beyond, r, J, W, D, wk, ik)


@njit(cache=True, fastmath=FAST_MATH)
def _residual(z, target, g, gc, vst, vside, R, a2, gw, cg, stuck, beyond, r, J, W, D, wk, ik):
    """The residual alone (the march compiled without its derivative code)."""
    _march(z, target, g, gc, vst, vside, R, a2, gw, cg, stuck, beyond, False, r, J, W, D, wk, ik)


@njit(cache=True, fastmath=FAST_MATH)
def _jacobian(z, target, g, gc, vst, vside, R, a2, gw, cg, stuck, beyond, r, J, W, D, wk, ik):
    """Residual and Jacobian."""
    _march(z, target, g, gc, vst, vside, R, a2, gw, cg, stuck, beyond, True, r, J, W, D, wk, ik)


@njit(cache=True, inline="always", fastmath=FAST_MATH)
def _march(z, target, g, gc, vst, vside, R, a2, gw, cg, stuck, beyond, need_jac, r, J, W, D, wk, ik):
    """The body of `evaluate` (inlined, so that a constant ``need_jac`` removes the unused branch)."""
    K = g.shape[0]
    nv = vst.shape[0] - 1
    n = 2 * nv + 1
    ph = 1 + nv  # index of phi_1 in z
    P, Q, E = wk
    ux, uy, T, fx, fy, qsx, qsy, ln = P[0], P[1], P[2], P[3], P[4], P[5], P[6], P[7]
    dfx, dfy, dqsx, dqsy = Q[0], Q[1], Q[2], Q[3]
    dth, dc, ds, dmom, dbase, dqx, dqy, de, dlev, dnxt = E[0], E[1], E[2], E[3], E[4], E[5], E[6], E[7], E[8], E[9]
    dln = E[10:]
    if need_jac:
        for v in range(nv + 2):
            for i in range(n):
                dfx[v, i] = dfy[v, i] = dqsx[v, i] = dqsy[v, i] = 0.0
        for i in range(n):
            dth[i] = dc[i] = ds[i] = dmom[i] = 0.0
    for v in range(nv):
        ux[v] = math.cos(z[ph + v])
        uy[v] = math.sin(z[ph + v])
        T[v] = z[1 + v] / R
    fx[0] = fy[0] = 0.0
    for v in range(1, nv + 1):  # each piece pulls its two end points toward each other
        tn = T[v] if v < nv else 0.0
        nx = ux[v] if v < nv else 0.0
        ny = uy[v] if v < nv else 0.0
        fx[v] = tn * nx - T[v - 1] * ux[v - 1]
        fy[v] = tn * ny - T[v - 1] * uy[v - 1]
        if need_jac:
            dfx[v, v] = -ux[v - 1] / R
            dfy[v, v] = -uy[v - 1] / R
            dfx[v, ph + v - 1] = T[v - 1] * uy[v - 1]
            dfy[v, ph + v - 1] = -T[v - 1] * ux[v - 1]
            if v < nv:
                dfx[v, 1 + v] = nx / R
                dfy[v, 1 + v] = ny / R
                dfx[v, ph + v] = -tn * ny
                dfy[v, ph + v] = tn * nx
    qsx[nv + 1] = qsy[nv + 1] = 0.0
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
        if a2 > 0.0:  # two fixed-point passes (as the frictionless kernel)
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
        ln[v - 1] = math.sqrt(cx * cx + cy * cy)
        length += ln[v - 1]
        if need_jac:
            for i in range(n):
                dcx = (dX[sv, i] - offv * dS[sv, i]) - (dX[st, i] - off * dS[st, i])
                dcy = (dY[sv, i] + offv * dC[sv, i]) - (dY[st, i] + off * dC[st, i])
                J[v, i] = ux[v - 1] * dcy - uy[v - 1] * dcx
                dln[v - 1, i] = (cx * dcx + cy * dcy) / ln[v - 1]
                J[nv + 1, i] += dln[v - 1, i]
            J[v, ph + v - 1] += -uy[v - 1] * cy - ux[v - 1] * cx
        px, py, st, off = qxv, qyv, sv, offv
    r[nv + 1] = length - target
    if ik != 0.0:
        _spring(T, ln, dln, length, nv, R, ik, need_jac, r, J)
    _guides(z, nv, ln, dln, cg, stuck, beyond, need_jac, r, J)


@njit(cache=True, inline="always", fastmath=FAST_MATH)
def _spring(T, ln, dln, length, nv, R, ik, need_jac, r, J):
    """A spring tendon's stretch in the length row: (sum_g T_g l_g / length) ik, the pieces'
    tensions T (scaled, T L^2 / EI) weighted by their lengths ln (scaled by L; derivatives dln)."""
    n = 2 * nv + 1
    tl = 0.0
    for v in range(nv):
        tl += T[v] * ln[v]
    mean = tl / length
    r[nv + 1] -= mean * ik
    if need_jac:
        f = ik / length
        for i in range(n):
            acc = 0.0
            for v in range(nv):
                acc += T[v] * dln[v, i]
            J[nv + 1, i] -= f * (acc - mean * J[nv + 1, i])
        for v in range(nv):
            J[nv + 1, 1 + v] -= f * ln[v] / R


@njit(cache=True, inline="always", fastmath=FAST_MATH)
def _guides(z, nv, ln, dln, cg, stuck, beyond, need_jac, r, J):
    """The guide rows nv + 2 .. 2 nv: the slip law, or the frozen length beyond a stuck guide."""
    n = 2 * nv + 1
    ph = 1 + nv
    tail = 0.0  # the length of tendon beyond guide gi: pieces gi + 1 .. nv - 1 (0-based)
    for gi in range(nv - 2, -1, -1):
        row = nv + 2 + gi
        tail += ln[gi + 1]
        if need_jac:
            for i in range(n):
                J[row, i] = 0.0
        if stuck[gi] > 0.0:
            r[row] = tail - beyond[gi]
            if need_jac:
                for p in range(gi + 1, nv):
                    for i in range(n):
                        J[row, i] += dln[p, i]
            continue
        d = z[ph + gi + 1] - z[ph + gi]
        f = math.exp(cg[gi] * abs(d))
        r[row] = z[2 + gi] - z[1 + gi] * f
        if need_jac:
            J[row, 2 + gi] = 1.0
            J[row, 1 + gi] = -f
            sg = 1.0 if d > 0.0 else (-1.0 if d < 0.0 else 0.0)
            dd = -z[1 + gi] * f * cg[gi] * sg  # d row / d (phi_{g+1} - phi_g)
            J[row, ph + gi + 1] = dd
            J[row, ph + gi] = -dd
