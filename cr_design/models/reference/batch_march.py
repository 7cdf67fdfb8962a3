"""The batched shooting residual in plain NumPy: the reference that the compiled kernels are pinned to.

The same discrete equations as the single-design fast path (`cr_design.models.reduced.shooting`,
frictionless, no gravity, inextensible tendon) and as the compiled march
(`cr_design.models.batch.kernel`), written over arrays that carry the batch of designs
(`cr_design.models.batch.chain.Chain`) on their last axis. Only tests use it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from cr_design.models.batch.chain import Chain


@dataclass(frozen=True, eq=False)
class March:
    """The marched chain of a batch: residuals and geometry (scaled by L), batch on the last axis."""

    residual: NDArray[np.float64]
    """Shooting residuals, shape (V + 2, B)."""
    x: NDArray[np.float64]
    """Station x, shape (K + 1, B)."""
    y: NDArray[np.float64]
    """Station y, shape (K + 1, B)."""
    theta: NDArray[np.float64]
    """Link angles, shape (K + 1, B), rad."""
    main: NDArray[np.float64]
    """Main tendon vertices, shape (2, V + 1, B)."""


def march(chain: Chain, z: NDArray[np.float64], target: NDArray[np.float64], geometry: bool = False
          ) -> March | NDArray[np.float64]:
    """The shooting residuals of every design at ``z``; with ``geometry`` the whole `March`.

    Args:
        chain: the batch. z: shooting unknowns, shape (V + 2, B). target: (l0 - w) / L, shape (B,).
    """
    k = chain.topology.n_intervals
    nb = z.shape[1]
    cols = np.arange(nb)
    radius, g, st = chain.radius, chain.spacing, chain.vertex_station
    tension = z[1] / radius
    ux, uy = np.cos(z[2:]), np.sin(z[2:])  # (V, B)
    nv = ux.shape[0]
    nxt_x = np.concatenate([ux[1:], np.zeros((1, nb))])
    nxt_y = np.concatenate([uy[1:], np.zeros((1, nb))])
    fvx, fvy = tension * (nxt_x - ux), tension * (nxt_y - uy)  # forces at vertices 1..V
    Fx, Fy = np.zeros((k + 1, nb)), np.zeros((k + 1, nb))
    Fx[st[1:], cols] = fvx
    Fy[st[1:], cols] = fvy
    arm = (chain.vertex_side[1:, None] * radius) * np.ones((1, nb))
    Gx, Gy = np.zeros((k + 1, nb)), np.zeros((k + 1, nb))
    Gx[st[1:], cols] = arm * fvx
    Gy[st[1:], cols] = arm * fvy
    # Q_i, the force beyond interval i (i = 0..K; Q_K = 0)
    Qx = np.concatenate([np.cumsum(Fx[:0:-1], axis=0)[::-1], np.zeros((1, nb))])
    Qy = np.concatenate([np.cumsum(Fy[:0:-1], axis=0)[::-1], np.zeros((1, nb))])
    theta, cos_, sin_, eps = _stations(chain, z[0], Qx, Qy, Gx, Gy)
    tip_moment = theta.pop()
    c, s = np.asarray(cos_), np.asarray(sin_)
    th = np.asarray(theta)
    stretch = 0.5 * g * (1.0 + np.asarray(eps)) if chain.topology.axial else 0.5 * g
    x = np.concatenate([np.zeros((1, nb)), np.cumsum(stretch * (c[:-1] + c[1:]), axis=0)])
    y = np.concatenate([np.zeros((1, nb)), np.cumsum(stretch * (s[:-1] + s[1:]), axis=0)])
    px, py, pa = x[st, cols], y[st, cols], th[st, cols]
    off = chain.vertex_side[:, None] * radius
    vx = px - off * np.sin(pa)
    vy = py + off * np.cos(pa)
    cx, cy = np.diff(vx, axis=0), np.diff(vy, axis=0)
    res = np.empty((nv + 2, nb))
    res[0] = tip_moment
    res[1:nv + 1] = ux * cy - uy * cx
    res[nv + 1] = np.sqrt(cx**2 + cy**2).sum(axis=0) - target
    if not geometry:
        return res
    return March(res, x, y, th, np.stack([vx, vy]))


def _stations(chain: Chain, theta1: NDArray, Qx: NDArray, Qy: NDArray, Gx: NDArray, Gy: NDArray
              ) -> tuple[list, list, list, list]:
    """The station loop of `march` (the single-design loop of `cr_design.models.reduced.shooting.build`).

    Returns theta_0..theta_K followed by the tip moment, cos and sin of theta_0..theta_K and the
    strains of the K intervals (lists of (B,) arrays).
    """
    k = chain.topology.n_intervals
    g = chain.spacing
    axial = chain.topology.axial
    a2 = chain.alpha**2
    zero = np.zeros_like(theta1)
    theta, cos_, sin_ = [zero, theta1], [zero + 1.0], [zero]
    eps = []
    moment = theta1 / g[0]
    c, s = np.cos(theta1), np.sin(theta1)
    if axial:
        eps.append(a2 * (0.5 * (1.0 + c) * Qx[0] + 0.5 * s * Qy[0]))
    for j in range(1, k + 1):
        th = theta[j]
        cos_.append(c)
        sin_.append(s)
        b = 0.5 * g[j - 1] * (1.0 + eps[j - 1]) if axial else 0.5 * g[j - 1]
        base = moment + b * (s * Qx[j - 1] - c * Qy[j - 1]) + s * Gy[j] + c * Gx[j]
        if j == k:
            moment = base
            break
        gj, qx, qy = g[j], Qx[j], Qy[j]
        if axial:
            e = a2 * (c * qx + s * qy)
            for _ in range(2):
                a = 0.5 * gj * (1.0 + e)
                nxt = th + gj * (base + a * (s * qx - c * qy))
                e = a2 * (0.5 * (c + np.cos(nxt)) * qx + 0.5 * (s + np.sin(nxt)) * qy)
            eps.append(e)
            a = 0.5 * gj * (1.0 + e)
        else:
            a = 0.5 * gj
        moment = base + a * (s * qx - c * qy)
        new = th + gj * moment
        theta.append(new)
        c, s = np.cos(new), np.sin(new)
    theta.append(moment)
    return theta, cos_, sin_, eps
