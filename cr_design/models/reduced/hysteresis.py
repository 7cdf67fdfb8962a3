"""The reduced model with capstan friction: one solve on a slip branch, and sweeps with hysteresis.

A solve (`solve`) returns the slip branch of its direction: every guide slides, toward the
motor (``wind``) or toward the tip (``release``); see `cr_design.models.reduced.friction`.

A sweep (`sweep`) follows the tendon through the windings in order. Each step's direction
comes from the change of |w| (growing: ``wind``, the taut tendon is pulled in; shrinking:
``release``); the first step uses the sweep's ``direction``. Along a run in one direction the
state is path-independent, so each step is solved at its end with the current guide modes. At a
reversal the tendon sticks at every guide: the length of tendon beyond each guide is frozen at
its value at the reversal (the motor still winds or feeds the first piece), and the pieces'
tensions change freely while each ratio T_{g+1} / T_g stays within [exp(-mu phi_g), exp(mu phi_g)].
When a step's solution takes a stuck guide's ratio past a bound, that guide slips from then on
(the worst one first, then the step is solved again), with the law of the bound it reached; a
guide that slips keeps slipping until the next reversal. Once every guide slips the state is on
the new direction's slip branch, exactly. A change of the taut tendon (w changes sign) or a
straight rod starts afresh on the slip branch.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from cr_design.design import Design, check_direction, direction_sign
from cr_design.models.reduced import friction
from cr_design.models.reduced.assemble import shape_of
from cr_design.models.reduced.memory import SolverHost
from cr_design.models.reduced.problem import Prepared, SolverState
from cr_design.models.reduced.topology import hole_runs
from cr_design.shape import Shape

#: A stuck guide slips once its tension ratio passes a bound by more than this (in log ratio).
SLIP_TOL = 1e-9
#: A failed step of a sweep is retried in at most this many halvings of the winding step.
MAX_HALVINGS = 4


@dataclass(frozen=True, eq=False)
class Guides:
    """The mode of every guide point: sliding (with the law's sign) or stuck (with its length beyond)."""

    signs: NDArray[np.float64]
    """-1: slides toward the motor (wind law), +1: toward the tip (release law), shape (V - 1,)."""
    stuck: NDArray[np.bool_]
    """True where the tendon sticks, shape (V - 1,)."""
    beyond: NDArray[np.float64]
    """Scaled length of tendon beyond each guide, frozen where stuck, shape (V - 1,)."""

    @staticmethod
    def sliding(n_guides: int, direction: str) -> Guides:
        return Guides(np.full(n_guides, direction_sign(direction)), np.zeros(n_guides, bool),
                      np.zeros(n_guides))

    def parameters(self, mu: float | NDArray[np.float64]) -> NDArray[np.float64]:
        return friction.guide_parameters(self.signs, mu, self.stuck.astype(float), self.beyond)

    def slipping(self, g: int, sign: float) -> Guides:
        signs, stuck = self.signs.copy(), self.stuck.copy()
        signs[g], stuck[g] = sign, False
        return Guides(signs, stuck, self.beyond)


def solve(model: SolverHost, prob: Prepared, start: SolverState | None, direction: str, initial: Shape | None = None) -> Shape:
    """The slip branch of ``direction`` for ``prob`` (a design with mu > 0); never raises on failure.

    ``model`` is the reduced model (its frictionless solve gives the start; its last friction
    solution of the topology and direction, the warm start);
    ``initial``, a Shape with piece tensions of the same topology, is tried first.
    """
    t0 = time.perf_counter()
    direction = check_direction(direction)
    if prob.design.winding_mm == 0.0 and not prob.has_loads:
        return _straight(model, prob, start)
    mu = friction.guide_coefficients(prob, model.config.guide_friction_factors)
    starts = [z for z in [_z_from_shape(prob, initial)] if z is not None]
    last = model.friction_start(prob, direction)
    if last is not None:
        starts.append(last)
    tb = time.perf_counter()
    friction.functions(prob)  # built on first use of the topology
    build = {"ms": (time.perf_counter() - tb) * 1e3}

    def frictionless() -> NDArray | None:
        shape = model.solve_prepared(prob, start)
        build["ms"] += shape.info.get("build_ms", 0.0)
        st = model.remembered(prob.topology) if shape.converged else None
        return st.z if st is not None and st.z is not None and st.active == prob.active else None

    state, iters, why, method = friction.slip(prob, mu, direction_sign(direction), starts, frictionless,
                                              model.config.tol)
    ms = (time.perf_counter() - t0) * 1e3 - build["ms"]
    if state is not None:
        model.remember_friction(prob, direction, state)
    guides = Guides.sliding(prob.topology.n_vertices - 2, direction)
    return to_shape(model, prob, state, iters, ms, method, why, direction, guides, build["ms"])


def sweep(model: SolverHost, design: Design, windings_mm: NDArray[np.float64], direction: str) -> list[Shape]:
    """Friction equilibria along ``windings_mm`` in order, with hysteresis (see the module docstring)."""
    direction = check_direction(direction)
    base = Prepared(design, model.config)
    mu = friction.guide_coefficients(base, model.config.guide_friction_factors)
    n_guides = base.topology.n_vertices - 2
    shapes: list[Shape] = []
    last: friction.FrictionState | None = None
    guides: Guides | None = None
    history: list[friction.FrictionState] = []
    prev_w, prev_dir = 0.0, direction
    for k, w in enumerate(float(v) for v in windings_mm):
        t0 = time.perf_counter()
        prob = base.at_winding(w)
        step_dir = direction if k == 0 else ("wind" if abs(w) > abs(prev_w) else
                                               "release" if abs(w) < abs(prev_w) else prev_dir)
        if last is not None and last.active != prob.active:
            last, guides, history = None, None, []
        if w == 0.0 and not prob.has_loads:
            shapes.append(_straight(model, prob, None))
            last, guides, history = None, None, []
        elif last is None or guides is None:
            shape = solve(model, prob, None, step_dir)
            shapes.append(shape)
            state = model.friction_start(prob, step_dir, checked=False) if shape.converged else None
            if state is not None:
                last, guides, history = state, Guides.sliding(n_guides, step_dir), [state]
        else:
            if step_dir != prev_dir:  # a reversal: the tendon sticks at every guide
                guides = Guides(guides.signs, np.ones(n_guides, bool), last.beyond())
                history = [last]
            state, guides_new, iters, why = _advance(prob, base, mu, last, guides, history, model.config.tol)
            ms = (time.perf_counter() - t0) * 1e3
            if state is not None:
                last, guides = state, guides_new
                history = [*history[-1:], state]
            shapes.append(to_shape(model, prob, state, iters, ms, "newton", why, step_dir, guides_new, 0.0))
        prev_w, prev_dir = w, step_dir
    return shapes


def _advance(prob: Prepared, base: Prepared, mu: float | NDArray[np.float64], last: friction.FrictionState, guides: Guides,
             history: list[friction.FrictionState], tol: float
             ) -> tuple[friction.FrictionState | None, Guides, int, str]:
    """One sweep step from ``last`` to ``prob``'s winding in the current guide modes; on failure the
    step is halved (up to MAX_HALVINGS times) and taken in parts."""
    total = 0
    z0 = last.z
    if len(history) >= 2 and history[-1] is last and history[-2].winding_mm != last.winding_mm:
        a, b = history[-2], last
        z0 = b.z + (prob.design.winding_mm - b.winding_mm) / (b.winding_mm - a.winding_mm) * (b.z - a.z)
    state, new, n, why = _settle(prob, mu, guides, z0, tol)
    total += n
    if state is not None or abs(prob.design.winding_mm - last.winding_mm) < 1e-9:
        return state, new, total, why
    target = prob.design.winding_mm
    done, cur, mode = last.winding_mm, last, guides
    step = 0.5 * (target - done)
    halvings = 1
    while halvings <= MAX_HALVINGS:
        w = target if abs(target - (done + step)) < 1e-12 else done + step
        state, new, n, why = _settle(base.at_winding(w), mu, mode, cur.z, tol)
        total += n
        if state is None:
            step *= 0.5
            halvings += 1
            continue
        done, cur, mode = w, state, new
        if w == target:
            return state, new, total, ""
        step = target - done if abs(step) >= abs(target - done) else step
    return None, guides, total, why + " (after halving the winding step)"


def _settle(prob: Prepared, mu: float | NDArray[np.float64], guides: Guides, z0: NDArray, tol: float
            ) -> tuple[friction.FrictionState | None, Guides, int, str]:
    """Solve with ``guides``; where a stuck guide's ratio passes a bound, let it slip and solve again."""
    total = 0
    for _ in range(len(guides.signs) + 1):
        state, n, why = friction.newton(prob, z0, guides.parameters(mu), tol)
        total += n
        if state is None:
            return None, guides, total, why
        if not guides.stuck.any():
            return state, guides, total, ""
        tau = state.z[1:1 + state.n_pieces]
        log_ratio = np.log(np.maximum(tau[1:], 1e-300) / np.maximum(tau[:-1], 1e-300))
        bound = mu * state.turns()
        over = np.where(guides.stuck, np.maximum(log_ratio - bound, -bound - log_ratio), -np.inf)
        g = int(np.argmax(over))
        if over[g] <= SLIP_TOL:
            return state, guides, total, ""
        guides = guides.slipping(g, 1.0 if log_ratio[g] > bound[g] else -1.0)
        z0 = state.z
    return None, guides, total, "friction: the guide modes did not settle"


def _z_from_shape(prob: Prepared, shape: Shape | None) -> NDArray | None:
    """Friction shooting variables of a converged Shape of the same topology and taut tendon, else None."""
    if shape is None or not shape.converged or shape.segment_tensions_N is None or shape.winding_mm * prob.active <= 0:
        return None
    theta = shape.warm_start.theta_rad if shape.warm_start is not None else []
    verts = shape.tendon_xy_mm if prob.active > 0 else shape.antagonist_xy_mm
    tensions = shape.segment_tensions_N if prob.active > 0 else shape.info.get("antagonist_segment_tensions_N")
    if prob.topology.rigid:
        tensions = shape.info.get("run_tensions_N")
    nv = prob.topology.n_vertices - 1
    if len(theta) != prob.topology.n_intervals + 1 or verts is None or len(verts) != nv + 1 or tensions is None:
        return None
    d = np.diff(np.asarray(verts, dtype=float), axis=0)
    tau = np.asarray(tensions, dtype=float) / prob.force_scale * prob.radius
    return np.concatenate([[prob.first_unknown(theta)], tau, np.unwrap(np.arctan2(d[:, 1], d[:, 0]))])


def _straight(model: SolverHost, prob: Prepared, start: SolverState | None) -> Shape:
    """The straight rod (w = 0, no loads): frictionless and exact; every piece at zero tension."""
    shape = model.solve_prepared(prob, start)
    return replace(shape, segment_tensions_N=np.zeros(_n_pieces(prob.topology)))


def _n_pieces(topo: Any) -> int:
    """Tendon pieces (the runs inside rigid discs' holes are none)."""
    return int(np.count_nonzero(~hole_runs(topo)))


def to_shape(model: SolverHost, prob: Prepared, state: friction.FrictionState | None, iters: int, ms: float, method: str,
             why: str, direction: str, guides: Guides, build_ms: float) -> Shape:
    """The Shape of a friction state (or a failed Shape when ``state`` is None)."""
    topo = prob.topology
    piece = ~hole_runs(topo)  # the runs that are tendon pieces
    nv = int(np.count_nonzero(piece))
    extra = {"direction": direction, "friction_coefficient": prob.design.tendon.friction_coefficient,
             "stuck_guides": [int(g) + 1 for g in np.flatnonzero(guides.stuck)]}
    if state is None:
        failed = SolverState(np.zeros(topo.n_core), 0.0, 0.0, prob.design.winding_mm, None, prob.active)
        shape = shape_of(prob, failed, iters, False, why or "no solution", ms, method, build_ms,
                         model.config.resolution_mm, extra=extra)
        return replace(shape, segment_tensions_N=np.zeros(nv))
    runs = state.tensions_scaled(prob.radius)
    if topo.rigid:
        extra["run_tensions_N"] = (runs * prob.force_scale).tolist()
    tensions = runs[piece]
    lam = float(runs[0])
    lam_m, lam_a = (lam, 0.0) if prob.active > 0 else (0.0, lam)
    st = SolverState(state.core, lam_m, lam_a, prob.design.winding_mm, None, prob.active)
    prob.readout_cache = (st, state.out)
    fs = prob.force_scale
    if prob.active < 0:
        extra["antagonist_segment_tensions_N"] = (tensions * fs).tolist()
    shape = shape_of(prob, st, iters, True, "ok", ms, method, build_ms, model.config.resolution_mm, extra=extra)
    main = tensions * fs if prob.active > 0 else np.zeros(nv)
    return replace(shape, segment_tensions_N=main)
