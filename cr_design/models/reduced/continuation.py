"""Cold start of the fast path: continuation from the straight rod (under loads, settling first).

Newton's method on the shooting system (`cr_design.models.reduced.shooting`) converges only from a
nearby start; from a cold start the equilibrium is reached by continuation, the way a robot gets
there: under loads (gravity) the straight rod first settles under its weight at w = 0 (load factor
0 -> 1), and is then wound to w (w in steps of at most STEP_RAD predicted change of any tendon
angle, halved on failure). Where several stable equilibria exist, this returns the one on that
branch.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from cr_design.models.reduced import shooting

#: Cold continuation: steps of at most this predicted change of any tendon angle, rad.
STEP_RAD = 2.2
#: The same under loads, where several stable equilibria may exist and a long step can land on
#: another branch; also the largest step of the load continuation (`settle`).
LOADED_STEP_RAD = 0.25

Finish = Callable[[NDArray, int, Any], tuple[Any, int, str]]


def cold(prob: Any, resid: Any, jac: Any, tol: float, finish: Finish) -> tuple[Any, int, str]:
    """The equilibrium of ``prob`` (a `cr_design.models.reduced.problem.Prepared`) by continuation.

    Args:
        prob: the design at its winding; ``prob.active`` is the taut tendon.
        resid, jac: the shooting functions. tol: Newton's tolerance on max |r|.
        finish: ``finish(z, iterations, jacobian) -> (state or None, iterations, reason)`` turns
            the final z into the model's state and checks it; a reason containing "reversed" (a
            step over the pinch onto a crossed state) makes the last step shorter instead.

    Returns:
        (state or None, Newton iterations, reason of a failure).
    """
    z0, dz, J0 = linear_predictor(prob, jac)
    total = 0
    if prob.has_loads:  # the physical branch: the rod first settles under its weight at w = 0
        z0, J0, n, why = settle(prob, resid, jac, z0, J0, tol)
        total += n
        if z0 is None:
            return None, total, why
        e = np.zeros(len(z0))
        e[-1] = prob.active / prob.L
        try:
            dz = -np.linalg.solve(J0, e)
        except np.linalg.LinAlgError:
            return None, total, "newton: singular Jacobian after settling under the loads"
    w = prob.design.winding_mm
    step_rad = LOADED_STEP_RAD if prob.has_loads else STEP_RAD
    n_steps = max(1, int(np.ceil(np.abs(w * dz[2:]).max() / step_rad)))
    done, z_done, J_done = 0.0, z0, J0
    prev: tuple[float, NDArray] | None = None
    step = 1.0 / n_steps
    smallest = min(1.0 / 128, step / 8)
    for _ in range(4 * n_steps + 24):  # a bounded number of Newton solves
        frac = min(1.0, done + step)
        sub = prob if frac == 1.0 else prob.at_winding(w * frac, prob.active)
        if prev is None:
            guess = z_done + (frac - done) * w * dz
        else:  # tangent predictor with the converged step's Jacobian
            e = np.zeros(len(z_done))
            e[-1] = prob.active / prob.L
            try:
                guess = z_done - (frac - done) * w * np.linalg.solve(J_done, e)
            except np.linalg.LinAlgError:
                guess = z_done + (frac - done) / (done - prev[0]) * (z_done - prev[1])
        z, ok, iters, why, J = shooting.newton(resid, jac, guess, (sub.pd, sub.pw), tol, J_done)
        total += iters
        good = ok and float(z[1]) >= 0.0
        reason = why if not ok else "newton: negative tension"
        if good and frac == 1.0:
            final = finish(z, total, J)
            if final[0] is not None or "reversed" not in final[2]:
                return final
            good, reason = False, final[2]  # a step over the pinch onto a crossed state: shorter steps
        if good:
            if prob.has_loads:
                step = adapt(step, z, z_done)
            prev = (done, z_done)
            done, z_done, J_done = frac, z, J
        else:
            step *= 0.5
            if step < smallest:
                return None, total, reason
    return None, total, "newton: continuation did not reach w"


def adapt(step: float, z_new: NDArray, z_old: NDArray) -> float:
    """The next step of a continuation under loads: the last one scaled so that the largest change
    of an angle (theta_1, the tendon's directions) would be LOADED_STEP_RAD (factor 0.5 to 2)."""
    change = max(abs(float(z_new[0] - z_old[0])), float(np.abs(z_new[2:] - z_old[2:]).max(initial=0.0)))
    return step * min(2.0, max(0.5, LOADED_STEP_RAD / max(change, 1e-12)))


def settle(prob: Any, resid: Any, jac: Any, z0: NDArray, J0: NDArray, tol: float
           ) -> tuple[NDArray | None, NDArray | None, int, str]:
    """The equilibrium at w = 0 under the loads, by continuation in the load factor from the
    straight rod (0 -> 1, steps halved on failure); returns (z, jacobian, iterations, reason).

    This is how a robot settles before it is wound: of the several stable equilibria that
    gravity can give a long, heavy rod, the cold solve follows the one connected to the
    straight rod, then (in `cold`) winds it from there.
    """
    sub = prob.at_winding(0.0, prob.active)
    pw = sub.pw
    r_full = np.asarray(resid(z0, prob.pd, pw)).ravel()  # the straight rod balances at factor 0
    try:
        dz = -np.linalg.solve(J0, r_full)
    except np.linalg.LinAlgError:
        return None, None, 0, "newton: singular Jacobian of the straight rod"
    angles = np.abs(np.concatenate([dz[:1], dz[2:]]))
    n_steps = max(1, int(np.ceil(angles.max() / LOADED_STEP_RAD)))
    step = 1.0 / n_steps
    smallest = min(1.0 / 256, step / 8)
    done, z_done, J_done, prev = 0.0, z0, J0, None
    total, why = 0, ""
    for _ in range(4 * n_steps + 64):
        if done >= 1.0 - 1e-12:
            return z_done, J_done, total, ""
        frac = min(1.0, done + step)
        if prev is None:
            guess = z_done + (frac - done) * dz
        else:  # secant predictor
            guess = z_done + (frac - done) / (done - prev[0]) * (z_done - prev[1])
        pd = prob.pd if frac == 1.0 else prob.loads_scaled(frac)
        z, ok, iters, why, J = shooting.newton(resid, jac, guess, (pd, pw), tol, J_done)
        total += iters
        if ok and float(z[1]) >= 0.0:
            prev = (done, z_done)
            done, z_done, J_done = frac, z, J if J is not None else J_done
            step = adapt(step, z, prev[1])
        else:
            step *= 0.5
            if step < smallest:
                return None, None, total, (why if not ok else "newton: negative tension") + " (settling under the loads)"
    return None, None, total, "newton: settling under the loads did not finish"


def linear_predictor(prob: Any, jac: Any) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray]:
    """z of the straight rod, dz/dw there (linear beam theory) and the Jacobian there."""
    topo = prob.topology
    out = prob.comp.read(np.zeros(topo.n_x), prob.p_dm)
    verts = (out.v_main if prob.active > 0 else out.v_ant).T
    z0 = shooting.start_from_vertices(0.0, 0.0, prob.radius, verts)
    J = np.asarray(jac(z0, prob.pd, prob.pw))
    rhs = np.zeros(len(z0))
    rhs[-1] = prob.active / prob.L
    try:
        dz = -np.linalg.solve(J, rhs)
    except np.linalg.LinAlgError:
        dz = np.zeros(len(z0))
    return z0, dz, J
