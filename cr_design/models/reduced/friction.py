"""Capstan friction in the reduced model: one tension per tendon piece (NOTES.md, "Friction and rigid discs").

The taut tendon is a polyline of V straight pieces between guide points (vertex 0 the base guide
hole, vertices 1..V-1 the disc holes and crossing holes, vertex V the tip anchor). At guide g
(between piece g and g + 1, 1-based) it turns by phi_g = |angle of piece g + 1 - angle of piece g|
and, while it slides, T_{g+1} = T_g exp(c phi_g) with c = -mu while it slides toward the motor
(``wind``) and c = +mu toward the tip (``release``). Where it sticks (right after a reversal) the
length of tendon beyond the guide is fixed instead, and the tension ratio may take any value in
[exp(-mu phi_g), exp(+mu phi_g)]; see `cr_design.models.stick`.

Friction is not conservative, so the equilibrium is no energy minimum: it is solved as equations
(the rod's springs; each piece pulls its two end points toward each other with its own tension;
the tendon-length constraint; one row per guide) by the shooting method of
`cr_design.models.reduced.shooting` with z = (theta_1, tau_1..tau_V, phi_1..phi_V), tau_g = T_g L R / EI.
CasADi differentiates the tension factors exp(c phi_g) with respect to the state, so the Newton
Jacobian is exact. Fast path: Newton from a previous friction solution or from the frictionless
equilibrium (all tensions equal); fallback: continuation in mu from the frictionless equilibrium.

The antagonist, when taut (w < 0), obeys the same law: friction acts on whichever tendon is taut,
and the direction names how that tendon slides (``wind``: it is being wound in, |w| grows).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from cr_design.design import direction_sign
from cr_design.errors import InputError
from cr_design.models.reduced import shooting
from cr_design.models.reduced.compiled import Readout
from cr_design.failures import solver_reason
from cr_design.models.reduced.reach import reversed_piece

#: Continuation in mu (the fallback): first step as a fraction of mu, and the smallest one.
MU_STEP, MU_SMALLEST = 0.25, 1.0 / 64


def guide_parameters(signs: NDArray, mu: float | NDArray, stuck: NDArray | None = None, beyond: NDArray | None = None
                     ) -> NDArray[np.float64]:
    """The guide parameters pf = (c_g, stuck_g, beyond_g) of V - 1 guides.

    Args:
        signs: -1 (slides toward the motor) or +1 (toward the tip) per guide, shape (V - 1,).
        mu: friction coefficient, one or one per guide (V - 1,). stuck: 1 where the tendon sticks at the guide (default none).
        beyond: scaled length of tendon beyond each stuck guide (toward the tip), shape (V - 1,).
    """
    signs = np.asarray(signs, dtype=float)
    n = len(signs)
    stuck = np.zeros(n) if stuck is None else np.asarray(stuck, dtype=float)
    beyond = np.zeros(n) if beyond is None else np.asarray(beyond, dtype=float)
    return np.concatenate([signs * mu, stuck, beyond])


def guide_coefficients(prob: Any, factors: tuple[float, ...]) -> float | NDArray[np.float64]:
    """The friction coefficient at each guide point of ``prob``: the design's mu, or mu f_g with
    the per-guide ``factors`` (`cr_design.models.reduced.config.ReducedConfig.guide_friction_factors`),
    shape (V - 1,)."""
    mu = prob.design.tendon.friction_coefficient
    if not factors:
        return mu
    n = prob.topology.n_vertices - 2
    if len(factors) != n:
        raise InputError(f"guide_friction_factors: this design's tendon has {n} guide points (base to tip), "
                         f"got {len(factors)} factors")
    return mu * np.asarray(factors, dtype=float)


def functions(prob: Any) -> tuple[Any, Any, Any]:
    """``(residual, jacobian, full)`` of the friction shooting system of ``prob``'s topology (cached)."""
    def build() -> tuple[Any, Any, Any]:
        from cr_design.models.reduced.codegen import ForwardDifferenceJacobian

        resid, jac, full = shooting.build(prob.topology, prob.comp.readout, friction=True)
        fast = shooting.Buffered(resid)
        jac = shooting.Buffered(jac) if jac is not None else ForwardDifferenceJacobian(fast)
        return fast, jac, shooting.Buffered(full)

    return prob.comp.memo("friction", build)  # kept with the topology's functions, evicted with them


@dataclass(frozen=True, eq=False)
class FrictionState:
    """A converged friction equilibrium in the shooting variables."""

    z: NDArray[np.float64]
    """(theta_1, tau_1..tau_V, phi_1..phi_V)."""
    winding_mm: float
    active: float
    """+1: the main tendon is taut, -1: the antagonist."""
    pf: NDArray[np.float64]
    """The guide parameters it was solved with."""
    core: NDArray[np.float64]
    """NLP core variables (theta_1..theta_K, u_0..u_{K-1})."""
    out: Readout
    """The NLP read-out of the state."""
    jac: NDArray[np.float64] | None = None

    @property
    def n_pieces(self) -> int:
        return (len(self.z) - 1) // 2

    def tensions_scaled(self, radius: float) -> NDArray[np.float64]:
        """T_g L^2 / EI of the pieces, base to tip."""
        return self.z[1:1 + self.n_pieces] / radius

    def turns(self) -> NDArray[np.float64]:
        """phi_g, the turn of the tendon at each guide, rad, shape (V - 1,)."""
        return np.abs(np.diff(self.z[1 + self.n_pieces:]))

    def beyond(self) -> NDArray[np.float64]:
        """Scaled length of the taut tendon beyond each guide (toward the tip), shape (V - 1,)."""
        verts = np.asarray(self.out.v_main if self.active > 0 else self.out.v_ant)
        pieces = np.hypot(*np.diff(verts, axis=1))
        return np.cumsum(pieces[::-1])[::-1][1:]


def expand(z_frictionless: NDArray[np.float64]) -> NDArray[np.float64]:
    """The friction shooting start of a frictionless shooting state: every piece at the same tension."""
    nv = len(z_frictionless) - 2
    return np.concatenate([z_frictionless[:1], np.full(nv, z_frictionless[1]), z_frictionless[2:]])


def newton(prob: Any, z0: NDArray, pf: NDArray, tol: float, jac0: NDArray | None = None, max_iter: int = 30
           ) -> tuple[FrictionState | None, int, str]:
    """Newton's method on the friction system from ``z0``; the state if it converges and is valid."""
    resid, jac, full = functions(prob)
    nv = (len(z0) - 1) // 2
    z, ok, iters, why, J = shooting.newton(resid, jac, z0, (prob.pd, prob.pw, pf), tol, jac0, max_iter=max_iter,
                                           n_tension=nv)
    if not ok:
        return None, iters, why
    out = full(z, prob.pd, prob.pw, pf)
    state = FrictionState(z, prob.design.winding_mm, prob.active, np.array(pf), np.asarray(out[0]).ravel(),
                          Readout.of(out[1:]), J)
    why = accept(prob, state, tol)
    return (None, iters, solver_reason("friction", why)) if why else (state, iters, "")


def accept(prob: Any, state: FrictionState, tol: float) -> str:
    """Empty if ``state`` is a valid friction equilibrium (taut pieces, slack tendon not over-long,
    no piece reversed), else the reason."""
    if not np.all(np.isfinite(state.z)) or not np.all(np.isfinite(state.core)):
        return "non-finite solution"
    if float(state.z[1:1 + state.n_pieces].min()) < -tol:
        return "negative tension in a tendon piece"
    out = state.out
    l_main, l_ant = out.l_main, out.l_ant
    if prob.active > 0 and prob.topology.antagonist and l_ant > prob.targets[1] + tol:
        return "antagonist longer than l0 + w"
    if prob.active < 0 and l_main > prob.targets[0] + tol:
        return "main tendon longer than l0 - w"
    return reversed_piece(prob, out)


def predicted(prob: Any, state: FrictionState) -> tuple[NDArray[np.float64], NDArray | None]:
    """A warm start at ``prob``'s winding from a converged ``state`` of the same topology: its z
    moved along the tangent dz/dw = -J^-1 dr/dw (r's path-length row depends on w by +-1 / L) when
    it carries its Newton Jacobian, with that Jacobian to start from."""
    dw = prob.design.winding_mm - state.winding_mm
    if state.jac is None or dw == 0.0:
        return state.z, state.jac
    e = np.zeros(len(state.z))
    e[1 + state.n_pieces] = prob.active / prob.L
    try:
        return state.z - dw * np.linalg.solve(state.jac, e), state.jac
    except np.linalg.LinAlgError:
        return state.z, None


def slip(prob: Any, mu: float | NDArray, sign: float, starts: list[NDArray | FrictionState], frictionless: Any, tol: float
         ) -> tuple[FrictionState | None, int, str, str]:
    """The slip branch (every guide slides one way) of ``prob``: Newton from each of ``starts`` in
    turn, then from the frictionless equilibrium, then continuation in mu from it.

    Args:
        prob: the design at its winding. mu: friction coefficient (or one per guide, (V - 1,)). sign: see `cr_design.design.direction_sign`.
        starts: friction shooting states z, or converged FrictionStates (started from by
            `predicted`), to try first (e.g. a previous solution).
        frictionless: ``() -> frictionless z or None``, called only when needed.
        tol: Newton's tolerance.

    Returns:
        (state or None, Newton iterations, reason of a failure, method).
    """
    nv = prob.topology.n_vertices - 1
    pf = guide_parameters(np.full(nv - 1, sign), mu)
    total, why = 0, "no start"
    for start in starts:
        z0, jac0 = predicted(prob, start) if isinstance(start, FrictionState) else (start, None)
        state, n, why = newton(prob, z0, pf, tol, jac0)
        total += n
        if state is not None:
            return state, total, "", "newton"
    z_free = frictionless()
    if z_free is None:
        return None, total, "friction: the frictionless equilibrium failed", "newton"
    z_done = expand(z_free)
    state, n, why = newton(prob, z_done, pf, tol)
    total += n
    if state is not None:
        return state, total, "", "newton"
    done, step = 0.0, MU_STEP
    while step >= MU_SMALLEST:
        frac = min(1.0, done + step)
        trial, n, why = newton(prob, z_done, guide_parameters(np.full(nv - 1, sign), frac * mu), tol)
        total += n
        if trial is None:
            step *= 0.5
            continue
        if frac == 1.0:
            return trial, total, "", "newton+mu-continuation"
        done, z_done = frac, trial.z
        step = min(2.0 * step, 1.0 - done)
    return None, total, why + " (continuation in mu)", "newton+mu-continuation"
