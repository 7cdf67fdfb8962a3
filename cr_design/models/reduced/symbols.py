"""The symbolic expressions of one topology's NLP (CasADi SX), built once and shared.

`symbols` builds the variables, the parameters and every derived expression (chain
positions, disc poses, tendon vertices and path lengths, energy) that the lifted NLP
(`cr_design.models.reduced.lifted`), the read-out (`cr_design.models.reduced.compiled`) and the
redistribution check ([`cr_design.models.reference.redistribution`][cr_design.models.reference.redistribution]) use.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from cr_design.models.reduced import kinematics as kin
from cr_design.models.reduced.topology import Parameters, Topology, crossing_guides, guide_sides, unpack


@dataclass(frozen=True)
class Symbols:
    """Variables, parameters and derived expressions of one topology (all scaled, CasADi SX)."""

    x: Any
    """Decision variables: core (theta_1..theta_K, u_0..u_{K-1}) then delta, (n_x,)."""
    p: Any
    """Parameters, (n_params,)."""
    params: Parameters
    """The named parts of ``p``."""
    X: Any
    """Station x, (K + 1,)."""
    Y: Any
    """Station y, (K + 1,)."""
    TH: Any
    """Station angles, (K + 1,)."""
    u: list[Any]
    """Scaled axial strain variables (empty without ``axial``)."""
    delta: list[Any]
    """Spring tendon elongations (empty for an inextensible tendon)."""
    strain: Any
    """Axial strain eps_k = alpha u_k, (K,) (empty without ``axial``)."""
    energy: Any
    """Bending (+ axial) energy minus the loads' work, scaled."""
    v_main: list[tuple[Any, Any]]
    """The main tendon's vertices, P (x, y) pairs."""
    v_ant: list[tuple[Any, Any]]
    """The antagonist's vertices."""
    l_main: Any
    """The main tendon's path length / L."""
    l_ant: Any
    """The antagonist's path length / L."""


def base_guide(topology: Topology, q: Parameters) -> tuple[Any, Any, Any]:
    """(x, y, angle) / L of guide 0, held by the clamp: the clamp itself, or with rigid discs the
    base disc's tip-side face (s = t/2, the end of the rigid interval 0)."""
    return (q.g[0], 0.0, 0.0) if topology.rigid else (0.0, 0.0, 0.0)


def symbols(topology: Topology, cs: Any) -> Symbols:
    """Symbolic variables, parameters and every derived expression of one topology."""
    k, n = topology.n_intervals, topology.n_segments
    x = cs.SX.sym("x", topology.n_x)
    p = cs.SX.sym("p", topology.n_params)
    theta = [cs.SX(0.0)] + [x[i] for i in range(k)]
    u = [x[k + i] for i in range(topology.n_strain)]
    delta = [x[topology.n_core + i] for i in range(topology.n_delta)]
    q = unpack(topology, p, cs)
    strain = [q.alpha * ui for ui in u] if topology.axial else None
    xs, ys = kin.chain_positions(theta, q.g, strain, cs)
    X, Y, TH = cs.vertcat(*xs), cs.vertcat(*ys), cs.vertcat(*theta)
    sel = q.sel
    ng = topology.n_guides
    guide = [(cs.dot(sel[i, :].T, X), cs.dot(sel[i, :].T, Y), cs.dot(sel[i, :].T, TH)) for i in range(ng)]
    guide[0] = base_guide(topology, q) if topology.rigid else (xs[0], ys[0], theta[0])
    if not topology.rigid:  # disc N sits on station K by construction
        guide[n] = (xs[-1], ys[-1], theta[-1])
    cross = [(cs.dot(sel[ng + i, :].T, X), cs.dot(sel[ng + i, :].T, Y)) for i in range(len(topology.crossings))]
    side = guide_sides(topology)
    at = crossing_guides(topology)
    v_main = kin.tendon_vertices(guide, side, q.radius, at, cross, cs)
    v_ant = kin.tendon_vertices(guide, -side, q.radius, at, cross, cs)
    energy = kin.bending_energy(theta, q.g, 1.0) - cs.dot(q.fx, X) - cs.dot(q.fy, Y)
    if topology.axial:
        energy = energy + kin.axial_energy(u, q.g, 1.0)
    return Symbols(x=x, p=p, params=q, X=X, Y=Y, TH=TH, u=u, delta=delta,
                   strain=cs.vertcat(*strain) if strain else cs.SX.zeros(0, 1), energy=energy,
                   v_main=v_main, v_ant=v_ant, l_main=kin.path_length(v_main, cs), l_ant=kin.path_length(v_ant, cs))
