"""The fast path: Newton's method on the NLP's optimality conditions, condensed by shooting.

With one taut tendon of tension T, the stationarity conditions of the Hencky chain
(`cr_design.models.reduced.topology`) can be marched from the clamp to the tip once the loads are known:

    M_{j+1/2} = M_{j-1/2} - t'_j . (a_j Q_j + b_j Q_{j-1}) - m_j,     theta_{j+1} = theta_j + g_j M_{j+1/2} / EI
    eps_j = (t_j + t_{j+1}) / 2 . Q_j / EA

with M_{j+1/2} = EI (theta_{j+1} - theta_j) / g_j the spring moments, t_j = (cos, sin) theta_j,
t'_j = (-sin, cos) theta_j, a_j = g_j (1 + eps_j) / 2, b_j = g_{j-1} (1 + eps_{j-1}) / 2, Q_j the sum
of the external forces beyond interval j and m_j the moment of the tendon force about a disc
centre. The tendon forces follow from T and the unknown directions u_i = (cos phi_i, sin phi_i) of
its V = N + C straight pieces: T (u_{i+1} - u_i) at an inner vertex, -T u_V at the tip anchor. The
Newton unknowns are z = (theta_1, T L^2 / EI, phi_1..phi_V); the equations are the free-end
condition M_{K+1/2} = 0, u_i x (actual piece i) = 0 and the path length (or the spring law). This
solves exactly the discrete conditions that IPOPT solves, with V + 2 unknowns instead of 2K + 1.
eps_j depends weakly on theta_{j+1} (a factor ~ g^2 T / EA); two fixed-point passes resolve it
to rounding error.

Rigid discs (`cr_design.models.reduced.topology`): inside a disc's span the rod does not bend,
theta_{j+1} = theta_j (the interval's compliance is 0), while the moment marches on. The first
interval is rigid then (theta_1 = 0), so the first unknown is g_0 M_{1/2} / EI instead (which is
theta_1 on a thin-disc rod); the tendon's vertices are the guides at the disc faces.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from cr_design.models.reduced import kinematics as kin
from cr_design.models.reduced import topology as _topo
from cr_design.models.reduced.symbols import base_guide

_FIXED_POINT = 2
REFRESH = 0.5
#: Largest (unknowns x residual instructions) for which the Newton Jacobian is built symbolically;
#: beyond it (about 20 segments at 1.25 mm) building it would take longer than many solves, and it
#: is taken by forward differences of the residual instead (N + C + 2 residuals per Jacobian).
SYMBOLIC_JACOBIAN_WORK = 1_500_000


vertex_rows = _topo.vertex_rows


def build(topology: _topo.Topology, readout: Any, friction: bool = False) -> tuple[Any, Any, Any]:
    """CasADi functions ``residual(z, pd, pw)``, ``jacobian(z, pd, pw)`` and ``full(z, pd, pw)``.

    ``jacobian`` is None for a large topology (see `SYMBOLIC_JACOBIAN_WORK`): the caller
    then differentiates the residual numerically.

    ``friction`` builds the variant with one tension per piece (`cr_design.models.reduced.friction`):
    z = (theta_1, tau_1..tau_V, phi_1..phi_V) with tau_i = T_i L R / EI, the functions take a
    fourth argument ``pf`` (`cr_design.models.reduced.friction.guide_parameters`) and the residual
    gains one row per guide point (the slip law or, where the tendon sticks, the fixed length of
    tendon beyond it). Without ``friction`` the functions are exactly the frictionless ones.

    ``pd`` are the design's parameters, ``pw`` the last N_WINDING_PARAMS ones (targets and the
    active tendon; `cr_design.models.reduced.topology.parameter_vector`), so that a sweep converts the
    design's parameters once. ``full`` returns the NLP's core variables (theta_1..theta_K, u_0..u_{K-1}) of the
    marched chain followed by the outputs of the NLP's ``readout(x, p)``, so that the same
    read-out and checks apply to both solvers.
    """
    import casadi as cs

    rows = vertex_rows(topology)
    nv = len(rows) - 1
    z = cs.SX.sym("z", 2 * nv + 1 if friction else nv + 2)
    p = cs.SX.sym("p", topology.n_params)
    q = _topo.unpack(topology, p, cs)
    if friction:
        theta1, phi = z[0], [z[1 + nv + i] for i in range(nv)]
        piece_t = [z[1 + i] / q.radius for i in range(nv)]
        tension = piece_t[0]
    else:
        theta1, tension, phi = z[0], z[1] / q.radius, [z[2 + i] for i in range(nv)]
        piece_t = None
    ux = [cs.cos(a) for a in phi]
    uy = [cs.sin(a) for a in phi]
    tx, ty = _station_forces(topology, q, rows, ux, uy, tension, cs, piece_t)
    theta, eps, tip_moment = _march(topology, q, theta1, tx, ty, cs)
    core = cs.vertcat(*theta[1:], *([e / q.alpha for e in eps] if topology.axial else []))
    pieces: list = []
    res = [tip_moment] + _tendon_residuals(topology, q, rows, theta, eps, ux, uy, tension, cs, piece_t, pieces)
    pd, pw = p[: -_topo.N_WINDING_PARAMS], p[-_topo.N_WINDING_PARAMS:]
    args = [z, pd, pw]
    if friction:
        pf = cs.SX.sym("pf", 3 * (nv - 1))
        res.extend(guide_rows(z[1:1 + nv], phi, pieces, pf, cs))
        args.append(pf)
        tension = sum(t * piece for t, piece in zip(piece_t, pieces)) / sum(pieces)
    r = cs.vertcat(*res)
    resid = cs.Function("shoot_r", args, [r])
    small = z.shape[0] * resid.n_instructions() <= SYMBOLIC_JACOBIAN_WORK
    jac = cs.Function("shoot_j", args, [cs.jacobian(r, z)]) if small else None
    x = core
    if topology.spring:
        delta = tension * q.inv_k
        x = cs.vertcat(core, 0.5 * (1 + q.active) * delta)
        if topology.antagonist:
            x = cs.vertcat(x, 0.5 * (1 - q.active) * delta)
    full = cs.Function("shoot_full", args, [core, *readout.call([x, p])])
    return resid, jac, full


def guide_rows(tau: Any, phi: list[Any], pieces: list[Any], pf: Any, cs: Any) -> list[Any]:
    """One friction residual row per guide point (CasADi expressions; `cr_design.models.reduced.friction`).

    At guide g (between pieces g and g + 1) the tendon turns by |phi_{g+1} - phi_g|; sliding, the
    row is tau_{g+1} - tau_g exp(c_g turn) (c_g = -/+ mu); stuck, the length of tendon beyond the
    guide minus its frozen value.

    Args:
        tau: the V scaled piece tensions. phi: the V piece angles, rad. pieces: the V piece
            lengths (scaled by L). pf: (c_g, stuck_g, beyond_g) of the V - 1 guides, 3 (V - 1).
    """
    nv = len(phi)
    rows = []
    for g in range(nv - 1):
        c, stuck, beyond = pf[g], pf[nv - 1 + g], pf[2 * (nv - 1) + g]
        turn = cs.fabs(phi[g + 1] - phi[g])
        slip = tau[g + 1] - tau[g] * cs.exp(c * turn)
        rows.append((1 - stuck) * slip + stuck * (sum(pieces[g + 1:]) - beyond))
    return rows


def _station_forces(topology: _topo.Topology, q: _topo.Parameters, rows: list[int], ux: list, uy: list,
                    tension: Any, cs: Any, piece_t: list | None = None) -> tuple[Any, Any]:
    """The tendon's forces on the stations, (K + 1,) each in x and y, from its pieces' directions.

    At an inner vertex the tendon pulls with T (u_{i+1} - u_i), at the tip anchor with -T u_V;
    vertex 0 is the base hole on the clamp (no effect). The inner discs and the crossings reach
    their stations through the one-hot selection; disc N is the tip station K.
    """
    k, nv = topology.n_intervals, len(rows) - 1
    n = -1 if topology.rigid else topology.n_segments  # thin discs: the tip disc N is station K
    fvx, fvy = [cs.SX(0.0)] * (nv + 1), [cs.SX(0.0)] * (nv + 1)
    for i in range(1, nv + 1):
        nxt_x = ux[i] if i < nv else 0.0
        nxt_y = uy[i] if i < nv else 0.0
        if piece_t is not None:  # each piece pulls its two end points toward each other with its own tension
            t_next = piece_t[i] if i < nv else 0.0
            fvx[i] = t_next * nxt_x - piece_t[i - 1] * ux[i - 1]
            fvy[i] = t_next * nxt_y - piece_t[i - 1] * uy[i - 1]
        else:
            fvx[i] = tension * (nxt_x - ux[i - 1])
            fvy[i] = tension * (nxt_y - uy[i - 1])
    inner = [r for r in range(1, len(rows)) if rows[r] != n]
    sel_t = q.sel.T  # (K + 1) x rows
    cols = [rows[r] for r in inner]
    sub = cs.horzcat(*[sel_t[:, c] for c in cols]) if cols else cs.SX.zeros(k + 1, 0)
    tx = cs.mtimes(sub, cs.vertcat(*[fvx[r] for r in inner])) if cols else cs.SX.zeros(k + 1)
    ty = cs.mtimes(sub, cs.vertcat(*[fvy[r] for r in inner])) if cols else cs.SX.zeros(k + 1)
    if n >= 0:
        tip = rows.index(n)
        tx[k] = tx[k] + fvx[tip]
        ty[k] = ty[k] + fvy[tip]
    return tx, ty


def _march(topology: _topo.Topology, q: _topo.Parameters, theta1: Any, tx: Any, ty: Any, cs: Any
           ) -> tuple[list, list, Any]:
    """March the chain from the clamp: (theta_0..theta_K, eps_0..eps_{K-1} (empty without axial),
    the free-end moment M_{K+1/2}) from theta_1 and the station forces (the module docstring)."""
    k = topology.n_intervals
    Fx, Fy = q.fx + tx, q.fy + ty
    moment_arm = q.active * q.radius * q.station_side  # the disc moments from the tendon's side there
    Gx, Gy = moment_arm * tx, moment_arm * ty
    # Q_i: the force beyond interval i (i = -1..K-1 -> index i + 1).
    Qx, Qy = [None] * (k + 1), [None] * (k + 1)
    Qx[k], Qy[k] = 0.0, 0.0
    for i in range(k - 1, -1, -1):
        Qx[i], Qy[i] = Qx[i + 1] + Fx[i + 1], Qy[i + 1] + Fy[i + 1]
    a2 = q.alpha ** 2
    g = q.g
    comp = q.compliance if topology.rigid else None
    theta = [cs.SX(0.0), comp[0] * theta1 if comp else theta1]
    eps = []
    moment = (theta1 - 0.0) / g[0]
    if topology.axial:
        eps.append(a2 * (0.5 * (1.0 + cs.cos(theta[1])) * Qx[0] + 0.5 * cs.sin(theta[1]) * Qy[0]))
    for j in range(1, k + 1):
        th = theta[j]
        c, s = cs.cos(th), cs.sin(th)
        b = 0.5 * g[j - 1] * (1.0 + eps[j - 1]) if topology.axial else 0.5 * g[j - 1]
        m_j = -s * Gy[j] - c * Gx[j]
        base = moment - (-s * b * Qx[j - 1] + c * b * Qy[j - 1]) - m_j
        if j == k:
            moment = base
            break
        moment, e = interval_moment(th, c, s, base, g[j], Qx[j], Qy[j], a2, topology.axial, _FIXED_POINT, cs)
        if topology.axial:
            eps.append(e)
        theta.append(th + (comp[j] * g[j] if comp else g[j]) * moment)
    return theta, eps, moment


def _tendon_residuals(topology: _topo.Topology, q: _topo.Parameters, rows: list[int], theta: list, eps: list,
                      ux: list, uy: list, tension: Any, cs: Any, piece_t: list | None = None,
                      pieces: list | None = None) -> list:
    """u_i x (actual piece i) for each piece of the active tendon, then its path length (or spring law).

    With ``piece_t`` (friction) a spring tendon stretches by its length-weighted mean tension / k;
    ``pieces`` (a list) receives the pieces' lengths."""
    pieces = [] if pieces is None else pieces
    ng = topology.n_guides
    tip = -1 if topology.rigid else topology.n_segments  # thin discs: the tip disc N is station K
    nv = len(rows) - 1
    side = _topo.guide_sides(topology) * 1.0
    sel_t = q.sel.T
    xs, ys = kin.chain_positions(theta, q.g, eps if topology.axial else None, cs)
    X, Y, TH = cs.vertcat(*xs), cs.vertcat(*ys), cs.vertcat(*theta)
    vert = []
    for r in rows:
        if r == 0:
            px, py, a = base_guide(topology, q)
        elif r == tip:
            px, py, a = xs[-1], ys[-1], theta[-1]
        else:
            px, py, a = cs.dot(sel_t[:, r], X), cs.dot(sel_t[:, r], Y), cs.dot(sel_t[:, r], TH)
        if r < ng:
            off = q.active * side[r] * q.radius
            vert.append((px - off * cs.sin(a), py + off * cs.cos(a)))
        else:
            vert.append((px, py))
    res = []
    length = 0.0
    for i in range(1, nv + 1):
        cx, cy = vert[i][0] - vert[i - 1][0], vert[i][1] - vert[i - 1][1]
        res.append(ux[i - 1] * cy - uy[i - 1] * cx)
        pieces.append(cs.sqrt(cx**2 + cy**2))
        length = length + pieces[-1]
    target = 0.5 * (1 + q.active) * q.t_main + 0.5 * (1 - q.active) * q.t_ant
    if piece_t is not None:
        tension = sum(t * piece for t, piece in zip(piece_t, pieces)) / length
    res.append(length - target - tension * q.inv_k)
    return res


def start_from_vertices(theta1: float, tension_scaled: float, radius_scaled: float,
                        vertices: NDArray[np.float64]) -> NDArray[np.float64]:
    """A shooting start z from a solution: theta_1, T L^2 / EI, R / L and the tendon's vertices (P, 2)."""
    d = np.diff(np.asarray(vertices, dtype=float), axis=0)
    phi = np.unwrap(np.arctan2(d[:, 1], d[:, 0]))
    return np.concatenate([[theta1, tension_scaled * radius_scaled], phi])


def newton(resid: Any, jac: Any, z0: NDArray[np.float64], args: tuple, tol: float, jac0: NDArray | None = None,
           max_iter: int = 30, n_tension: int = 1) -> tuple[NDArray[np.float64], bool, int, str, NDArray | None]:
    """Newton's method with Jacobian reuse (Broyden updates) and backtracking on max |r|.

    The exact Jacobian costs about ten residuals, so it is evaluated only at the start (unless
    ``jac0``, e.g. from the previous solve of a continuation, is given), when a step with an
    updated Jacobian fails to reduce the residual, and after a step that reduced it by less than
    a factor of 1 / REFRESH; otherwise good-Broyden rank-one updates keep it current. Only an exact
    Jacobian's step is shortened (halved up to 8 times) when it fails. Steps are limited to 0.5 rad
    in every angle and to max(0.5, |z_i|) in the scaled tension moments z_1..z_n_tension.

    Args:
        resid, jac: ``f(z, *args)``, see `build`.
        z0: the start. args: the parameters (design part, winding part). tol: on max |r|.
        jac0: a Jacobian to start with (None: evaluate it).

    Returns:
        (z, success, iterations, message, jacobian): convergence is ``max |r| <= tol``.
    """
    z = np.array(z0, dtype=float)
    r = np.asarray(resid(z, *args)).ravel()
    norm = float(np.abs(r).max())
    J = None if jac0 is None else np.array(jac0, dtype=float)
    exact = False
    for it in range(max_iter + 1):
        if not np.isfinite(norm):
            return z, False, it, "newton: non-finite residual", None
        if norm <= tol:
            return z, True, it, "ok", J
        if it == max_iter:
            break
        if J is None:
            J, exact = np.asarray(jac(z, *args)), True
        try:
            step = -np.linalg.solve(J, r)
        except np.linalg.LinAlgError:
            step = np.full(len(z), np.nan)
        if not np.all(np.isfinite(step)):
            if exact:
                return z, False, it + 1, "newton: singular Jacobian", None
            J = None
            continue
        limit = np.full(len(z), 0.5)
        limit[1:1 + n_tension] = np.maximum(0.5, np.abs(z[1:1 + n_tension]))
        big = float(np.max(np.abs(step) / limit))
        if big > 1.0:
            step /= big
        for _ in range(9 if exact else 1):
            zn = z + step
            rn = np.asarray(resid(zn, *args)).ravel()
            nn = float(np.abs(rn).max())
            if np.isfinite(nn) and (nn < norm or nn <= tol):
                break
            step *= 0.5
        else:
            if exact:
                return z, False, it + 1, "newton: no descent", None
            J = None  # the updated Jacobian misled: take the exact one at z
            continue
        if nn > REFRESH * norm:
            J = None
        else:
            ss = float(step @ step)
            J = J + np.outer(rn - r - J @ step, step) / ss if ss > 0 else J
        exact = False
        z, r, norm = zn, rn, nn
    return z, False, max_iter, f"newton: no convergence in {max_iter} iterations", None


class Buffered:
    """Call a CasADi function on numpy arrays through its buffer interface (no DM conversions).

    Outputs are returned as dense numpy arrays (a vector for a column, else a 2-D array); the
    arrays are fresh copies, so results stay valid after the next call.
    """

    def __init__(self, fn: Any) -> None:
        self.fn = fn
        self._buf, self._eval = fn.buffer()
        self._out = []
        self._maps = []
        for i in range(fn.n_out()):
            sp = fn.sparsity_out(i)
            self._out.append(np.zeros(sp.nnz()))
            rows, cols = sp.get_triplet()
            self._maps.append((sp.size1(), sp.size2(), np.asarray(rows), np.asarray(cols)))
        self._args: list[NDArray] = []

    def __call__(self, *args: Any) -> Any:
        keep = [np.ascontiguousarray(a, dtype=float).ravel() for a in args]
        for i, a in enumerate(keep):
            self._buf.set_arg(i, memoryview(a))
        for i, o in enumerate(self._out):
            self._buf.set_res(i, memoryview(o))
        self._eval()
        results = []
        for o, (n1, n2, rows, cols) in zip(self._out, self._maps):
            if n2 == 1 and len(o) == n1:
                results.append(o.copy())
            else:
                dense = np.zeros((n1, n2))
                dense[rows, cols] = o
                results.append(dense)
        return results[0] if len(results) == 1 else results


def interval_moment(th: Any, c: Any, s: Any, base: Any, g_j: Any, qx: Any, qy: Any, a2: Any, axial: bool,
                    fixed_point: int, cs: Any) -> tuple[Any, Any]:
    """The spring moment of interval j (station j at angle ``th``, cos ``c``, sin ``s``) from the
    moment ``base`` at the station and the force (``qx``, ``qy``) beyond the interval, with its axial
    strain resolved by ``fixed_point`` passes (None without ``axial``); CasADi expressions.
    The one-tendon and the several-tendon marches share it."""
    if axial:
        e = a2 * (c * qx + s * qy)
        for _ in range(fixed_point):
            a = 0.5 * g_j * (1.0 + e)
            nxt = th + g_j * (base - (-s * a * qx + c * a * qy))
            e = a2 * (0.5 * (c + cs.cos(nxt)) * qx + 0.5 * (s + cs.sin(nxt)) * qy)
        a = 0.5 * g_j * (1.0 + e)
    else:
        e, a = None, 0.5 * g_j
    return base - (-s * a * qx + c * a * qy), e
