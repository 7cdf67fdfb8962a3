"""The symbolic expressions of one topology's NLP (CasADi SX), built once and shared.

:func:`symbols` builds the variables, the parameters and every derived expression (chain
positions, disc poses, tendon vertices and path lengths, energy) that the lifted NLP
(:mod:`cr_design.models.lifted`), the read-out (:mod:`cr_design.models.compiled`) and the
redistribution check (:mod:`cr_design.models.redistribution`) use.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from cr_design.models import kinematics as kin
from cr_design.models.topology import Parameters, Topology, sides, unpack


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
    # Discs 0 and N sit on stations 0 and K by construction; the others are selected.
    disc = [(xs[0], ys[0], theta[0])]
    disc += [(cs.dot(sel[i, :].T, X), cs.dot(sel[i, :].T, Y), cs.dot(sel[i, :].T, TH)) for i in range(1, n)]
    disc += [(xs[-1], ys[-1], theta[-1])]
    cross = [(cs.dot(sel[n + 1 + i, :].T, X), cs.dot(sel[n + 1 + i, :].T, Y)) for i in range(len(topology.crossings))]
    side = sides(topology)
    v_main = kin.tendon_vertices(disc, side, q.radius, topology.crossings, cross, cs)
    v_ant = kin.tendon_vertices(disc, -side, q.radius, topology.crossings, cross, cs)
    energy = kin.bending_energy(theta, q.g, 1.0) - cs.dot(q.fx, X) - cs.dot(q.fy, Y)
    if topology.axial:
        energy = energy + kin.axial_energy(u, q.g, 1.0)
    return Symbols(x=x, p=p, params=q, X=X, Y=Y, TH=TH, u=u, delta=delta,
                   strain=cs.vertcat(*strain) if strain else cs.SX.zeros(0, 1), energy=energy,
                   v_main=v_main, v_ant=v_ant, l_main=kin.path_length(v_main, cs), l_ant=kin.path_length(v_ant, cs))
