"""The reduced spring model: static equilibrium of rod, discs and tendon as an NLP (CasADi + IPOPT).

Physics (NOTES.md): a planar rod clamped at the origin along +x, bending stiffness EI and axial
stiffness EA, discretized as a Hencky bar chain (:mod:`cr_design.models.grid`,
:mod:`cr_design.models.kinematics`); rigid discs perpendicular to the rod at the segment
boundaries; a frictionless tendon made of straight chords between the guide holes at offset R,
through the centreline at the midpoint of each crossing segment, anchored at the tip disc. The
equilibrium minimizes the rod's potential energy subject to "tendon path <= l0 - w": the tension
is the constraint's multiplier, and a slack tendon has zero tension. The mirrored antagonistic
tendon obeys "path <= l0 + w". Optional: gravity, a spring tendon (tension k (path - (l0 - w))).

Solvers (``ReducedConfig.solver``): IPOPT on the NLP (the robust one; in the sparse lifted form
of :mod:`cr_design.models.lifted`) and Newton's method on the same NLP's optimality conditions
with the taut tendon's constraint active, condensed by shooting (:mod:`cr_design.models.shooting`;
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
(:meth:`ReducedModel.sweep`).
"""

from __future__ import annotations

import time
from dataclasses import replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from cr_design.design import Design
from cr_design.errors import InputError
from cr_design.models.config import ReducedConfig
from cr_design.models import continuation, shooting
from cr_design.models.outcome import failure_message, solve_explained
from cr_design.models.reach import past_pinch, reversed_piece
from cr_design.models.topology import Topology
from cr_design.models.problem import _Problem, _State
from cr_design.shape import Shape

_INF = float("inf")


class ReducedModel:
    """The reduced spring model (see the module docstring); ``name = "reduced"``.

    The model remembers its last solution per topology and warm-starts from it (unless
    ``config.warm_start`` is False). Construction only stores the configuration; the NLP of a
    topology is built on first use and cached for the whole process.
    """

    name = "reduced"

    def __init__(self, config: ReducedConfig | None = None) -> None:
        if config is None:
            config = ReducedConfig()
        if not isinstance(config, ReducedConfig):
            raise InputError(f"config: expected a ReducedConfig, got {type(config).__name__}")
        self.config = config
        self._last: dict[Topology, _State] = {}
        self._last_of: dict[Topology, tuple] = {}  # the design (without its winding) of each _last

    # -- public API ---------------------------------------------------------------------------
    def solve(self, design: Design, initial: Shape | None = None) -> Shape:
        """Static equilibrium of ``design`` at ``design.winding_mm``; never raises on solver failure.

        Args:
            design: the robot and its winding.
            initial: a previous Shape of the same topology to start from (default: this model's
                last solution of that topology, if ``config.warm_start``).
        """
        if not isinstance(design, Design):
            raise InputError(f"design: expected a Design, got {type(design).__name__}")
        prob = _Problem(design, self.config)
        start = self._state_from_shape(prob, initial) if initial is not None else None
        if start is None:
            start = self._warm(prob)
        if self.config.reach_check and self.config.solver == "auto" and design.winding_mm != 0.0:
            return solve_explained(self, prob, start)
        return self._solve(prob, start)

    def sweep(self, design: Design, windings_mm: NDArray[np.float64] | list[float]) -> list[Shape]:
        """Equilibria at each winding, in the given order, by continuation.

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
        ws = np.asarray(windings_mm, dtype=float).ravel()
        for w in ws:
            design.check_winding(float(w), field_name="windings_mm")
        shapes: list[Shape] = []
        history: list[_State] = []
        base = _Problem(design, self.config)
        small = 0.1 * design.discs.radius_mm
        failures = 0
        pinch: list[tuple[float, float, int]] = []  # (w, shortest piece mm, its index) of converged steps
        reach: tuple[float, float, float, int] | None = None  # (sign, w of the failed step, w at the reach, piece)
        for w in ws:
            w = float(w)
            prob = base.at_winding(w)
            start = _State.predict(history, w) if history else self._warm(prob)
            if reach is not None and np.sign(w) == reach[0] and abs(w) >= abs(reach[1]):
                shapes.append(self._beyond(prob, start, reach, 0.0))
                continue
            past = past_pinch(pinch, w) if failures == 0 else None
            if past is None:
                shape = self._solve(prob, start, fallback=failures < 1, retry_cold=False)
            else:
                shape = self._solve(prob, start, fallback=False, retry_cold=False)
                if not shape.converged and pinch[-1][1] >= small:  # far from the pinch: the full solve decides
                    spent = shape.solve_ms
                    shape = self._solve(prob, start, fallback=True, retry_cold=False)
                    shape = replace(shape, solve_ms=shape.solve_ms + spent)
                if not shape.converged:
                    reach = (float(np.sign(w)), w, past[0], past[1])
                    shape = self._beyond(prob, start, reach, shape.solve_ms)
            failures = 0 if shape.converged else failures + 1
            shapes.append(shape)
            if shape.converged:
                history = [*history[-2:], self._last[prob.topology]]
                verts = shape.tendon_xy_mm if prob.active > 0 else shape.antagonist_xy_mm
                pieces = np.linalg.norm(np.diff(verts, axis=0), axis=1)
                i = int(np.argmin(pieces))
                pinch = [*pinch[-1:], (w, float(pieces[i]), i)]
        return shapes

    def _beyond(self, prob: _Problem, start: _State | None, reach: tuple[float, float, float, int], ms: float
                ) -> Shape:
        """The failed Shape of a winding past the design's reach (see :meth:`sweep`); ``ms`` spent on it so far."""
        t0 = time.perf_counter()
        w_reach, piece = reach[2], reach[3]
        min_path = prob.l0 - abs(w_reach)
        which = "the tendon path cannot shorten past l0 - w" if reach[0] > 0 else \
            "the antagonist's path cannot shorten past l0 + w"
        message = (f"beyond the reach of this design: {which} = {min_path:.2f} mm (tendon piece {piece + 1}"
                   f" shrinks to zero, two guide holes meet, at w = {w_reach:.2f} mm)")
        topo = prob.topology
        w = prob.design.winding_mm
        state = start if start is not None else _State(np.zeros(topo.n_core), 0.0, 0.0, w, None, prob.active)
        shape = self._shape(prob, state, 0, False, message, 0.0, "reach", 0.0, explain=False,
                            extra={"reach_winding_mm": w_reach, "min_path_mm": min_path})
        return replace(shape, solve_ms=ms + (time.perf_counter() - t0) * 1e3)

    # -- internals ----------------------------------------------------------------------------
    @staticmethod
    def _identity(design: Design) -> tuple:
        return (design.segments_mm, design.crossings, design.rod, design.discs)

    def _warm(self, prob: _Problem) -> _State | None:
        """The remembered start for ``prob``: the last solution of its topology (if ``warm_start``).

        Under loads (gravity) a long rod can have several stable equilibria, and Newton's method
        from another design's solution may end on any of them; so under loads only a solution of
        the same design (at another winding) is used, and otherwise the cold continuation finds
        the branch connected to the straight rod. The answer then does not depend on what the
        model solved before.
        """
        if not self.config.warm_start:
            return None
        start = self._last.get(prob.topology)
        if start is not None and prob.has_loads and self._last_of.get(prob.topology) != self._identity(prob.design):
            return None
        return start

    def _state_from_shape(self, prob: _Problem, shape: Shape) -> _State | None:
        topo = prob.topology
        theta = np.asarray(shape.info.get("theta_rad", []), dtype=float)
        if not shape.converged or len(theta) != topo.n_intervals + 1:
            return None
        core = [theta[1:]]
        if topo.axial:
            eps = np.asarray(shape.info.get("axial_strain") or np.zeros(topo.n_intervals), dtype=float)
            if len(eps) != topo.n_intervals:
                return None
            core.append(eps / prob.alpha)
        fs = prob.force_scale
        lam_m, lam_a = shape.tension_N / fs, shape.antagonist_tension_N / fs
        active = 1.0 if shape.winding_mm >= 0 else -1.0
        verts = shape.tendon_xy_mm if active > 0 else shape.antagonist_xy_mm
        z = None
        if verts is not None and len(verts) == topo.n_vertices:
            z = shooting.start_from_vertices(theta[1], lam_m if active > 0 else lam_a, prob.radius, verts)
        return _State(np.concatenate(core), lam_m, lam_a, shape.winding_mm, z, active)

    def _solve(self, prob: _Problem, start: _State | None, fallback: bool = True, retry_cold: bool = True) -> Shape:
        """Solve with the configured solver(s).

        ``fallback=False`` tries only Newton from ``start``; ``retry_cold`` lets IPOPT start from
        the straight rod when its warm start fails (not in sweeps, where the next step goes on).
        """
        t0 = time.perf_counter()
        cfg = self.config
        topo = prob.topology
        w = prob.design.winding_mm
        build_ms = 0.0
        if w == 0.0 and not prob.has_loads:
            state, iters, why, method = _State(np.zeros(topo.n_core), 0.0, 0.0, 0.0, None, 1.0), 0, "", "exact"
        else:
            state, iters, why, method = None, 0, "", ""
            if cfg.solver in ("auto", "newton"):
                if not prob.comp.has_shooting(cfg.codegen):
                    tb = time.perf_counter()
                    prob.comp.shooting(cfg.codegen)
                    build_ms += (time.perf_counter() - tb) * 1e3
                state, iters, why = self._shoot(prob, start, cold=fallback or start is None)
                method = "newton"
            if state is None and (cfg.solver == "ipopt" or (cfg.solver == "auto" and fallback)):
                if not prob.comp.has_ipopt(start is not None):
                    tb = time.perf_counter()
                    prob.comp.ipopt(start is not None)
                    build_ms += (time.perf_counter() - tb) * 1e3
                state, it2, why2 = self._ipopt(prob, start)
                iters += it2
                if state is None and start is not None and retry_cold:  # the warm start misled IPOPT
                    if not prob.comp.has_ipopt(False):
                        tb = time.perf_counter()
                        prob.comp.ipopt(False)
                        build_ms += (time.perf_counter() - tb) * 1e3
                    state, it3, why2 = self._ipopt(prob, None)
                    iters += it3
                why = why2 if state is None else ""
                method = "ipopt" if not method else method + "+ipopt"
        ms = (time.perf_counter() - t0) * 1e3 - build_ms
        if state is not None:
            self._last[topo] = state
            self._last_of[topo] = self._identity(prob.design)
            return self._shape(prob, state, iters, True, "ok", ms, method, build_ms)
        failed = start if start is not None else _State(np.zeros(topo.n_core), 0.0, 0.0, w, None, prob.active)
        return self._shape(prob, failed, iters, False, why or "no solution", ms, method, build_ms)

    def _x_full(self, prob: _Problem, core: NDArray, lam_m: float, lam_a: float) -> NDArray:
        topo = prob.topology
        if not topo.spring:
            return core
        deltas = [max(lam_m, 0.0) * prob.inv_k] + ([max(lam_a, 0.0) * prob.inv_k] if topo.antagonist else [])
        return np.concatenate([core, deltas])

    def _accept(self, prob: _Problem, state: _State, out: Any = None) -> str:
        """Empty if ``state`` is a valid tension-only equilibrium, else the reason (keeps the read-out)."""
        tol = 1e-7
        x = self._x_full(prob, state.core, state.lam_main, state.lam_ant)
        if not np.all(np.isfinite(x)):
            return "non-finite solution"
        if out is None:
            out = prob.comp.readout(x, prob.p_dm)
        prob.readout_cache = (state, out)
        l_main, l_ant = float(np.asarray(out[6]).ravel()[0]), float(np.asarray(out[7]).ravel()[0])
        if state.lam_main < -tol or state.lam_ant < -tol:
            return "negative tension"
        if l_main - max(state.lam_main, 0.0) * prob.inv_k > prob.targets[0] + tol:
            return "main tendon longer than l0 - w"
        if prob.topology.antagonist and l_ant - max(state.lam_ant, 0.0) * prob.inv_k > prob.targets[1] + tol:
            return "antagonist longer than l0 + w"
        return reversed_piece(prob, out)

    def _shoot(self, prob: _Problem, start: _State | None, cold: bool = True) -> tuple[_State | None, int, str]:
        """The fast path: Newton on the shooting system from the warm start or (``cold``) a continuation."""
        resid, jac, _ = prob.comp.shooting(self.config.codegen)
        tol = self.config.tol
        iters = 0
        if start is not None and start.z is not None and start.active == prob.active:
            z0 = start.z
            dw = prob.design.winding_mm - start.winding_mm
            if dw and start.jac is not None:  # tangent predictor: d(target)/dw = -/+ 1 / L
                e = np.zeros(len(z0))
                e[-1] = prob.active / prob.L
                try:
                    z0 = z0 - dw * np.linalg.solve(start.jac, e)
                except np.linalg.LinAlgError:
                    pass
            z, ok, iters, why, J = shooting.newton(resid, jac, z0, (prob.pd, prob.pw), tol, start.jac,
                                                   max_iter=12 if cold else 4)
            if ok:
                return self._from_z(prob, z, iters, J)
            if self.config.solver == "auto" or not cold:
                return None, iters, why
        # Cold: linear beam theory (after settling under the loads), continuation in w.
        state, n, why = continuation.cold(prob, resid, jac, tol, lambda z, it, J: self._from_z(prob, z, it, J))
        return state, iters + n, why

    def _from_z(self, prob: _Problem, z: NDArray, iters: int, J: NDArray | None) -> tuple[_State | None, int, str]:
        _, _, full = prob.comp.shooting(self.config.codegen)
        out = full(z, prob.pd, prob.pw)
        core = np.asarray(out[0]).ravel()
        lam = float(z[1]) / prob.radius
        lam_m, lam_a = (lam, 0.0) if prob.active > 0 else (0.0, lam)
        state = _State(core, lam_m, lam_a, prob.design.winding_mm, z, prob.active, J)
        why = self._accept(prob, state, out[1:])
        if why:
            return None, iters, "newton: " + why
        return state, iters, ""

    def _ipopt(self, prob: _Problem, start: _State | None) -> tuple[_State | None, int, str]:
        topo = prob.topology
        comp = prob.comp
        warm = start is not None
        solver = comp.ipopt(warm)
        n_eq, n_g = comp.n_eq, comp.n_g
        if warm:
            base = self._x_full(prob, start.core, start.lam_main, start.lam_ant)
            lam_t = [start.lam_main] + ([start.lam_ant] if topo.antagonist else [])
        else:
            base = np.zeros(topo.n_x)
            lam_t = [0.0] * n_g
        x0 = comp.lift(base, prob.p_dm)
        lbx = np.full(len(x0), -_INF)
        lbx[topo.n_core:topo.n_x] = 0.0
        ubg = np.concatenate([np.zeros(n_eq), prob.targets[:n_g]])
        lbg = np.concatenate([np.zeros(n_eq), np.full(n_g, -_INF)])
        lam_g0 = np.concatenate([np.zeros(n_eq), lam_t])
        try:
            sol = solver(x0=x0, p=prob.p_dm, lbx=lbx, ubx=_INF, lbg=lbg, ubg=ubg, lam_g0=lam_g0)
            st = solver.stats()
        except RuntimeError as exc:  # CasADi raises on evaluation errors (NaN) despite error_on_fail
            return None, 0, f"ipopt: {exc}".splitlines()[0]
        x = np.asarray(sol["x"]).ravel()
        lam = np.asarray(sol["lam_g"]).ravel()[n_eq:]
        slack = ubg[n_eq:] - np.asarray(sol["g"]).ravel()[n_eq:]
        lam[slack > 1e-9] = 0.0  # an interior point's multiplier of an inactive constraint is ~mu / slack
        lam_m = float(lam[0])
        lam_a = float(lam[1]) if topo.antagonist else 0.0
        iters = int(st.get("iter_count", 0))
        if not st.get("success", False):
            return None, iters, f"ipopt: {st.get('return_status', 'failed')}"
        core = x[: topo.n_core]
        raw = _State(core, lam_m, lam_a, prob.design.winding_mm, None, 1.0)
        why = self._accept(prob, raw)
        if why:
            return None, iters, "ipopt: " + why
        lam_m, lam_a = max(lam_m, 0.0), max(lam_a, 0.0)
        active = 1.0 if lam_m >= lam_a else -1.0
        out = prob.readout_cache[1]
        verts = np.asarray(out[4] if active > 0 else out[5]).T
        z = shooting.start_from_vertices(float(core[0]), lam_m if active > 0 else lam_a, prob.radius, verts)
        state = _State(core, lam_m, lam_a, prob.design.winding_mm, z, active)
        prob.readout_cache = (state, out)
        return state, iters, ""

    def _shape(self, prob: _Problem, state: _State, iters: int, ok: bool, message: str, ms: float,
               method: str, build_ms: float, explain: bool = True, extra: dict | None = None) -> Shape:
        lam_m, lam_a = (max(state.lam_main, 0.0), max(state.lam_ant, 0.0)) if ok else (0.0, 0.0)
        cached = prob.readout_cache
        if ok and cached is not None and cached[0] is state:
            out = cached[1]
        else:
            out = prob.comp.readout(self._x_full(prob, state.core, lam_m, lam_a), prob.p_dm)
        X, Y, TH, EPS, VM, VA, LM, LA = (np.asarray(v) for v in out)
        L = prob.L
        X, Y, TH = X.ravel() * L, Y.ravel() * L, TH.ravel()
        reach_hint = False
        if explain and not ok and state.winding_mm != 0.0:  # the start (last good or extrapolated state) explains it
            pieces = np.linalg.norm(np.diff((VM if state.active > 0 else VA).T, axis=0), axis=1) * L
            i = int(np.argmin(pieces))
            if pieces[i] < 0.05 * prob.design.discs.radius_mm:
                reach_hint = True
                message += (f" (the tendon's piece {i + 1} shrinks to {pieces[i]:.2f} mm: two guide holes meet,"
                            " past the model's reach)")
        if not ok:
            message = failure_message(message, reach_hint)
        g = prob.grid
        di = g.disc_index
        info: dict[str, Any] = {
            "theta_rad": TH.tolist(),
            "axial_strain": EPS.ravel().tolist() if prob.topology.axial else [],
            "l0_mm": prob.l0,
            "tendon_path_mm": float(LM.item()) * L,
            "antagonist_path_mm": float(LA.item()) * L,
            "target_path_mm": prob.targets[0] * L,
            "stations": int(g.n_intervals + 1),
            "resolution_mm": self.config.resolution_mm,
            "solver": method,
            "build_ms": build_ms,
            **(extra or {}),
        }
        return Shape(
            model=self.name, design=prob.design, converged=bool(ok), message=message,
            s_mm=g.s_mm, x_mm=X, y_mm=Y,
            disc_xy_mm=np.column_stack([X[di], Y[di]]), disc_angle_rad=TH[di],
            tendon_xy_mm=VM.T * L, tension_N=lam_m * prob.force_scale,
            antagonist_tension_N=lam_a * prob.force_scale,
            antagonist_xy_mm=VA.T * L if prob.topology.antagonist else None,
            iterations=int(iters), solve_ms=float(ms), info=info,
        )


