"""The residual of several designs marched together (lanes): the station loop interleaves them.

One design's march is latency bound: each station's angle waits for the previous station's
rotation, so a core runs one residual at a fraction of its arithmetic throughput. Marching a few
designs in the same station loop (each lane its own unknowns, target, stations and holes)
overlaps their dependency chains. The equations and the order of the operations are those of the
residual of :func:`cr_design.models.batch.kernel.evaluate` (no Jacobian here: that one is
evaluated one design at a time).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from cr_design.models.batch.kernel import _FAST, _nudge, _rotate


@njit(cache=True, inline="always", fastmath=_FAST)
def _forces(z, R, P):
    """The tendon's forces at the vertices (P[2], P[3]) and beyond them (P[4], P[5]); P[0], P[1] = u."""
    n = z.shape[0]
    nv = n - 2
    tau = z[1] / R
    ux, uy, fx, fy, qsx, qsy = P[0], P[1], P[2], P[3], P[4], P[5]
    for v in range(nv):
        ux[v] = math.cos(z[2 + v])
        uy[v] = math.sin(z[2 + v])
    fx[0] = fy[0] = 0.0
    for v in range(1, nv + 1):
        nx = ux[v] if v < nv else 0.0
        ny = uy[v] if v < nv else 0.0
        fx[v] = tau * (nx - ux[v - 1])
        fy[v] = tau * (ny - uy[v - 1])
    qsx[nv + 1] = qsy[nv + 1] = 0.0
    for v in range(nv, 0, -1):
        qsx[v] = qsx[v + 1] + fx[v]
        qsy[v] = qsy[v + 1] + fy[v]


@njit(cache=True, inline="always", fastmath=_FAST)
def _closure(t_main, g, vst, vside, R, r, W, P):
    """Station positions (W[4], W[5]) from the march and the tendon residuals r[1..V+1]."""
    K = g.shape[0]
    nv = vst.shape[0] - 1
    ux, uy = P[0], P[1]
    C, S, EPS, X, Y = W[1], W[2], W[3], W[4], W[5]
    X[0], Y[0] = 0.0, 0.0
    for k in range(K):
        h = 0.5 * g[k] * (1.0 + EPS[k])
        X[k + 1] = X[k] + h * (C[k] + C[k + 1])
        Y[k + 1] = Y[k] + h * (S[k] + S[k + 1])
    length = 0.0
    st = vst[0]
    off = vside[0] * R
    px, py = X[st] - off * S[st], Y[st] + off * C[st]
    for v in range(1, nv + 1):
        sv = vst[v]
        offv = vside[v] * R
        qxv, qyv = X[sv] - offv * S[sv], Y[sv] + offv * C[sv]
        cx, cy = qxv - px, qyv - py
        r[v] = ux[v - 1] * cy - uy[v - 1] * cx
        length += math.sqrt(cx * cx + cy * cy)
        px, py, st, off = qxv, qyv, sv, offv
    r[nv + 1] = length - t_main


@njit(cache=True, fastmath=_FAST)
def residual_lanes(Z, T, G, VST, vside, R, A2, lanes, RES, W, P, ST):
    """Residuals RES[b] (and geometry W[b]) of the designs b in ``lanes``, marched together.

    Args:
        Z: unknowns, shape (B, n). T: (l0 - w) / L, (B,). G: g_k / L, (B, K). VST: vertex
            stations, (B, V + 1). vside: sides (V + 1,). R: R / L, (B,). A2: alpha^2, (B,).
        lanes: the designs to evaluate (int array). RES: (B, n). W: (B, 6, K + 1). P: (B, 6, n).
        ST: (8, len(lanes)) work space for the lanes' station state.
    """
    K = G.shape[1]
    nl = lanes.shape[0]
    TH_, C_, S_, MOM, QX, QY, EP, PTR = ST[0], ST[1], ST[2], ST[3], ST[4], ST[5], ST[6], ST[7]
    for q in range(nl):
        b = lanes[q]
        _forces(Z[b], R[b], P[b])
        Wb = W[b]
        Wb[0, 0], Wb[1, 0], Wb[2, 0] = 0.0, 1.0, 0.0
        th = Z[b, 0]
        c, s = math.cos(th), math.sin(th)
        qx, qy = P[b, 4, 1], P[b, 5, 1]
        Wb[3, 0] = A2[b] * (0.5 * (1.0 + c) * qx + 0.5 * s * qy)
        TH_[q], C_[q], S_[q], MOM[q], QX[q], QY[q], EP[q], PTR[q] = th, c, s, th / G[b, 0], qx, qy, Wb[3, 0], 1.0
    for j in range(1, K + 1):
        for q in range(nl):
            b = lanes[q]
            th, c, s, mom, qx, qy = TH_[q], C_[q], S_[q], MOM[q], QX[q], QY[q]
            Wb = W[b]
            Wb[0, j], Wb[1, j], Wb[2, j] = th, c, s
            bb = 0.5 * G[b, j - 1] * (1.0 + EP[q])
            lev = s * qx - c * qy
            base = mom + bb * lev
            ptr = int(PTR[q])
            if VST[b, ptr] == j:
                arm = vside[ptr] * R[b]
                base += arm * (s * P[b, 3, ptr] + c * P[b, 2, ptr])
                ptr += 1
                qx, qy = P[b, 4, ptr], P[b, 5, ptr]
                PTR[q], QX[q], QY[q] = ptr, qx, qy
            if j == K:
                MOM[q] = base
                continue
            gj = G[b, j]
            a2 = A2[b]
            lev = s * qx - c * qy
            e = a2 * (c * qx + s * qy)
            cn, sn, prev = c, s, 0.0
            if a2 > 0.0:
                for p in range(2):
                    a = 0.5 * gj * (1.0 + e)
                    step = gj * (base + a * lev)
                    cn, sn = _rotate(c, s, step) if p == 0 else _nudge(cn, sn, step - prev)
                    prev = step
                    e = a2 * (0.5 * (c + cn) * qx + 0.5 * (s + sn) * qy)
            Wb[3, j] = e
            EP[q] = e
            a = 0.5 * gj * (1.0 + e)
            mom = base + a * lev
            step = gj * mom
            TH_[q] = th + step
            C_[q], S_[q] = _nudge(cn, sn, step - prev) if a2 > 0.0 else _rotate(c, s, step)
            MOM[q] = mom
    for q in range(nl):
        b = lanes[q]
        RES[b, 0] = MOM[q]
        _closure(T[b], G[b], VST[b], vside, R[b], RES[b], W[b], P[b])


def lane_scratch(n_lanes: int) -> np.ndarray:
    """ST of :func:`residual_lanes`."""
    return np.zeros((8, n_lanes))
