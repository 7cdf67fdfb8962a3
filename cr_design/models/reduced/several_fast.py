"""Several tendons: the fast path of the solve, the condensed Newton (`several_shooting`) continued to the windings.

From a start (the last solution of the same design, or the straight rod without tension) the
parameters move along a straight line to the asked ones: each taut tendon's target path from its
path at the start to l0_t - w_motor(t), and from the straight rod the loads from 0 to 1. Steps are
sized by the tangent (its largest predicted change of an angle at most `STEP_RAD`, `LOADED_STEP_RAD`
under loads), predicted along it and halved on a failed Newton run. Which tendons are taut is
settled as in `cr_design.models.reduced.several_solve` (an active-set loop, `check`); a tendon that
turns taut is pulled from its path to its target by the same continuation.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from cr_design.models.reduced.continuation import LOADED_STEP_RAD, STEP_RAD
from cr_design.models.reduced.several import SeveralPrepared
from cr_design.models.reduced.several_shooting import (Condensed, build, condensed_topology, newton,
                                                       straight_z)

#: Smallest continuation step (a fraction of the way).
MIN_STEP = 1.0 / 256
#: Slack in the active-set and acceptance checks (scaled tensions and lengths).
SLACK = 1e-9


@dataclass(frozen=True)
class Start:
    """A converged state of the design to start from: its windings (one per motor), z, taut set and Jacobian."""

    windings_mm: NDArray[np.float64]
    z: NDArray[np.float64]
    taut: NDArray[np.bool_]
    jac: NDArray[np.float64] | None = None


@dataclass(frozen=True)
class FastResult:
    """The fast path's answer: ``v`` (the full system's variables: chain, then every piece's tau), ``read``
    (`several.system`'s read-out: X, Y, TH, strain, paths, each tendon's vertices), the state to start the
    next solve from, and whether it converged (else ``message`` says why)."""

    ok: bool
    message: str
    iterations: int
    taut: NDArray[np.bool_]
    v: NDArray[np.float64] | None = None
    read: list | None = None
    start: Start | None = None


def check(prep: SeveralPrepared, tau: NDArray, read: list, w: NDArray, taut: NDArray) -> tuple[NDArray, str]:
    """(the taut set the state asks for, the reason it is not acceptable or "").

    A taut tendon pulling with a negative first tension turns slack, a slack one longer than its
    target turns taut; a tendon piece pointing backward along the rod means two guide holes met."""
    paths, th = np.asarray(read[4]).ravel(), np.asarray(read[2]).ravel()
    targets = prep.targets(w)
    want = taut.copy()
    for t, sl in enumerate(prep.piece_slices()):
        if taut[t] and tau[sl][0] < -SLACK:
            want[t] = False
        if not taut[t] and paths[t] > targets[t] + SLACK:
            want[t] = True
    if not np.array_equal(want, taut):
        return want, "active set"
    for t, (st, _) in enumerate(prep.layout):
        d = np.diff(np.asarray(read[5 + t]), axis=1)
        along = d[0] * np.cos(th[st[:-1]]) + d[1] * np.sin(th[st[:-1]])
        if np.any(along <= 0.0):
            return want, f"tendon {t} piece {int(np.argmin(along)) + 1} reversed (two guide holes met: past the reach)"
    return want, ""


def solve(prep: SeveralPrepared, w: NDArray[np.float64], start: Start | None, tol: float) -> FastResult:
    """The equilibrium at the windings ``w`` (one per motor) by the condensed Newton path, from ``start``
    (None: the straight rod); never raises on a solver failure."""
    c = build(condensed_topology(prep))
    targets = prep.targets(w)
    if start is None:
        taut = w[prep.motor] > 0.0
        z, jac = straight_z(prep, c.topology), None
        line = Line(prep, prep.targets(np.zeros_like(w)), targets, 0.0 if prep.has_loads else 1.0)
    else:
        taut = start.taut.copy()  # a sweep keeps its taut set (the continuation changes it where it must)
        z, jac = start.z, start.jac
        line = Line(prep, prep.targets(start.windings_mm), targets, 1.0)
    z, jac, taut, ok, iters, why = follow(c, z, jac, taut, line, tol)
    for _ in range(2 * len(taut) + 1):
        if not ok:
            break
        out = c.full(z, prep.params(w, taut))
        want, why = check(prep, out[1], out[3:], w, taut)
        if why != "active set":
            break
        line = Line(prep, np.where(want, out[7], targets), targets, 1.0)  # a tendon turned taut: from its path
        z, jac, taut, ok, it, why = follow(c, z, None, want, line, tol)
        iters += it
    if not ok or why:
        return FastResult(False, why or "shooting: no convergence", iters, taut)
    out = c.full(z, prep.params(w, taut))
    if np.any(np.asarray(out[2]) <= 0.0):
        return FastResult(False, "shooting: a piece's direction points against its chord", iters, taut)
    return FastResult(True, "ok", iters, taut, np.concatenate([out[0], out[1]]), out[3:],
                      Start(w.copy(), z.copy(), taut.copy(), jac))


@dataclass(frozen=True)
class Line:
    """The parameters along a continuation, s in [0, 1]: the target paths / L from ``t_from`` to ``t_to``
    (T,), the loads' factor from ``load_from`` to 1."""

    prep: SeveralPrepared
    t_from: NDArray[np.float64]
    t_to: NDArray[np.float64]
    load_from: float

    def targets(self, s: float) -> NDArray[np.float64]:
        return self.t_from + s * (self.t_to - self.t_from)

    def params(self, s: float, taut: NDArray[np.bool_]) -> NDArray[np.float64]:
        return self.prep.params_of(self.targets(s), taut, self.load_from + s * (1.0 - self.load_from))


def margins(c: Condensed, z: NDArray, line: Line, s: float, taut: NDArray) -> NDArray[np.float64]:
    """Per tendon, how far the state is from turning: a taut tendon's first tension, a slack one's target minus
    its path (both scaled; negative: the tendon must turn)."""
    out = c.full(z, line.params(s, taut))
    first = np.array([out[1][sl][0] for sl in line.prep.piece_slices()])
    return np.where(taut, first, line.targets(s) - out[7])


def follow(c: Condensed, z: NDArray, jac: NDArray | None, taut: NDArray, line: Line, tol: float
           ) -> tuple[NDArray, NDArray | None, NDArray, bool, int, str]:
    """Continue the state ``z`` (an equilibrium at ``line``'s start) to its end: (z, jacobian, taut set,
    converged, Newton iterations, reason of a failure).

    Where a tendon must turn (`margins` < 0 after a step), the step is cut back to where its margin
    crosses 0 (linear interpolation) and the tendon turns there, so that it turns smoothly."""
    topo = c.topology
    n_tension = sum(topo.n_tensions)
    angles = np.ones(topo.n_z, dtype=bool)
    angles[1:1 + n_tension] = False
    step_rad = LOADED_STEP_RAD if line.prep.has_loads else STEP_RAD
    taut = taut.copy()
    s, step, iters, turns = 0.0, None, 0, 0
    q = margins(c, z, line, s, taut)
    while s < 1.0:
        if jac is None:
            jac = np.asarray(c.jac(z, line.params(s, taut)))
        tangent = _tangent(c, z, jac, line, s, taut)
        if np.any(np.abs(q) <= SLACK) and turns < 4 * len(taut):  # on the edge: turn a tendon that leaves it
            dq = (margins(c, z + 1e-6 * tangent, line, s + 1e-6, taut) - q) / 1e-6
            leaving = (np.abs(q) <= SLACK) & (dq < 0.0)
            if np.any(leaving):
                t = int(np.argmin(np.where(leaving, dq, np.inf)))
                taut[t] = not taut[t]
                turns += 1
                jac, q = None, margins(c, z, line, s, taut)
                continue
        finite = bool(np.all(np.isfinite(tangent)))
        if step is None:
            change = float(np.abs(tangent[angles]).max()) if finite else 0.0
            step = 1.0 / max(1, math.ceil(change / step_rad))
        s1 = min(1.0, s + step)
        zn, ok, it, why, jn = newton(c.resid, c.jac, z + (s1 - s) * tangent if finite else z, line.params(s1, taut),
                                     tol, n_tension, jac)
        iters += it
        if not ok:
            step *= 0.5
            if step < MIN_STEP:
                return z, None, taut, False, iters, why
            continue
        qn = margins(c, zn, line, s1, taut)
        turn = qn < -SLACK
        if np.any(turn) and turns < 4 * len(taut):
            turns += 1
            frac = np.where(turn, np.clip(q / np.where(turn, q - qn, 1.0), 0.0, 1.0), np.inf)
            t = int(np.argmin(frac))
            s_e = s + float(frac[t]) * (s1 - s)
            if s_e - s <= 1e-9:  # at the start of the step: turn there and take the step again
                taut[t] = not taut[t]
                jac, q = None, margins(c, z, line, s, taut)
                continue
            if s1 - s_e > 1e-9:  # inside the step: the equilibrium where the margin crosses 0
                ze, ok, it, _, je = newton(c.resid, c.jac, z + float(frac[t]) * (zn - z), line.params(s_e, taut),
                                           tol, n_tension, jac)
                iters += it
                if ok:
                    zn, s1, jn = ze, s_e, je
            taut[t] = not taut[t]
            jn, qn = None, margins(c, zn, line, s1, taut)
        z, s, q = zn, s1, qn
        jac = jn
    return z, jac, taut, True, iters, ""


def _tangent(c: Condensed, z: NDArray, jac: NDArray, line: Line, s: float, taut: NDArray) -> NDArray:
    """dz/ds along ``line`` at an equilibrium z (forward difference of the residual in s)."""
    h = 1e-7
    dr = (c.resid(z, line.params(s + h, taut)) - c.resid(z, line.params(s, taut))) / h
    if not np.all(np.isfinite(dr)):
        return np.full(len(z), np.nan)
    return -np.linalg.lstsq(jac, dr, rcond=None)[0]
