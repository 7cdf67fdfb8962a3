"""The NLP that IPOPT solves, in a lifted (sparse) form.

The same problem as `cr_design.models.reduced.topology` describes (same energy, same constraints, same optimum),
but with the station positions and the disc poses as extra variables tied by equality
constraints: the chain recursion ``p_{k+1} = p_k + g_k (1 + alpha u_k) (t_k + t_{k+1}) / 2`` and the
(linear, parameter-weighted) selection of the disc and crossing stations. The tendon lengths then
depend on a few dozen disc variables only, so the Hessian of the Lagrangian is sparse (tridiagonal
plus small blocks) instead of dense in all 2K variables, and IPOPT's iterations stay cheap at fine
resolutions.

Variables: ``[core (theta_1..theta_K, u_0..u_{K-1}), delta (spring), X_1..X_K, Y_1..Y_K,
(x, y, angle) of the guides, (x, y) of the crossing points]``. Constraints: 2K chain equations,
3 n_guides + 2 C selections, with rigid discs one row theta_{k+1} - theta_k per rigid interval
(selected by its one-hot parameters; all = 0), then the main and antagonist tendon (<= l0 -/+ w).
"""

from __future__ import annotations

from typing import Any

from cr_design.models.reduced import kinematics as kin
from cr_design.models.reduced.symbols import Symbols, base_guide
from cr_design.models.reduced.topology import Topology, crossing_guides, guide_sides


def n_equalities(topology: Topology) -> int:
    """Number of equality constraints before the tendon constraints."""
    return 2 * topology.n_intervals + 3 * topology.n_guides + 2 * len(topology.crossings) + topology.n_rigid


def build(topology: Topology, sym: Symbols) -> tuple[dict[str, Any], Any]:
    """The lifted NLP (``{"x", "p", "f", "g"}``) and ``lift(x_core_and_delta, p) -> x``.

    Args:
        topology: the structure.
        sym: the symbols (`cr_design.models.reduced.symbols.symbols`) of the same topology (parameters,
            core variables, and the reference expressions used to lift a core solution).
    """
    import casadi as cs

    k, n, c = topology.n_intervals, topology.n_guides - 1, len(topology.crossings)
    p = sym.p
    base = sym.x  # core + delta
    pos = cs.SX.sym("pos", 2 * k)
    disc = cs.SX.sym("disc", 3 * (n + 1))
    cross = cs.SX.sym("cross", 2 * c)
    x = cs.vertcat(base, pos, disc, cross)
    theta = [cs.SX(0.0)] + [base[i] for i in range(k)]
    u = [base[k + i] for i in range(topology.n_strain)]
    g_sp = sym.params.g
    alpha = sym.params.alpha
    X = [cs.SX(0.0)] + [pos[i] for i in range(k)]
    Y = [cs.SX(0.0)] + [pos[k + i] for i in range(k)]
    eq_x, eq_y = [], []
    for i in range(k):
        stretch = 0.5 * g_sp[i] * ((1.0 + alpha * u[i]) if topology.axial else 1.0)
        eq_x.append(X[i + 1] - X[i] - stretch * (cs.cos(theta[i]) + cs.cos(theta[i + 1])))
        eq_y.append(Y[i + 1] - Y[i] - stretch * (cs.sin(theta[i]) + cs.sin(theta[i + 1])))
    Xv, Yv, THv = cs.vertcat(*X), cs.vertcat(*Y), cs.vertcat(*theta)
    sel = sym.params.sel  # rows x (K + 1)
    links = []
    for r in range(n + 1):
        w = sel[r, :].T
        links += [disc[3 * r] - cs.dot(w, Xv), disc[3 * r + 1] - cs.dot(w, Yv), disc[3 * r + 2] - cs.dot(w, THv)]
    for i in range(c):
        w = sel[n + 1 + i, :].T
        links += [cross[2 * i] - cs.dot(w, Xv), cross[2 * i + 1] - cs.dot(w, Yv)]
    rs = sym.params.rigid_sel
    for r in range(topology.n_rigid):  # the rod does not bend inside a rigid disc
        links.append(sum(rs[r, i] * (theta[i + 1] - theta[i]) for i in range(k)))
    discs = [(disc[3 * r], disc[3 * r + 1], disc[3 * r + 2]) for r in range(n + 1)]
    if topology.rigid:
        discs[0] = base_guide(topology, sym.params)
    points = [(cross[2 * i], cross[2 * i + 1]) for i in range(c)]
    side = guide_sides(topology)
    radius = sym.params.radius
    at = crossing_guides(topology)
    l_main = kin.path_length(kin.tendon_vertices(discs, side, radius, at, points, cs), cs)
    l_ant = kin.path_length(kin.tendon_vertices(discs, -side, radius, at, points, cs), cs)
    energy = kin.bending_energy(theta, g_sp, 1.0) - cs.dot(sym.params.fx, Xv) - cs.dot(sym.params.fy, Yv)
    if topology.axial:
        energy = energy + kin.axial_energy(u, g_sp, 1.0)
    delta = sym.delta
    if topology.spring:
        energy = energy + 0.5 / cs.fmax(sym.params.inv_k, 1e-300) * cs.sumsqr(cs.vertcat(*delta))
        l_main = l_main - delta[0]
        if topology.antagonist:
            l_ant = l_ant - delta[1]
    tendon = [l_main] + ([l_ant] if topology.antagonist else [])
    g = cs.vertcat(*eq_x, *eq_y, *links, *tendon)
    # Lifting a core solution: positions and disc poses of the chain it describes.
    ref_disc = []
    for r in range(n + 1):
        w = sel[r, :].T
        ref_disc += [cs.dot(w, sym.X), cs.dot(w, sym.Y), cs.dot(w, sym.TH)]
    ref_cross = []
    for i in range(c):
        w = sel[n + 1 + i, :].T
        ref_cross += [cs.dot(w, sym.X), cs.dot(w, sym.Y)]
    lifted = cs.vertcat(base, sym.X[1:], sym.Y[1:], *ref_disc, *ref_cross)
    lift = cs.Function("lift", [base, p], [lifted])
    return {"x": x, "p": p, "f": energy, "g": g}, lift
