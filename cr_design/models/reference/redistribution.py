"""The paper's tension redistribution (Eqs. 3-4), kept as a check of the reduced model.

The paper models the tendon of each segment n as a linear spring of natural length L_n and
stiffness k (Eq. 4: T_n = k (l_n - L_n), zero when slack), solves the rod's equilibrium with those
N separate springs, and then moves natural length between neighbouring segments (Eq. 3),

    L_n(t + 1) = L_n(t) + tau (T_n(t) - (T_{n-1}(t) + T_{n+1}(t)) / 2),

until the tensions are equal, which is what a frictionless tendon does by itself. The paper prints
Eq. 3 with a minus sign; with Eq. 4's T_n = k (l_n - L_n) that sign shortens the spring that is
already the tightest and the iteration diverges (we checked), while the text says that the update
"decreases the tension difference between neighbouring segment tendons": we use that sign. Here the ends
reflect (T_0 := T_1, T_{N+1} := T_N), so that sum L_n is conserved. Start: L_n(0) = (1 - w / l0)
l0_n (l0_n the segment's path on the straight rod; sum = l0 - w, NOTES.md).

At the fixed point every T_n = T, so l_n = L_n + T / k and the total path is (l0 - w) + N T / k:
the equilibrium of the reduced model's NLP with a spring tendon of stiffness k / N. The test
``tests/test_reduced_redistribution.py`` shows that the iteration converges to it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from cr_design.design import Design
from cr_design.errors import InputError
from cr_design.models.reduced.config import ReducedConfig
from cr_design.models.reduced.symbols import symbols
from cr_design.models.reduced.topology import Topology

_SOLVERS: dict[Topology, Any] = {}


@dataclass(frozen=True, eq=False)
class Redistribution:
    """The outcome of [`redistribute`][cr_design.models.reference.redistribution.redistribute] (N segments, K + 1 stations)."""

    converged: bool
    """Whether max |T_n - mean T| fell below the tolerance."""
    iterations: int
    """Redistribution steps taken (each with one inner equilibrium solve)."""
    natural_mm: NDArray[np.float64]
    """Final natural lengths L_n, shape (N,), mm."""
    tension_N: NDArray[np.float64]
    """Final segment tensions T_n, shape (N,), N."""
    history_N: NDArray[np.float64]
    """T_n after every inner solve, shape (iterations + 1, N), N."""
    s_mm: NDArray[np.float64]
    """Station arc lengths, shape (K + 1,), mm."""
    xy_mm: NDArray[np.float64]
    """Final centreline at the stations, shape (K + 1, 2), mm."""


def segment_rest_lengths_mm(design: Design) -> NDArray[np.float64]:
    """l0_n: each segment's tendon path on the straight rod, shape (N,), mm."""
    d = np.array(design.segments_mm)
    out = d.copy()
    for j in design.crossings:
        out[j - 1] = float(np.hypot(d[j - 1], 2.0 * design.discs.radius_mm))
    return out


def _solver(topology: Topology) -> Any:
    """IPOPT for the rod with N separate tendon springs (variables x, delta_n >= 0)."""
    if topology in _SOLVERS:
        return _SOLVERS[topology]
    import casadi as cs

    sym = symbols(topology, cs)
    n = topology.n_segments
    verts = sym.v_main
    seg_len = []
    at = 0
    for seg in range(1, n + 1):
        pieces = 2 if seg in topology.crossings else 1
        length = 0.0
        for i in range(at, at + pieces):
            (x0, y0), (x1, y1) = verts[i], verts[i + 1]
            length = length + cs.sqrt((x1 - x0) ** 2 + (y1 - y0) ** 2)
        seg_len.append(length)
        at += pieces
    delta = cs.SX.sym("delta", n)
    natural = cs.SX.sym("natural", n)
    kscaled = cs.SX.sym("k")
    x = cs.vertcat(sym.x, delta)
    p = cs.vertcat(sym.p, natural, kscaled)
    nlp = {"x": x, "p": p, "f": sym.energy + 0.5 * kscaled * cs.sumsqr(delta),
           "g": cs.vertcat(*seg_len) - delta - natural}
    opts = {"print_time": False, "error_on_fail": False,
            "ipopt": {"print_level": 0, "sb": "yes", "tol": 1e-12, "constr_viol_tol": 1e-12,
                      "bound_relax_factor": 0.0, "warm_start_init_point": "yes", "mu_init": 1e-4,
                      "max_iter": 200}}
    solver = cs.nlpsol("redistribution", "ipopt", nlp, opts)
    seg_fn = cs.Function("segments", [sym.x, sym.p], [cs.vertcat(*seg_len), sym.X, sym.Y])
    _SOLVERS[topology] = (solver, seg_fn)
    return _SOLVERS[topology]


def redistribute(design: Design, stiffness_N_mm: float = 20.0, step_mm_N: float | None = None, tol_N: float = 1e-7,
                 max_iter: int = 400, resolution_mm: float = 2.5) -> Redistribution:
    """Iterate Eqs. 3-4 from L_n(0) with an inner equilibrium solve per step.

    Args:
        design: the robot and its winding (w > 0; the antagonist is not modelled here).
        stiffness_N_mm: k of each segment's tendon spring, N/mm.
        step_mm_N: tau of Eq. 3, mm/N. Default 0.08 R^2 L / EI: the differences decay through the
            rod's compliance (a segment's tension changes by about EI / (R^2 L) per mm of natural
            length), and about twice this value already oscillates and diverges.
        tol_N: stop when max |T_n - mean(T)| <= tol_N, N.
        max_iter: at most this many redistribution steps.
        resolution_mm: station spacing of the inner solves, mm.
    """
    from cr_design.models.reduced.problem import Prepared

    if design.winding_mm <= 0:
        raise InputError(f"winding_mm: the redistribution check needs w > 0, got {design.winding_mm:g}")
    if design.discs.rigid:
        raise InputError("discs.rigid: the redistribution check models the paper's thin discs only (rigid: false)")
    ei = design.rod.bending_stiffness_Nmm2
    tau = 0.08 * design.discs.radius_mm**2 * design.length_mm / ei if step_mm_N is None else float(step_mm_N)
    cfg = ReducedConfig(resolution_mm=resolution_mm, antagonist=False)
    prob = Prepared(design, cfg)
    topo = prob.topology
    solver, seg_fn = _solver(topo)
    L, fs = prob.L, prob.force_scale
    k_scaled = stiffness_N_mm * L / fs  # k L^3 / EI
    n = design.n_segments
    natural = (1.0 - design.winding_mm / design.tendon_length_mm) * segment_rest_lengths_mm(design)
    x0 = np.zeros(topo.n_core + n)
    lam0 = np.zeros(n)
    lbx = np.concatenate([np.full(topo.n_core, -np.inf), np.zeros(n)])
    history = []
    converged = False
    it = 0
    tension = np.zeros(n)
    for it in range(max_iter + 1):
        sol = solver(x0=x0, lam_g0=lam0, p=np.concatenate([prob.p, natural / L, [k_scaled]]),
                     lbx=lbx, ubx=np.inf, lbg=-np.inf, ubg=0.0)
        x0 = np.asarray(sol["x"]).ravel()
        lam0 = np.asarray(sol["lam_g"]).ravel()
        tension = np.maximum(lam0, 0.0) * fs
        history.append(tension.copy())
        if tension.min() > 0.0 and np.abs(tension - tension.mean()).max() <= tol_N:
            converged = True
            break
        if it == max_iter:
            break
        padded = np.concatenate([[tension[0]], tension, [tension[-1]]])
        natural = natural + tau * (tension - 0.5 * (padded[:-2] + padded[2:]))
    _, X, Y = seg_fn(x0[: topo.n_core], prob.p)
    xy = np.column_stack([np.asarray(X).ravel(), np.asarray(Y).ravel()]) * L
    return Redistribution(converged, it, natural, tension, np.array(history), prob.grid.s_mm, xy)
