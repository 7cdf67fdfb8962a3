"""The reduced spring model: static equilibrium of rod, discs and tendon as an NLP (CasADi + IPOPT).

Physics (NOTES.md): a planar rod clamped at the origin along +x, bending stiffness EI and axial
stiffness EA, discretized as a Hencky bar chain (`cr_design.models.reduced.grid`,
`cr_design.models.reduced.kinematics`); rigid discs perpendicular to the rod at the segment
boundaries; a frictionless tendon made of straight chords between the guide holes at offset R,
through the centreline at the midpoint of each crossing segment, anchored at the tip disc
(``discs.rigid``: the rod rigid over each disc's thickness, the guide holes at the disc faces;
`cr_design.models.reduced.topology`, `cr_design.models.reduced.grid`). The
equilibrium minimizes the rod's potential energy subject to "tendon path <= l0 - w": the tension
is the constraint's multiplier, and a slack tendon has zero tension. The mirrored antagonistic
tendon obeys "path <= l0 + w". Optional: gravity, a spring tendon (tension k (path - (l0 - w))).

Solvers (``ReducedConfig.solver``): IPOPT on the NLP (the robust one; in the sparse lifted form
of `cr_design.models.reduced.lifted`) and Newton's method on the same NLP's optimality conditions
with the taut tendon's constraint active, condensed by shooting (`cr_design.models.reduced.shooting`;
the fast path of "auto" and "newton"). From a cold start the fast path starts from linear beam
theory and continues in w. A Newton answer is accepted only if it passes the checks IPOPT's
answer must pass (tension >= 0, both tendon constraints satisfied, no tendon piece reversed);
otherwise ("auto") IPOPT solves the NLP. Both return the same discrete equilibrium (to the
solver tolerance) where it is unique.

Which equilibrium: under gravity a long, heavy rod can have several stable equilibria at one
winding (all found ones are local minima: the reduced Hessian of the Lagrangian is positive
definite on the tendon constraint's tangent space; they differ in energy). The cold fast path
returns the one a robot reaches when it settles under its weight at w = 0 (continuation in the
load factor from the straight rod) and is then wound to w (continuation in w). A warm start
continues the branch of its start: under loads only a solution of the same design is used as
one, so the answer does not depend on what the model solved before; an explicit ``initial``
shape is always used. IPOPT from the straight rod finds a local minimum, in general but not
necessarily the same one.

The reach: where two guide holes of the taut tendon meet (a straight piece of zero length), the
discs touch; a state past it (a piece pointing backwards) is rejected. A sweep stops there
([`ReducedModel.sweep`][cr_design.models.reduced.model.ReducedModel.sweep]).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from cr_design.design import Design, Tendon, check_direction
from cr_design.errors import InputError
from cr_design.models.reduced import hysteresis, several_solve, shooting, solvers
from cr_design.models.reduced.assemble import NAME, beyond_reach, shape_of
from cr_design.models.reduced.config import ReducedConfig
from cr_design.models.reduced.memory import WarmStarts
from cr_design.models.reduced.outcome import solve_explained
from cr_design.models.reduced.problem import Prepared, SolverState
from cr_design.models.reduced.reach import past_pinch
from cr_design.models.reduced.topology import Topology, hole_runs
from cr_design.shape import ModelCapabilities, Shape


class ReducedModel:
    """The reduced spring model (see the module docstring); ``name = "reduced"``.

    The model remembers its last solution per topology and warm-starts from it (unless
    ``config.warm_start`` is False). Construction only stores the configuration; the NLP of a
    topology is built on first use and cached for the whole process.
    """

    name = NAME
    #: Everything: friction with hysteresis sweeps, gravity, rigid discs.
    capabilities = ModelCapabilities(friction=True, hysteresis=True, gravity=True, rigid_discs=True, sweep=True)

    def __init__(self, config: ReducedConfig | None = None) -> None:
        if config is None:
            config = ReducedConfig()
        if not isinstance(config, ReducedConfig):
            raise InputError(f"config: expected a ReducedConfig, got {type(config).__name__}")
        self.config = config
        self._frictionless = WarmStarts()  # topology -> last solution
        self._friction = WarmStarts()  # (topology, direction) -> last friction state
        self._several_memory: dict = {}  # several tendons: design -> (windings, last solution)

    # -- public API ---------------------------------------------------------------------------
    def solve(self, design: Design, initial: Shape | None = None, *, direction: str = "wind") -> Shape:
        """Static equilibrium of ``design`` at ``design.winding_mm``; never raises on solver failure.

        Args:
            design: the robot and its winding.
            initial: a previous Shape of the same topology to start from (default: this model's
                last solution of that topology, if ``config.warm_start``).
            direction: with friction (``design.tendon.friction_coefficient`` > 0), the slip
                branch: ``"wind"`` or ``"release"`` (`cr_design.models.reduced.hysteresis`);
                without friction it changes nothing.
        """
        if not isinstance(design, Design):
            raise InputError(f"design: expected a Design, got {type(design).__name__}")
        check_direction(direction)
        if design.tendons:
            return self._several(design, direction, initial)
        prob = Prepared(design, self.config)
        start = self.state_from_shape(prob, initial) if initial is not None else None
        if start is None:
            start = self._warm(prob)
        if design.tendon.friction_coefficient > 0.0:
            return hysteresis.solve(self, prob, start, direction, initial)
        if self.config.reach_check and self.config.solver == "auto" and design.winding_mm != 0.0:
            return solve_explained(self, prob, start)
        return self.solve_prepared(prob, start)

    def sweep(self, design: Design, windings_mm: NDArray[np.float64] | list[float], *,
              direction: str = "wind") -> list[Shape]:
        """Equilibria at each winding, in the given order, by continuation.

        With friction the sweep has hysteresis (`cr_design.models.reduced.hysteresis.sweep`: each
        step's direction from the change of |w|, the first step's from ``direction``, the tendon
        sticking after a reversal); without friction ``direction`` changes nothing and:

        The start of each step is extrapolated (polynomial through the last three converged
        states) and the Newton Jacobian is carried along. Returns one Shape per winding; a failed
        step is a Shape with ``converged=False`` and the continuation goes on from the last
        converged one. After a failure only a short Newton run from the extrapolated state is
        tried (no IPOPT, no continuation from the straight rod) until a step converges again.

        The reach: winding shortens the taut tendon's path to l0 - |w|; along the branch its
        shortest straight piece shrinks, and where it reaches zero two guide holes meet (the discs
        touch on the tendon's side). Winding further would need the discs to pass through each
        other, so no larger |w| (same sign) is reachable. When the shortest piece of the last two
        converged steps, extrapolated linearly, is <= 0 at a winding and the solve there fails
        (a short Newton run if the last piece was already under R / 10, else the full solve),
        that winding and every larger |w| of the same sign in the rest of the sweep return a failed
        Shape at once, with the message "beyond the reach of this design: ..." and
        ``info["reach_winding_mm"]`` (where the piece vanishes) and ``info["min_path_mm"]``
        (l0 - |reach|). Failures anywhere else are reported as they are.
        """
        if design.tendons:
            return [self._several(design.with_windings(tuple(np.atleast_1d(w))), direction, None)
                    for w in np.asarray(windings_mm, dtype=float).reshape(-1, design.n_motors)]
        ws = np.asarray(windings_mm, dtype=float).ravel()
        for w in ws:
            design.check_winding(float(w), field_name="windings_mm")
        check_direction(direction)
        if design.tendon.friction_coefficient > 0.0:
            return hysteresis.sweep(self, design, ws, direction)
        shapes: list[Shape] = []
        history: list[SolverState] = []
        base = Prepared(design, self.config)
        small = 0.1 * design.discs.radius_mm
        holes = hole_runs(base.topology)
        failures = 0
        pinch: list[tuple[float, float, int]] = []  # (w, shortest piece mm, its index) of converged steps
        reach: tuple[float, float, float, int] | None = None  # (sign, w of the failed step, w at the reach, piece)
        for w in ws:
            w = float(w)
            prob = base.at_winding(w)
            start = SolverState.predict(history, w) if history else self._warm(prob)
            if reach is not None and np.sign(w) == reach[0] and abs(w) >= abs(reach[1]):
                shapes.append(beyond_reach(prob, start, reach, 0.0, self.config.resolution_mm))
                continue
            past = past_pinch(pinch, w) if failures == 0 else None
            if past is None:
                shape = self.solve_prepared(prob, start, fallback=failures < 1, retry_cold=False)
                if not shape.converged and not history and start is not None:
                    # the first step started from another solve's state (the topology's last
                    # solution, perhaps of another design far along its sweep): go on from the
                    # straight rod instead, as a fresh model would
                    spent = shape.solve_ms
                    shape = self.solve_prepared(prob, None, fallback=True, retry_cold=False)
                    shape = replace(shape, solve_ms=shape.solve_ms + spent)
            else:
                shape = self.solve_prepared(prob, start, fallback=False, retry_cold=False)
                if not shape.converged and pinch[-1][1] >= small:  # far from the pinch: the full solve decides
                    spent = shape.solve_ms
                    shape = self.solve_prepared(prob, start, fallback=True, retry_cold=False)
                    shape = replace(shape, solve_ms=shape.solve_ms + spent)
                if not shape.converged:
                    reach = (float(np.sign(w)), w, past[0], past[1])
                    shape = beyond_reach(prob, start, reach, shape.solve_ms, self.config.resolution_mm)
            failures = 0 if shape.converged else failures + 1
            shapes.append(shape)
            if shape.converged:
                history = [*history[-2:], self.remembered(prob.topology)]
                verts = shape.tendon_xy_mm if prob.active > 0 else shape.antagonist_xy_mm
                pieces = np.linalg.norm(np.diff(verts, axis=0), axis=1)
                pieces[holes] = np.inf  # a run inside a rigid disc's hole keeps its length
                i = int(np.argmin(pieces))
                pinch = [*pinch[-1:], (w, float(pieces[i]), i)]
        return shapes

    def _several(self, design: Design, direction: str, initial: Shape | None) -> Shape:
        """Several tendons (`cr_design.models.reduced.several`); one route at +R to the tip on motor 0,
        wound (w >= 0), is the legacy tendon and solved as it, so its result is the legacy one exactly."""
        r = design.routes[0]
        if len(design.routes) == 1 and r.offset_mm == design.discs.radius_mm and r.end_disc == design.n_segments \
                and design.winding_mm >= 0.0:
            legacy = replace(design, tendons=(), crossings=r.crossings, tendon=Tendon(r.friction_coefficient))
            shape = self.solve(legacy, None if initial is None or initial.design.tendons else initial, direction=direction)
            return replace(shape, design=design, tendon_tensions_N=np.array([shape.tension_N]),
                           tendon_vertices_mm=(shape.tendon_xy_mm,), tendon_piece_tensions_N=(shape.piece_tensions_N,))
        return several_solve.solve(design, self.config, direction, self._several_memory, initial)

    def state_of(self, design: Design) -> SolverState | None:
        """The remembered solution of the design's topology (the next solve's warm start), if any."""
        return self.remembered(Prepared(design, self.config).topology)

    def with_config(self, config: ReducedConfig) -> ReducedModel:
        """A fresh model (nothing remembered) with other settings."""
        return type(self)(config)

    # -- the solver host (memory.SolverHost): what hysteresis and outcome use ----------------
    def remember(self, prob: Prepared, state: SolverState) -> None:
        """Keep ``state`` as the warm start of its topology."""
        self._frictionless.put(prob.topology, prob, state)

    def remembered(self, topology: Topology) -> SolverState | None:
        """The last frictionless solution of ``topology``, if any."""
        return self._frictionless.get(topology)

    def friction_start(self, prob: Prepared, direction: str, checked: bool = True) -> Any:
        """The last friction state of ``prob``'s topology on the slip branch ``direction``; with
        ``checked``, only if it is a warm start here (``warm_start``, the same taut tendon, and
        under loads the same design), else None."""
        last = self._friction.get((prob.topology, direction), prob, checked and prob.has_loads)
        if checked and (not self.config.warm_start or last is None or last.active != prob.active):
            return None
        return last

    def remember_friction(self, prob: Prepared, direction: str, state: Any) -> None:
        """Keep a friction state as the warm start of its topology and direction."""
        self._friction.put((prob.topology, direction), prob, state)

    def _warm(self, prob: Prepared) -> SolverState | None:
        """The remembered start for ``prob``: the last solution of its topology (if ``warm_start``).

        Under loads (gravity) a long rod can have several stable equilibria, and Newton's method
        from another design's solution may end on any of them; so under loads only a solution of
        the same design (at another winding) is used, and otherwise the cold continuation finds
        the branch connected to the straight rod. The answer then does not depend on what the
        model solved before.
        """
        if not self.config.warm_start:
            return None
        return self._frictionless.get(prob.topology, prob, prob.has_loads)

    def state_from_shape(self, prob: Prepared, shape: Shape) -> SolverState | None:
        """The solver state of a converged Shape of the same topology (a warm start), else None."""
        topo = prob.topology
        ws = shape.warm_start
        if ws is None or not shape.converged or len(ws.theta_rad) != topo.n_intervals + 1:
            return None
        theta = ws.theta_rad
        core = [theta[1:]]
        if topo.axial:
            eps = ws.axial_strain if len(ws.axial_strain) else np.zeros(topo.n_intervals)
            if len(eps) != topo.n_intervals:
                return None
            core.append(eps / prob.alpha)
        fs = prob.force_scale
        lam_m, lam_a = shape.tension_N / fs, shape.antagonist_tension_N / fs
        active = 1.0 if shape.winding_mm >= 0 else -1.0
        verts = shape.tendon_xy_mm if active > 0 else shape.antagonist_xy_mm
        z = None
        if verts is not None and len(verts) == topo.n_vertices:
            z = shooting.start_from_vertices(prob.first_unknown(theta), lam_m if active > 0 else lam_a, prob.radius, verts)
        return SolverState(np.concatenate(core), lam_m, lam_a, shape.winding_mm, z, active)

    def solve_prepared(self, prob: Prepared, start: SolverState | None, fallback: bool = True,
                       retry_cold: bool = True) -> Shape:
        """The frictionless solve of a prepared design with the configured solver(s).

        ``fallback=False`` tries only Newton from ``start``; ``retry_cold`` lets IPOPT start from
        the straight rod when its warm start fails (not in sweeps, where the next step goes on).
        """
        t0 = time.perf_counter()
        cfg = self.config
        topo = prob.topology
        if prob.design.winding_mm == 0.0 and not prob.has_loads:
            state, iters, why, method, build_ms = SolverState(np.zeros(topo.n_core), 0.0, 0.0, 0.0, None, 1.0), 0, "", \
                "exact", 0.0
        else:
            state, iters, why, method, build_ms = self._run_solvers(prob, start, fallback, retry_cold)
        ms = (time.perf_counter() - t0) * 1e3 - build_ms
        if state is not None:
            self.remember(prob, state)
            return shape_of(prob, state, iters, True, "ok", ms, method, build_ms, cfg.resolution_mm)
        failed = start if start is not None else SolverState.straight(prob)
        return shape_of(prob, failed, iters, False, why or "no solution", ms, method, build_ms, cfg.resolution_mm)

    def _run_solvers(self, prob: Prepared, start: SolverState | None, fallback: bool, retry_cold: bool
                     ) -> tuple[SolverState | None, int, str, str, float]:
        """(state or None, iterations, reason, method, ms spent building solvers) of the configured solvers."""
        cfg, comp = self.config, prob.comp
        state, iters, why, method, build_ms = None, 0, "", "", 0.0
        if cfg.solver in ("auto", "newton"):
            build_ms += _build_ms(comp.has_shooting(cfg.codegen), lambda: comp.shooting(cfg.codegen))
            state, iters, why = solvers.shoot(prob, start, cfg, cold=fallback or start is None)
            method = "newton"
        if state is None and (cfg.solver == "ipopt" or (cfg.solver == "auto" and fallback)):
            build_ms += _build_ms(comp.has_ipopt(start is not None), lambda: comp.ipopt(start is not None))
            state, it2, why2 = solvers.ipopt(prob, start)
            iters += it2
            if state is None and start is not None and retry_cold:  # the warm start misled IPOPT
                build_ms += _build_ms(comp.has_ipopt(False), lambda: comp.ipopt(False))
                state, it3, why2 = solvers.ipopt(prob, None)
                iters += it3
            why = why2 if state is None else ""
            method = "ipopt" if not method else method + "+ipopt"
        return state, iters, why, method, build_ms


def _build_ms(ready: bool, build: Callable[[], object]) -> float:
    """Build a solver unless it is ``ready``; the time that took, ms."""
    if ready:
        return 0.0
    t0 = time.perf_counter()
    build()
    return (time.perf_counter() - t0) * 1e3
