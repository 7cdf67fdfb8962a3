"""Several tendons: the fast path of the solve, the condensed Newton (`several_shooting`) continued to the windings.

From a start (the last solution of the same design, or the straight rod without tension) the
parameters move along a straight line to the asked ones: each taut tendon's target path from its
path at the start to l0_t - w_motor(t), and from the straight rod the loads from 0 to 1. Steps are
sized by the tangent (its largest predicted change of an angle or a tension moment at most
`STEP_RAD`, `LOADED_STEP_RAD` under loads), predicted along it and halved on a failed Newton run.
Which tendons are taut changes where a tendon's margin crosses 0 (`follow`, `edge_set`); at the
end the active-set check of `cr_design.models.reduced.several_solve` (`check`) applies, and a
tendon that it turns taut is pulled from its path to its target by the same continuation.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from cr_design.models.reduced.continuation import LOADED_STEP_RAD
from cr_design.models.reduced.several import SeveralPrepared
from cr_design.models.reduced.several_shooting import (Condensed, build, condensed_topology, newton,
                                                       straight_z)

#: Continuation steps of at most this predicted change of any angle or tension moment (z), rad. Two
#: taut tendons that oppose each other start, in linear theory, on a branch of large tensions that
#: the rod leaves as it bends; a longer step can land on another equilibrium of the same taut set
#: (3 of 30 random three-tendon designs at 2.2 rad, none at 0.5, each checked by a sweep in 40 steps).
STEP_RAD = 0.5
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
    crosses 0 (linear interpolation); there, and wherever a margin is 0 (the straight rod), `edge_set`
    chooses which tendons are taut from the tangent, so that they turn smoothly."""
    topo = c.topology
    n_tension = sum(topo.n_tensions)
    step_rad = LOADED_STEP_RAD if line.prep.has_loads else STEP_RAD
    taut = taut.copy()
    s, step, iters, turns = 0.0, None, 0, 0
    q = margins(c, z, line, s, taut)
    edge = np.abs(q) <= SLACK
    while s < 1.0:
        if np.any(edge) and turns < 4 * len(taut):
            turns += 1
            new, jac = edge_set(c, z, line, s, taut, edge, q)
            if not np.array_equal(new, taut):
                taut, q = new, margins(c, z, line, s, new)
        edge[:] = False
        if jac is None:
            jac = np.asarray(c.jac(z, line.params(s, taut)))
        tangent = _tangent(c, z, jac, line, s, taut)
        finite = bool(np.all(np.isfinite(tangent)))
        if step is None:
            change = float(np.abs(tangent).max()) if finite else 0.0  # angles and tension moments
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
            with np.errstate(divide="ignore", invalid="ignore"):  # a margin already below 0: q = qn
                frac = np.where(turn, np.clip(q / np.where(turn, q - qn, 1.0), 0.0, 1.0), np.inf)
            t = int(np.argmin(frac))
            s_e = s + float(frac[t]) * (s1 - s)
            edge[t] = True
            if s_e - s <= 1e-9:  # at the start of the step: it turns there, and the step is taken again
                q[t] = -np.inf
                continue
            if s1 - s_e > 1e-9:  # inside the step: the equilibrium where the margin crosses 0
                ze, ok, it, _, je = newton(c.resid, c.jac, z + float(frac[t]) * (zn - z), line.params(s_e, taut),
                                           tol, n_tension, jac)
                iters += it
                if ok:
                    zn, s1, jn = ze, s_e, je
                    qn = margins(c, zn, line, s1, taut)
        z, s, q = zn, s1, qn
        jac = jn
    return z, jac, taut, True, iters, ""


def edge_set(c: Condensed, z: NDArray, line: Line, s: float, taut: NDArray, edge: NDArray, q: NDArray
             ) -> tuple[NDArray, NDArray | None]:
    """The taut set to continue with from an equilibrium where the ``edge`` tendons may turn, and its Jacobian.

    Of the edge tendons' 2^m states (the others keep theirs; one with a negative margin turns), the
    one whose tangent exists (the linearized equations are consistent: two taut tendons on one route
    need one target) and keeps every edge margin from falling (a taut tendon's tension, a slack one's
    target minus its path), with the fewest turns. One exact Jacobian with every tendon taut gives them
    all: a slack tendon's row is its first tension's."""
    topo = c.topology
    n_t = len(taut)
    every = np.ones(n_t, dtype=bool)
    p = line.params(s, every)
    j_all = np.asarray(c.jac(z, p))
    h = 1e-7
    dr_all = (c.resid(z, line.params(s + h, every)) - c.resid(z, p)) / h
    rows = 1 + sum(topo.base.pieces) + np.arange(n_t)
    first = np.array([sl.start for sl in topo.tension_slices()])
    forced = edge & (q < -SLACK)
    free = np.flatnonzero(edge & ~forced)
    base = taut.copy()
    base[forced] = ~taut[forced]
    best: tuple[int, NDArray, NDArray] | None = None
    for bits in itertools.product((True, False), repeat=len(free)):
        cand = base.copy()
        cand[free] = bits
        J, dr = j_all.copy(), dr_all.copy()
        for t in np.flatnonzero(~cand):
            J[rows[t]] = 0.0
            J[rows[t], first[t]] = 1.0
            dr[rows[t]] = 0.0
        tangent = -np.linalg.lstsq(J, dr, rcond=None)[0]
        if not np.all(np.isfinite(tangent)) or \
                np.abs(J @ tangent + dr).max() > 1e-6 * max(1.0, float(np.abs(dr).max())):
            continue  # inconsistent
        rate = np.where(cand, tangent[first], -(j_all[rows] @ tangent + dr_all[rows]))
        if np.any(rate[edge] < -1e-9):
            continue
        turns = int(np.sum(cand != taut))
        if best is None or turns < best[0]:
            best = (turns, cand, J)
    if best is None:  # (no state keeps every margin: the edge tendons with the lowest margin turn)
        base[edge & (q <= q[edge].min())] = ~taut[edge & (q <= q[edge].min())]
        return base, None
    return best[1], best[2]


def _tangent(c: Condensed, z: NDArray, jac: NDArray, line: Line, s: float, taut: NDArray) -> NDArray:
    """dz/ds along ``line`` at an equilibrium z (forward difference of the residual in s)."""
    h = 1e-7
    dr = (c.resid(z, line.params(s + h, taut)) - c.resid(z, line.params(s, taut))) / h
    if not np.all(np.isfinite(dr)):
        return np.full(len(z), np.nan)
    return -np.linalg.lstsq(jac, dr, rcond=None)[0]
