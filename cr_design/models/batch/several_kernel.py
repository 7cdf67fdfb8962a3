"""Compiled march of several tendons: the shooting residual of `cr_design.models.batch.kernel`, loaded by T tendons.

The rod is the same Hencky chain (thin discs, weightless, inextensible tendons, axial strain as
`cr_design.models.batch.kernel`), the same discrete equations as the reduced model's several-tendon
system (`cr_design.models.reduced.several`) without friction: marched from the clamp once each
tendon's tension and the directions of every straight piece of every tendon are known. Tendon t
runs through its vertices (its guide holes at its signed offset on discs 0..end_disc, the centreline
at its crossing midpoints); a vertex pulls the rod with tau_t (u_out - u_in) (u_out = 0 at the
tendon's end disc), so a tendon ending at disc k loads the rod below k only, and the loads at a
station are the sum over the vertices that sit there (`lst`: the distinct loaded stations).
Vertex 0 of every tendon (the base guide) is held by the clamp.

Unknowns z (n = 1 + T + P): theta_1, the scaled tension of each tendon times its offset (tau_t ``rt[t]``, tau_t = T_t L^2 / EI,
``rt[t]`` = R_t / L), the directions phi_p of all P pieces (tendon-major).
Residuals: the free-end moment; per tendon the path length minus (l0_t - w) / L if it is taut, its
scaled tension z_{1+t} if it is slack; per piece u_p x (chord p). ``evaluate_several`` also returns
each tendon's path (scaled) for the active-set rule.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from cr_design.models.batch.kernel import FAST_MATH, integrate_positions, nudge, rotate


@njit(cache=True, fastmath=FAST_MATH)
def evaluate_several(z, tgt, taut, g, a2, vst, voff, vstart, rt, lst, vslot, need_jac, r, J, W, D, paths):
    """Residual ``r`` (n,) at ``z`` and, with ``need_jac``, the Jacobian ``J`` (n, n).

    Args:
        z: unknowns (n,). tgt: (l0_t - w) / L per tendon (T,). taut: whether tendon t is taut (T,).
        g: g_k / L (K,). a2: alpha^2 (0: inextensible rod). vst: station of every vertex, tendon-major
            (NV,). voff: signed offset / L of every vertex, 0 at a crossing (NV,). vstart: first vertex
            of each tendon (T + 1,). rt: tension scale R_t / L (T,). lst: the loaded stations, increasing
            (S,). vslot: the slot in ``lst`` of each vertex (-1 for the base guides) (NV,).
        W: (6, K + 1) work space, filled with theta, cos, sin, strain, x, y of the stations. D: (6, K + 1, n)
            their derivatives. paths: filled with each tendon's path / L (T,).
    """
    if need_jac:
        _jacobian(z, tgt, taut, g, a2, vst, voff, vstart, rt, lst, vslot, r, J, W, D, paths)
    else:
        _residual(z, tgt, taut, g, a2, vst, voff, vstart, rt, lst, vslot, r, J, W, D, paths)


@njit(cache=True, fastmath=FAST_MATH)
def _residual(z, tgt, taut, g, a2, vst, voff, vstart, rt, lst, vslot, r, J, W, D, paths):
    """The residual alone (the march compiled without its derivative code)."""
    _march(z, tgt, taut, g, a2, vst, voff, vstart, rt, lst, vslot, False, r, J, W, D, paths)


@njit(cache=True, fastmath=FAST_MATH)
def _jacobian(z, tgt, taut, g, a2, vst, voff, vstart, rt, lst, vslot, r, J, W, D, paths):
    """Residual and Jacobian."""
    _march(z, tgt, taut, g, a2, vst, voff, vstart, rt, lst, vslot, True, r, J, W, D, paths)


@njit(cache=True, inline="always", fastmath=FAST_MATH)
def _loads(z, T, vst, vstart, voff, rt, vslot, S, need_jac, m, ux, uy):
    """The summed vertex forces F and their moments about the disc centres G of the S loaded
    stations, and the forces beyond each slot Q (S + 1), with their derivatives (m = n or 0)."""
    n = z.shape[0]
    F = np.zeros((4, S))  # fx, fy, offset * fx, offset * fy
    dF = np.zeros((4, S, m))
    for t in range(T):
        tau = z[1 + t] / rt[t]
        last = vstart[t + 1] - 1
        for v in range(vstart[t] + 1, last + 1):
            k = vslot[v]
            nx = ux[v] if v < last else 0.0
            ny = uy[v] if v < last else 0.0
            fx = tau * (nx - ux[v - 1])
            fy = tau * (ny - uy[v - 1])
            arm = voff[v]
            F[0, k] += fx
            F[1, k] += fy
            F[2, k] += arm * fx
            F[3, k] += arm * fy
            if need_jac:
                ip = v - 1 - t + 1 + T  # the unknown of the piece that ends here
                ax, ay = (nx - ux[v - 1]) / rt[t], (ny - uy[v - 1]) / rt[t]
                dF[0, k, 1 + t] += ax
                dF[1, k, 1 + t] += ay
                dF[2, k, 1 + t] += arm * ax
                dF[3, k, 1 + t] += arm * ay
                bx, by = tau * uy[v - 1], -tau * ux[v - 1]
                dF[0, k, ip] += bx
                dF[1, k, ip] += by
                dF[2, k, ip] += arm * bx
                dF[3, k, ip] += arm * by
                if v < last:
                    cx, cy = -tau * uy[v], tau * ux[v]
                    dF[0, k, ip + 1] += cx
                    dF[1, k, ip + 1] += cy
                    dF[2, k, ip + 1] += arm * cx
                    dF[3, k, ip + 1] += arm * cy
    Q = np.zeros((2, S + 1))
    dQ = np.zeros((2, S + 1, m))
    for k in range(S - 1, -1, -1):
        Q[0, k] = Q[0, k + 1] + F[0, k]
        Q[1, k] = Q[1, k + 1] + F[1, k]
        if need_jac:
            for i in range(n):
                dQ[0, k, i] = dQ[0, k + 1, i] + dF[0, k, i]
                dQ[1, k, i] = dQ[1, k + 1, i] + dF[1, k, i]
    return F, dF, Q, dQ


@njit(cache=True, inline="always", fastmath=FAST_MATH)
def _march(z, tgt, taut, g, a2, vst, voff, vstart, rt, lst, vslot, need_jac, r, J, W, D, paths):
    """The body of `evaluate_several` (inlined, so that a constant ``need_jac`` removes the unused branch)."""
    K = g.shape[0]
    T = tgt.shape[0]
    NV = vst.shape[0]
    S = lst.shape[0]
    n = z.shape[0]
    m = n if need_jac else 0
    ux, uy = np.zeros(NV), np.zeros(NV)  # the direction of the piece that starts at vertex v
    for t in range(T):
        for v in range(vstart[t], vstart[t + 1] - 1):
            ux[v] = math.cos(z[1 + T + v - t])
            uy[v] = math.sin(z[1 + T + v - t])
    F, dF, Q, dQ = _loads(z, T, vst, vstart, voff, rt, vslot, S, need_jac, m, ux, uy)
    dth, dc, ds, dmom, dbase = np.zeros(m), np.zeros(m), np.zeros(m), np.zeros(m), np.zeros(m)
    dqx, dqy, de, dlev, dnxt = np.zeros(m), np.zeros(m), np.zeros(m), np.zeros(m), np.zeros(m)
    TH, C, SN, EPS, X, Y = W[0], W[1], W[2], W[3], W[4], W[5]
    dTH, dC, dS, dEPS, dX, dY = D[0], D[1], D[2], D[3], D[4], D[5]
    TH[0], C[0], SN[0] = 0.0, 1.0, 0.0
    th = z[0]
    c, s = math.cos(th), math.sin(th)
    if need_jac:
        for i in range(n):
            dTH[0, i] = 0.0
            dC[0, i] = 0.0
            dS[0, i] = 0.0
        dth[0] = 1.0
        dc[0] = -s
        ds[0] = c
        dmom[0] = 1.0 / g[0]
        for i in range(n):
            dqx[i] = dQ[0, 0, i]
            dqy[i] = dQ[1, 0, i]
    mom = z[0] / g[0]
    ptr = 0  # the first loaded slot beyond the current interval
    qx, qy = Q[0, 0], Q[1, 0]
    EPS[0] = a2 * (0.5 * (1.0 + c) * qx + 0.5 * s * qy)
    if need_jac:
        for i in range(n):
            dEPS[0, i] = a2 * (0.5 * dc[i] * qx + 0.5 * (1.0 + c) * dqx[i] + 0.5 * ds[i] * qy + 0.5 * s * dqy[i])
    for j in range(1, K + 1):
        TH[j], C[j], SN[j] = th, c, s
        b = 0.5 * g[j - 1] * (1.0 + EPS[j - 1])
        lev = s * qx - c * qy  # lever of the previous interval's force
        base = mom + b * lev
        if need_jac:
            hb = 0.5 * g[j - 1]
            for i in range(n):
                dTH[j, i], dC[j, i], dS[j, i] = dth[i], dc[i], ds[i]
                dbase[i] = dmom[i] + hb * dEPS[j - 1, i] * lev + b * (ds[i] * qx + s * dqx[i] - dc[i] * qy - c * dqy[i])
        if ptr < S and lst[ptr] == j:  # loaded: the moments of its forces about the disc centre; Q drops them
            base += s * F[3, ptr] + c * F[2, ptr]
            if need_jac:
                for i in range(n):
                    dbase[i] += ds[i] * F[3, ptr] + s * dF[3, ptr, i] + dc[i] * F[2, ptr] + c * dF[2, ptr, i]
            ptr += 1
            qx, qy = Q[0, ptr], Q[1, ptr]
            if need_jac:
                for i in range(n):
                    dqx[i] = dQ[0, ptr, i]
                    dqy[i] = dQ[1, ptr, i]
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
        if a2 > 0.0:  # two fixed-point passes, as kernel.py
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
        step = gj * mom
        th = th + step
        c, s = nudge(cn, sn, step - prev) if a2 > 0.0 else rotate(c, s, step)
        if need_jac:
            for i in range(n):
                dEPS[j, i] = de[i]
                dmom[i] = dbase[i] + 0.5 * gj * de[i] * lev + a * dlev[i]
                dth[i] = dth[i] + gj * dmom[i]
                dc[i] = -s * dth[i]
                ds[i] = c * dth[i]
    r[0] = mom
    if need_jac:
        for i in range(n):
            J[0, i] = dmom[i]
    integrate_positions(g, EPS, C, SN, X, Y, dEPS, dC, dS, dX, dY, need_jac, n)
    _tendons(z, tgt, taut, vst, voff, vstart, need_jac, r, J, W, D, paths, ux, uy)


@njit(cache=True, inline="always", fastmath=FAST_MATH)
def _tendons(z, tgt, taut, vst, voff, vstart, need_jac, r, J, W, D, paths, ux, uy):
    """The tendons' residuals (alignment per piece, length or tension per tendon) on the marched chain."""
    T = tgt.shape[0]
    n = z.shape[0]
    C, SN, X, Y = W[1], W[2], W[4], W[5]
    dC, dS, dX, dY = D[1], D[2], D[4], D[5]
    for t in range(T):
        length = 0.0
        v0 = vstart[t]
        st = vst[v0]
        off = voff[v0]
        px, py = X[st] - off * SN[st], Y[st] + off * C[st]
        if need_jac:
            for i in range(n):
                J[1 + t, i] = 0.0
        for v in range(v0 + 1, vstart[t + 1]):
            sv = vst[v]
            offv = voff[v]
            qx, qy = X[sv] - offv * SN[sv], Y[sv] + offv * C[sv]
            cx, cy = qx - px, qy - py
            row = 1 + T + v - 1 - t
            r[row] = ux[v - 1] * cy - uy[v - 1] * cx
            ln = math.sqrt(cx * cx + cy * cy)
            length += ln
            if need_jac:
                for i in range(n):
                    dcx = (dX[sv, i] - offv * dS[sv, i]) - (dX[st, i] - off * dS[st, i])
                    dcy = (dY[sv, i] + offv * dC[sv, i]) - (dY[st, i] + off * dC[st, i])
                    J[row, i] = ux[v - 1] * dcy - uy[v - 1] * dcx
                    if taut[t]:
                        J[1 + t, i] += (cx * dcx + cy * dcy) / ln
                J[row, row] += -uy[v - 1] * cy - ux[v - 1] * cx
            px, py, st, off = qx, qy, sv, offv
        paths[t] = length
        if taut[t]:
            r[1 + t] = length - tgt[t]
        else:
            r[1 + t] = z[1 + t]
            if need_jac:
                J[1 + t, 1 + t] = 1.0
