"""Several tendons: the equations of `cr_design.models.reduced.several` condensed by shooting.

The one-tendon fast path (`cr_design.models.reduced.shooting`) marches the chain's stationarity
conditions from the clamp to the tip once the loads on the stations are known. With several tendons
the loads at a station are the sum over the tendons that have a vertex there: tendon t's piece i
(vertices i, i + 1, direction u_{t,i} = (cos phi_{t,i}, sin phi_{t,i}), scaled tension tau_{t,i})
pulls vertex i toward i + 1, so the rod takes

    f_{t,i} = tau_{t,i} u_{t,i} - tau_{t,i-1} u_{t,i-1}                (vertex 0, the base hole: no effect)

at the station of the vertex, and the moment -o_{t,i} t_j . f_{t,i} of the guide offset o_{t,i}
(its signed offset / L; 0 at a crossing point). A tendon ending at disc k has no vertex beyond k,
so it loads only the rod below k. The march (shooting.py's, with thin discs):

    M_{j+1/2} = M_{j-1/2} - t'_j . (a_j Q_j + b_j Q_{j-1}) - m_j,   theta_{j+1} = theta_j + g_j M_{j+1/2}
    eps_j = alpha^2 (t_j + t_{j+1}) / 2 . Q_j                          (axial strain; a fixed point in theta_{j+1})

Unknowns z: theta_1, then the tension moments sigma = tau r_t (r_t = R_t / L the tendon's
offset; one per frictionless tendon, one per piece of a tendon with friction), then phi_{t,i} of
every piece of every tendon. Residuals: the free-end moment M_{K+1/2}; u_{t,i} x (actual chord i)
per piece; per tendon its path length minus its target (taut) or its first tension (slack, the
``taut`` flag of `several.system`); per inner vertex of a tendon with friction the slip law
tau_{i+1} = tau_i exp(c |phi_{i+1} - phi_i|) (`several.system`'s turn, at a solution where every
u_{t,i} points along its chord). These are exactly `several.system`'s equations with the chain's
2 K variables eliminated: 1 + T + P unknowns (P pieces; with friction up to 1 + 2 P) instead of
2 K + P. The parameter vector is `several.system`'s.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from cr_design.models.reduced import kinematics as kin
from cr_design.models.reduced import several
from cr_design.models.reduced.codegen import ForwardDifferenceJacobian
from cr_design.models.reduced.several import SeveralPrepared, SeveralTopology
from cr_design.models.reduced.shooting import SYMBOLIC_JACOBIAN_WORK, Buffered, interval_moment

#: Newton steps after convergence (`_polish`).
POLISH = 2
#: Fixed-point passes for the axial strain of an interval (its factor ~ g^2 tau alpha^2 is < 1e-4).
FIXED_POINT = 3


@dataclass(frozen=True)
class CondensedTopology:
    """What fixes the structure of the condensed system: the full system's topology and which tendons have friction."""

    base: SeveralTopology
    friction: tuple[bool, ...]
    """Per tendon: one tension per piece (friction) or one for the tendon."""

    @property
    def n_tensions(self) -> tuple[int, ...]:
        """Tension unknowns of each tendon."""
        return tuple(n if f else 1 for n, f in zip(self.base.pieces, self.friction))

    @property
    def n_z(self) -> int:
        return 1 + sum(self.n_tensions) + sum(self.base.pieces)

    def tension_slices(self) -> list[slice]:
        """Each tendon's tension moments in z."""
        out, at = [], 1
        for n in self.n_tensions:
            out.append(slice(at, at + n))
            at += n
        return out

    def phi_slices(self) -> list[slice]:
        """Each tendon's piece directions in z."""
        out, at = [], 1 + sum(self.n_tensions)
        for n in self.base.pieces:
            out.append(slice(at, at + n))
            at += n
        return out


def condensed_topology(prep: SeveralPrepared) -> CondensedTopology:
    """The condensed topology of a prepared design."""
    return CondensedTopology(prep.topology, tuple(bool(r.friction_coefficient > 0.0) for r in prep.design.routes))


@dataclass(frozen=True)
class Condensed:
    """The compiled condensed system of one topology.

    ``resid(z, p)`` (n_z,), ``jac(z, p)`` (n_z, n_z), ``full(z, p)``: [x (the full system's chain variables,
    theta_1..theta_K then u), tau (every piece's scaled tension, `several.system`'s order), along (u . chord
    per piece), X, Y, TH (K + 1), strain (K or 0), paths (T), then each tendon's vertices (2, V_t)].
    """

    topology: CondensedTopology
    resid: Any
    jac: Any
    full: Any
    symbolic_jacobian: bool


@functools.lru_cache(maxsize=16)
def build(topo: CondensedTopology) -> Condensed:
    """The condensed system's CasADi functions (see the module docstring), built once per topology."""
    import casadi as cs

    base = topo.base
    k = base.n_intervals
    z = cs.SX.sym("z", topo.n_z)
    p = cs.SX.sym("p", several.n_params(base))
    g, alpha, fx, fy, tendons = several.unpack(base, p, cs)
    Fx, Fy, Gx, Gy = fx, fy, cs.SX.zeros(k + 1), cs.SX.zeros(k + 1)
    dirs, taus = [], []
    for (sel, off, _, _, _), ts, ps, fr in zip(tendons, topo.tension_slices(), topo.phi_slices(), topo.friction):
        r_t = cs.fabs(off[0])
        phi = [z[i] for i in range(ps.start, ps.stop)]
        n = len(phi)
        tau = [z[i] / r_t for i in range(ts.start, ts.stop)] if fr else [z[ts.start] / r_t] * n
        ux, uy = [cs.cos(a) for a in phi], [cs.sin(a) for a in phi]
        fvx = cs.vertcat(*[(tau[i] * ux[i] if i < n else 0.0) - tau[i - 1] * ux[i - 1] for i in range(1, n + 1)])
        fvy = cs.vertcat(*[(tau[i] * uy[i] if i < n else 0.0) - tau[i - 1] * uy[i - 1] for i in range(1, n + 1)])
        scatter = sel[1:, :].T  # (K + 1) x (V - 1): vertex 0 is the base hole on the clamp
        o = off[1:]
        Fx, Fy = Fx + cs.mtimes(scatter, fvx), Fy + cs.mtimes(scatter, fvy)
        Gx, Gy = Gx + cs.mtimes(scatter, o * fvx), Gy + cs.mtimes(scatter, o * fvy)
        dirs.append((phi, ux, uy))
        taus.append(tau)
    theta, eps, tip_moment = march(k, base.axial, g, alpha, z[0], Fx, Fy, Gx, Gy, cs)
    xs, ys = kin.chain_positions(theta, g, eps if base.axial else None, cs)
    X, Y, TH = cs.vertcat(*xs), cs.vertcat(*ys), cs.vertcat(*theta)
    rows_cross, rows_len, rows_slip, along, paths, verts = [], [], [], [], [], []
    for (sel, off, target, c, taut), (phi, ux, uy), tau, ts, fr in zip(tendons, dirs, taus, topo.tension_slices(),
                                                                      topo.friction):
        pts = [kin.guide_hole(cs.dot(sel[i, :].T, X), cs.dot(sel[i, :].T, Y), cs.dot(sel[i, :].T, TH), off[i], cs)
               for i in range(sel.shape[0])]
        path = 0.0
        for i in range(len(phi)):
            cx, cy = pts[i + 1][0] - pts[i][0], pts[i + 1][1] - pts[i][1]
            rows_cross.append(ux[i] * cy - uy[i] * cx)
            along.append(ux[i] * cx + uy[i] * cy)
            path = path + cs.sqrt(cx**2 + cy**2)
        rows_len.append(taut * (path - target) + (1 - taut) * z[ts.start])
        if fr:
            sig = [z[i] for i in range(ts.start, ts.stop)]
            rows_slip += [sig[i + 1] - sig[i] * cs.exp(c[i] * cs.fabs(phi[i + 1] - phi[i])) for i in range(len(phi) - 1)]
        paths.append(path)
        verts.append(cs.horzcat(*[cs.vertcat(a, b) for a, b in pts]))
    res = cs.vertcat(tip_moment, *rows_cross, *rows_len, *rows_slip)
    resid = cs.Function("several_shoot_r", [z, p], [res])
    small = topo.n_z * resid.n_instructions() <= SYMBOLIC_JACOBIAN_WORK
    fast = Buffered(resid)
    jac = Buffered(cs.Function("several_shoot_j", [z, p], [cs.jacobian(res, z)])) if small \
        else ForwardDifferenceJacobian(fast)
    core = cs.vertcat(*theta[1:], *([e / alpha for e in eps] if base.axial else []))
    strain = cs.vertcat(*eps) if base.axial else cs.SX.zeros(0, 1)
    full = cs.Function("several_shoot_full", [z, p], [core, cs.vertcat(*[t for ts in taus for t in ts]),
                                                      cs.vertcat(*along), X, Y, TH, strain, cs.vertcat(*paths), *verts])
    return Condensed(topo, fast, jac, Buffered(full), small)


def march(k: int, axial: bool, g: list, alpha: Any, theta1: Any, Fx: Any, Fy: Any, Gx: Any, Gy: Any, cs: Any
          ) -> tuple[list, list, Any]:
    """March the chain from the clamp (the module docstring): (theta_0..theta_K, eps_0..eps_{K-1} (empty
    without ``axial``), the free-end moment M_{K+1/2}) from theta_1, the station forces F (K + 1 each) and the
    sums G of the forces times their offsets (the moments m_j = -t_j . G_j)."""
    Qx, Qy = [None] * (k + 1), [None] * (k + 1)  # Q_i: the force on the stations beyond interval i
    Qx[k], Qy[k] = 0.0, 0.0
    for i in range(k - 1, -1, -1):
        Qx[i], Qy[i] = Qx[i + 1] + Fx[i + 1], Qy[i + 1] + Fy[i + 1]
    a2 = alpha**2
    theta, eps = [cs.SX(0.0), theta1], []
    moment = theta1 / g[0]
    if axial:
        eps.append(a2 * (0.5 * (1.0 + cs.cos(theta1)) * Qx[0] + 0.5 * cs.sin(theta1) * Qy[0]))
    for j in range(1, k + 1):
        th = theta[j]
        c, s = cs.cos(th), cs.sin(th)
        b = 0.5 * g[j - 1] * (1.0 + eps[j - 1]) if axial else 0.5 * g[j - 1]
        base = moment - (-s * b * Qx[j - 1] + c * b * Qy[j - 1]) + (c * Gx[j] + s * Gy[j])
        if j == k:
            return theta, eps, base
        moment, e = interval_moment(th, c, s, base, g[j], Qx[j], Qy[j], a2, axial, FIXED_POINT, cs)
        if axial:
            eps.append(e)
        theta.append(th + g[j] * moment)
    return theta, eps, moment


def radii(prep: SeveralPrepared) -> NDArray[np.float64]:
    """r_t = R_t / L of each tendon, shape (T,)."""
    return np.array([r.radius_mm for r in prep.design.routes]) / prep.L


def z_of(prep: SeveralPrepared, topo: CondensedTopology, theta1: float, tau: NDArray, verts: list[NDArray]
         ) -> NDArray[np.float64]:
    """z of a state: theta_1, the scaled piece tensions tau (all pieces) and each tendon's vertices ((2, V_t), scaled)."""
    z = np.zeros(topo.n_z)
    z[0] = theta1
    for t, (ts, ps, sl, fr) in enumerate(zip(topo.tension_slices(), topo.phi_slices(), prep.piece_slices(),
                                             topo.friction)):
        r_t = radii(prep)[t]
        z[ts] = tau[sl] * r_t if fr else tau[sl][0] * r_t
        d = np.diff(np.asarray(verts[t], dtype=float), axis=1)
        z[ps] = np.unwrap(np.arctan2(d[1], d[0]))
    return z


def straight_z(prep: SeveralPrepared, topo: CondensedTopology) -> NDArray[np.float64]:
    """z of the straight, unloaded rod (no tension)."""
    s = prep.grid.s_mm / prep.L
    verts = [np.vstack([s[st], off / prep.L]) for st, off in prep.layout]
    return z_of(prep, topo, 0.0, np.zeros(sum(topo.base.pieces)), verts)


def newton(resid: Any, jac: Any, z0: NDArray[np.float64], p: NDArray[np.float64], tol: float, n_tension: int,
           jac0: NDArray | None = None, max_iter: int = 30) -> tuple[NDArray[np.float64], bool, int, str, NDArray | None]:
    """Newton's method with Broyden updates, as `cr_design.models.reduced.shooting.newton`, but with
    least-squares steps (two tendons on one route share their summed tension evenly, as in `several.newton`).

    Returns:
        (z, success, iterations, message, jacobian): convergence is ``max |r| <= tol``.
    """
    z = np.array(z0, dtype=float)
    r = resid(z, p)
    norm = float(np.abs(r).max())
    J = None if jac0 is None else np.array(jac0, dtype=float)
    exact = False
    limit_floor = np.full(len(z), 0.5)
    for it in range(max_iter + 1):
        if not np.isfinite(norm):
            return z, False, it, "newton: non-finite residual", None
        if norm <= tol:
            return _polish(resid, J, z, r, norm, p), True, it, "ok", J
        if it == max_iter:
            break
        if J is None:
            J, exact = np.asarray(jac(z, p)), True
        step = -np.linalg.lstsq(J, r, rcond=None)[0] if np.all(np.isfinite(J)) else np.full(len(z), np.nan)
        if not np.all(np.isfinite(step)):
            if exact:
                return z, False, it + 1, "newton: singular Jacobian", None
            J = None
            continue
        limit = limit_floor.copy()
        limit[1:1 + n_tension] = np.maximum(0.5, np.abs(z[1:1 + n_tension]))
        big = float(np.max(np.abs(step) / limit))
        if big > 1.0:
            step /= big
        for _ in range(9 if exact else 1):
            zn = z + step
            rn = resid(zn, p)
            nn = float(np.abs(rn).max())
            if np.isfinite(nn) and (nn < norm or nn <= tol):
                break
            step *= 0.5
        else:
            if exact:
                return z, False, it + 1, "newton: no descent", None
            J = None
            continue
        if nn > 0.5 * norm:
            J = None
        else:
            ss = float(step @ step)
            J = J + np.outer(rn - r - J @ step, step) / ss if ss > 0 else J
        exact = False
        z, r, norm = zn, rn, nn
    return z, False, max_iter, f"newton: no convergence in {max_iter} iterations", None


def _polish(resid: Any, J: NDArray | None, z: NDArray, r: NDArray, norm: float, p: NDArray, steps: int = POLISH
            ) -> NDArray[np.float64]:
    """Up to ``steps`` more Newton steps with the last Jacobian while each lowers max |r| (a converged state's
    error is then far below the tolerance, as after the full Newton's last exact step)."""
    if J is None:
        return z
    for _ in range(steps):
        zn = z - np.linalg.lstsq(J, r, rcond=None)[0]
        rn = resid(zn, p)
        nn = float(np.abs(rn).max())
        if not nn < 0.5 * norm:
            break
        z, r, norm = zn, rn, nn
    return z
