"""The residual of a group of designs marched together (lanes), in SIMD form.

One design's march is latency bound: each station's angle waits for the previous station's
rotation. A group of `NL` designs (each lane its own unknowns, target, stations and holes)
is marched in one station loop whose body runs over the lanes, which the compiler turns into
vector instructions (two AVX2 vectors for eight lanes). For that the loop body has no branch and
every lane's data sits next to the other lanes': one flat work array per group, laid out station
by station, quantity by quantity, lane by lane (`group_work`), so that every access of the
body is at a compile-time offset from the station's row (no aliasing the compiler has to rule
out). The tendon's force beyond a station changes only at the lane's vertices (a select in
the loop); under gravity the known weight beyond the station is added to it (a static row,
`lane_loads`); the rotation series of
`cr_design.models.batch.kernel.rotate` is evaluated without its large-angle branch, and a
station where some lane's rotation is outside the series' range is recomputed for that lane with
the exact scalar code. The equations and the order of the operations are those of the residual of
`cr_design.models.batch.kernel.evaluate` (the same results to rounding; the Jacobian is
evaluated one design at a time by that kernel), rigid discs included (a station row's compliant
spacing gc: 0 in a rigid interval, where the angle stays, selected without a branch).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from cr_design.models.batch.kernel import FAST_MATH, nudge, nudge_series, rotate, rotate_series

NL = 8
"""Lanes of a group (two AVX2 vectors of four)."""
# the quantities of a station row: state entering the station (theta, cos, sin, moment), the strain
# of its interval, position; static inputs (spacing, vertex arm, alpha^2, 1 where a vertex); the
# tendon's force beyond the station, the same at a vertex (input) and the vertex's force; the
# compliant spacing (gc); the weight beyond the station's interval (gravity, static: `lane_loads`)
_TH, _C, _S, _MOM, _EPS, _X, _Y, _G, _ARM, _A2, _VM, _QX, _QY, _VQX, _VQY, _FX, _FY, _GC, _WX, _WY = range(20)
NQ = 20
ROW = NQ * NL


def group_work(n_intervals: int) -> tuple[np.ndarray, np.ndarray]:
    """The flat work array of a group ((K + 1) rows of NQ x NL) and its vertex map (NL, K + 1)."""
    return np.zeros((n_intervals + 1) * ROW), np.zeros((NL, n_intervals + 1), dtype=np.int64)


@njit(cache=True)
def group_setup(g, gc, vst, vside, R, a2, M, IM):
    """The static part of the work of a group: lane l is the design of row l of g (NL, K),
    gc (NL, K), vst (NL, V + 1), R (NL,), a2 (NL,) (`lane_setup` of every lane)."""
    for l in range(NL):
        lane_setup(l, g[l], gc[l], vst[l], vside, R[l], a2[l], M, IM)


@njit(cache=True)
def lane_setup(l, g, gc, vst, vside, R, a2, M, IM):
    """Lane l's static part of the group's work for a design (g, gc (K,), vst (V + 1,), R, a2); IM[l, j]:
    the vertex at station j (0: none), as the scalar kernel's march meets them."""
    K = g.shape[0]
    nv = vst.shape[0] - 1
    for j in range(K + 1):
        o = j * ROW + l
        for k in range(NQ):
            M[o + k * NL] = 0.0
        M[o + _G * NL] = g[j] if j < K else 0.0
        M[o + _GC * NL] = gc[j] if j < K else 0.0
        M[o + _A2 * NL] = a2
    M[_C * NL + l] = 1.0
    ptr = 1
    IM[l, 0] = 0
    for j in range(1, K + 1):
        IM[l, j] = 0
        if ptr <= nv and vst[ptr] == j:
            IM[l, j] = ptr
            M[j * ROW + _ARM * NL + l] = vside[ptr] * R
            M[j * ROW + _VM * NL + l] = 1.0
            ptr += 1


@njit(cache=True)
def lane_loads(l, gw, M):
    """Lane l's weights beyond each interval (gravity; `cr_design.models.batch.chain.Chain.weight_beyond`),
    gw (2, K + 1), into the group's work (after `lane_setup`, which zeroes them)."""
    for j in range(gw.shape[1]):
        M[j * ROW + _WX * NL + l] = gw[0, j]
        M[j * ROW + _WY * NL + l] = gw[1, j]


@njit(cache=True, inline="always", fastmath=FAST_MATH)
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


@njit(cache=True, inline="always", fastmath=FAST_MATH)
def _station(M, jm, l, exact):
    """Station j = jm + 1 of lane l: row j (and the strain of interval jm) to row j + 1 and the
    strain of interval j. Without ``exact`` branch-free (series rotations; returns 1 where a
    rotation is out of the series' range, and the row is then recomputed ``exact``, as the scalar
    kernel does). Indexed from jm >= 0: an offset the compiler knows to be non-negative (no
    wraparound), so that the lanes' accesses are consecutive."""
    p = jm * ROW + l
    o = p + ROW
    th, c, s, mom = M[o + _TH * NL], M[o + _C * NL], M[o + _S * NL], M[o + _MOM * NL]
    b = 0.5 * M[p + _G * NL] * (1.0 + M[p + _EPS * NL])
    lev = s * (M[p + _QX * NL] + M[p + _WX * NL]) - c * (M[p + _QY * NL] + M[p + _WY * NL])
    base = mom + b * lev
    base += M[o + _ARM * NL] * (s * M[o + _FY * NL] + c * M[o + _FX * NL])  # 0 where no vertex
    vm = M[o + _VM * NL] > 0.0  # a vertex: the force beyond drops its force
    qx = M[o + _VQX * NL] if vm else M[p + _QX * NL]
    qy = M[o + _VQY * NL] if vm else M[p + _QY * NL]
    M[o + _QX * NL] = qx  # the tendon's part; the weights' is static
    M[o + _QY * NL] = qy
    qx = qx + M[o + _WX * NL]
    qy = qy + M[o + _WY * NL]
    gj, a2 = M[o + _G * NL], M[o + _A2 * NL]
    lev = s * qx - c * qy
    e = a2 * (c * qx + s * qy)
    bad = False
    gcj = M[o + _GC * NL]
    rig = gcj == 0.0  # a rigid interval: the angle stays
    if exact and not a2 > 0.0:
        a = 0.5 * gj * (1.0 + e)
        mom = base + a * lev
        step = gcj * mom
        c2, s2 = rotate(c, s, step)
    else:
        a = 0.5 * gj * (1.0 + e)
        step = gj * (base + a * lev)
        if exact:
            cn, sn = rotate(c, s, step)
        else:
            cn, sn = rotate_series(c, s, step)
            bad = bad | (abs(step) > 0.25)
        prev = step
        e = a2 * (0.5 * (c + cn) * qx + 0.5 * (s + sn) * qy)
        a = 0.5 * gj * (1.0 + e)
        step = gj * (base + a * lev)
        if exact:
            cn, sn = nudge(cn, sn, step - prev)
        else:
            cn, sn = nudge_series(cn, sn, step - prev)
            bad = bad | (abs(step - prev) > 1e-3)
        prev = step
        e = a2 * (0.5 * (c + cn) * qx + 0.5 * (s + sn) * qy)
        a = 0.5 * gj * (1.0 + e)
        mom = base + a * lev
        step = gcj * mom
        bc = c if rig else cn  # rigid: the rotation by 0 from the entering angle
        bs = s if rig else sn
        dn = 0.0 if rig else step - prev
        if exact:
            c2, s2 = nudge(bc, bs, dn)
        else:
            c2, s2 = nudge_series(bc, bs, dn)
            bad = bad | (abs(dn) > 1e-3)
    n = o + ROW
    M[o + _EPS * NL] = e
    M[n + _TH * NL] = th + step
    M[n + _C * NL] = c2
    M[n + _S * NL] = s2
    M[n + _MOM * NL] = mom
    M[n + _X * NL] = M[o + _X * NL] + a * (c + c2)
    M[n + _Y * NL] = M[o + _Y * NL] + a * (s + s2)
    return bad


@njit(cache=True, fastmath=FAST_MATH)
def residual_group(Z, T, R, vst, vside, active, M, IM, P, RES, IK=None):
    """Residuals RES[l] of the lanes l with ``active[l]`` (the others are marched too, on their
    previous inputs, and left alone), the geometry in the group's work M.

    Args:
        Z: unknowns, shape (NL, n). T: (l0 - w) / L, (NL,). R: R / L, (NL,). vst: vertex
            stations, (NL, V + 1). vside: sides (V + 1,). active: (NL,) bool. M, IM: the group's
            work (`group_setup`). P: (NL, 6, n) work space. RES: (NL, n). IK: EI / (k L^3) of
            each lane's spring tendon, (NL,) (None or 0: inextensible; the kernel's ``ik``).
    """
    K = IM.shape[1] - 1
    for l in range(NL):
        if not active[l]:  # parked: theta = cos = sin = moment = 0 at every station (no rotation to redo)
            o = ROW + l
            M[o + _TH * NL] = M[o + _C * NL] = M[o + _S * NL] = M[o + _MOM * NL] = 0.0
            continue
        Pl = P[l]
        _forces(Z[l], R[l], Pl)
        M[_QX * NL + l] = Pl[4, 1]
        M[_QY * NL + l] = Pl[5, 1]
        for v in range(1, vst.shape[1]):
            j = vst[l, v]
            if IM[l, j] == v:
                o = j * ROW + l
                M[o + _FX * NL] = Pl[2, v]
                M[o + _FY * NL] = Pl[3, v]
                M[o + _VQX * NL] = Pl[4, v + 1]
                M[o + _VQY * NL] = Pl[5, v + 1]
        g0, a2 = M[_G * NL + l], M[_A2 * NL + l]
        th = Z[l, 0] if M[_GC * NL + l] != 0.0 else 0.0  # theta_1 = 0 where the first interval is rigid
        c, s = math.cos(th), math.sin(th)
        e = a2 * (0.5 * (1.0 + c) * (M[_QX * NL + l] + M[_WX * NL + l])
                  + 0.5 * s * (M[_QY * NL + l] + M[_WY * NL + l]))
        M[_EPS * NL + l] = e
        h = 0.5 * g0 * (1.0 + e)
        o = ROW + l
        M[o + _TH * NL], M[o + _C * NL], M[o + _S * NL], M[o + _MOM * NL] = th, c, s, Z[l, 0] / g0
        M[o + _X * NL] = M[_X * NL + l] + h * (M[_C * NL + l] + c)
        M[o + _Y * NL] = M[_Y * NL + l] + h * (M[_S * NL + l] + s)
    nl = IM.shape[0]  # = NL, read at run time: a loop of constant length would be unrolled, not vectorized
    for jm in range(K - 1):
        nbad = 0
        for l in range(nl):
            nbad += _station(M, jm, l, False)
        if nbad > 0:  # rare: redo the station of the lanes out of the series' range exactly
            for l in range(NL):
                if active[l] and _station(M, jm, l, False):
                    _station(M, jm, l, True)
    nv = vst.shape[1] - 1
    for l in range(NL):
        if not active[l]:
            continue
        o = K * ROW + l
        p = o - ROW
        c, s = M[o + _C * NL], M[o + _S * NL]
        b = 0.5 * M[p + _G * NL] * (1.0 + M[p + _EPS * NL])
        lev = s * (M[p + _QX * NL] + M[p + _WX * NL]) - c * (M[p + _QY * NL] + M[p + _WY * NL])
        base = M[o + _MOM * NL] + b * lev
        base += M[o + _ARM * NL] * (s * M[o + _FY * NL] + c * M[o + _FX * NL])
        r = RES[l]
        r[0] = base
        ux, uy = P[l, 0], P[l, 1]
        length = 0.0
        off = vside[0] * R[l]
        q = l  # guide 0 is held by the clamp, (g_0 - gc_0, 0) from station 0
        px = M[q + _X * NL] + (M[q + _G * NL] - M[q + _GC * NL]) - off * M[q + _S * NL]
        py = M[q + _Y * NL] + off * M[q + _C * NL]
        for v in range(1, nv + 1):
            offv = vside[v] * R[l]
            q = vst[l, v] * ROW + l
            qxv, qyv = M[q + _X * NL] - offv * M[q + _S * NL], M[q + _Y * NL] + offv * M[q + _C * NL]
            cx, cy = qxv - px, qyv - py
            r[v] = ux[v - 1] * cy - uy[v - 1] * cx
            length += math.sqrt(cx * cx + cy * cy)
            px, py = qxv, qyv
        r[nv + 1] = length - T[l]
        if IK is not None and IK[l] != 0.0:  # a spring tendon: it stretches by T / k
            r[nv + 1] -= Z[l, 1] / R[l] * IK[l]


@njit(cache=True)
def export(M, l, W):
    """Lane l's geometry of the last march into W (6, K + 1): cos, sin, x, y of the stations (rows 1, 2, 4, 5)."""
    for j in range(W.shape[1]):
        o = j * ROW + l
        W[1, j] = M[o + _C * NL]
        W[2, j] = M[o + _S * NL]
        W[4, j] = M[o + _X * NL]
        W[5, j] = M[o + _Y * NL]


@njit(cache=True, inline="always", fastmath=FAST_MATH)
def _forces_friction(z, R, P):
    """`_forces` with one tension per piece (z = theta_1, tau_1..tau_V, phi_1..phi_V;
    `cr_design.models.batch.friction_kernel`): each piece pulls its two end points together."""
    nv = (z.shape[0] - 1) // 2
    ux, uy, fx, fy, qsx, qsy = P[0], P[1], P[2], P[3], P[4], P[5]
    for v in range(nv):
        ux[v] = math.cos(z[1 + nv + v])
        uy[v] = math.sin(z[1 + nv + v])
    fx[0] = fy[0] = 0.0
    for v in range(1, nv + 1):
        tn = z[1 + v] / R if v < nv else 0.0
        nx = ux[v] if v < nv else 0.0
        ny = uy[v] if v < nv else 0.0
        tp = z[v] / R
        fx[v] = tn * nx - tp * ux[v - 1]
        fy[v] = tn * ny - tp * uy[v - 1]
    qsx[nv + 1] = qsy[nv + 1] = 0.0
    for v in range(nv, 0, -1):
        qsx[v] = qsx[v + 1] + fx[v]
        qsy[v] = qsy[v + 1] + fy[v]


@njit(cache=True, fastmath=FAST_MATH)
def residual_group_friction(Z, T, R, vst, vside, active, M, IM, P, RES, CG, IK=None):
    """`residual_group` of the friction shooting system on a slip branch (the residual of
    `cr_design.models.batch.friction_kernel.evaluate` without stuck guides).

    Args:
        Z: unknowns, shape (NL, 2 V + 1). T: the taut tendon's length / L, (NL,). R: R / L, (NL,).
            vst: vertex stations, (NL, V + 1). vside: each lane's taut tendon's sides, (NL, V + 1)
            (lane_setup with the same). active: (NL,) bool. M, IM: the group's work. P: (NL, 6, n)
            work space. RES: (NL, n). CG: the slip law's c_g per lane and guide, (NL, V - 1).
            IK: EI / (k L^3) of each lane's spring tendon, (NL,) (None or 0: inextensible;
            `cr_design.models.batch.friction_kernel.evaluate`'s ``ik``).
    """
    K = IM.shape[1] - 1
    for l in range(NL):
        if not active[l]:
            o = ROW + l
            M[o + _TH * NL] = M[o + _C * NL] = M[o + _S * NL] = M[o + _MOM * NL] = 0.0
            continue
        Pl = P[l]
        _forces_friction(Z[l], R[l], Pl)
        M[_QX * NL + l] = Pl[4, 1]
        M[_QY * NL + l] = Pl[5, 1]
        for v in range(1, vst.shape[1]):
            j = vst[l, v]
            if IM[l, j] == v:
                o = j * ROW + l
                M[o + _FX * NL] = Pl[2, v]
                M[o + _FY * NL] = Pl[3, v]
                M[o + _VQX * NL] = Pl[4, v + 1]
                M[o + _VQY * NL] = Pl[5, v + 1]
        g0, a2 = M[_G * NL + l], M[_A2 * NL + l]
        th = Z[l, 0] if M[_GC * NL + l] != 0.0 else 0.0  # theta_1 = 0 where the first interval is rigid
        c, s = math.cos(th), math.sin(th)
        e = a2 * (0.5 * (1.0 + c) * (M[_QX * NL + l] + M[_WX * NL + l])
                  + 0.5 * s * (M[_QY * NL + l] + M[_WY * NL + l]))
        M[_EPS * NL + l] = e
        h = 0.5 * g0 * (1.0 + e)
        o = ROW + l
        M[o + _TH * NL], M[o + _C * NL], M[o + _S * NL], M[o + _MOM * NL] = th, c, s, Z[l, 0] / g0
        M[o + _X * NL] = M[_X * NL + l] + h * (M[_C * NL + l] + c)
        M[o + _Y * NL] = M[_Y * NL + l] + h * (M[_S * NL + l] + s)
    nl = IM.shape[0]
    for jm in range(K - 1):
        nbad = 0
        for l in range(nl):
            nbad += _station(M, jm, l, False)
        if nbad > 0:
            for l in range(NL):
                if active[l] and _station(M, jm, l, False):
                    _station(M, jm, l, True)
    nv = vst.shape[1] - 1
    for l in range(NL):
        if not active[l]:
            continue
        o = K * ROW + l
        p = o - ROW
        c, s = M[o + _C * NL], M[o + _S * NL]
        b = 0.5 * M[p + _G * NL] * (1.0 + M[p + _EPS * NL])
        lev = s * (M[p + _QX * NL] + M[p + _WX * NL]) - c * (M[p + _QY * NL] + M[p + _WY * NL])
        base = M[o + _MOM * NL] + b * lev
        base += M[o + _ARM * NL] * (s * M[o + _FY * NL] + c * M[o + _FX * NL])
        r = RES[l]
        z = Z[l]
        r[0] = base
        ux, uy = P[l, 0], P[l, 1]
        length = tl = 0.0
        off = vside[l, 0] * R[l]
        q = l  # guide 0 is held by the clamp, (g_0 - gc_0, 0) from station 0
        px = M[q + _X * NL] + (M[q + _G * NL] - M[q + _GC * NL]) - off * M[q + _S * NL]
        py = M[q + _Y * NL] + off * M[q + _C * NL]
        for v in range(1, nv + 1):
            offv = vside[l, v] * R[l]
            q = vst[l, v] * ROW + l
            qxv, qyv = M[q + _X * NL] - offv * M[q + _S * NL], M[q + _Y * NL] + offv * M[q + _C * NL]
            cx, cy = qxv - px, qyv - py
            r[v] = ux[v - 1] * cy - uy[v - 1] * cx
            ln = math.sqrt(cx * cx + cy * cy)
            length += ln
            tl += z[v] * ln
            px, py = qxv, qyv
        r[nv + 1] = length - T[l]
        if IK is not None and IK[l] != 0.0:  # a spring tendon: it stretches by its length-weighted mean tension / k
            r[nv + 1] -= tl / (R[l] * length) * IK[l]
        for gi in range(nv - 1):
            d = z[2 + nv + gi] - z[1 + nv + gi]
            r[nv + 2 + gi] = z[2 + gi] - z[1 + gi] * math.exp(CG[l, gi] * abs(d))
