"""Several tendons: the solve (continuation in the windings, the active set, IPOPT) and its Shape.

See `cr_design.models.reduced.several` for the equations. A solve starts from the last solution of
the same design (any windings; with ``warm_start``) or from the straight rod. The fast path is the
condensed Newton (`cr_design.models.reduced.several_fast`, on `cr_design.models.reduced.several_shooting`:
1 + T + P unknowns). When it fails, the full system (2 K + P unknowns) is continued in the windings
from there to the asked ones in steps that halve on a failed Newton run; without friction, when
that fails too, IPOPT solves the energy minimum (its multipliers are the tensions) and Newton
polishes its answer. Both paths solve the same discrete equations.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from cr_design.design import Design
from cr_design.models.reduced import several_fast
from cr_design.models.reduced.config import ReducedConfig
from cr_design.models.reduced.several import SeveralPrepared, ipopt, newton, system
from cr_design.models.reduced.several_fast import SLACK, Start, check
from cr_design.models.reduced.several_shooting import condensed_topology, z_of
from cr_design.shape import Shape, WarmStart

#: Smallest continuation step (a fraction of the change of the windings).
MIN_STEP = 1.0 / 512


def _key(design: Design, config: ReducedConfig, direction: str) -> tuple:
    return (design.segments_mm, design.routes, design.rod, design.discs, config, direction)


def _continue(prep: SeveralPrepared, v: NDArray, w_from: NDArray, w_to: NDArray, taut: NDArray, tol: float
              ) -> tuple[NDArray, bool, int]:
    """Newton continued from (v at w_from) to w_to; (v, converged, iterations)."""
    s, ds, iters = 0.0, 1.0, 0
    prev: tuple[float, NDArray] | None = None
    while s < 1.0:
        s1 = min(1.0, s + ds)
        guess = v if prev is None else v + (v - prev[1]) * (s1 - s) / (s - prev[0])
        v1, ok, it = newton(prep, guess, prep.params(w_from + s1 * (w_to - w_from), taut), tol)
        iters += it
        if ok:
            prev, v, s = (s, v), v1, s1
            ds = min(2 * ds, 1.0)
        else:
            ds /= 2
            if ds < MIN_STEP:
                return v, False, iters
    return v, True, iters


def _read(prep: SeveralPrepared, v: NDArray, w: NDArray, taut: NDArray) -> list[NDArray]:
    """`several.system`'s read-out of the full system's state ``v`` as numpy arrays."""
    return [np.asarray(a) for a in system(prep.topology)["read"](v, prep.params(w, taut))]


def _check(prep: SeveralPrepared, v: NDArray, w: NDArray, taut: NDArray) -> tuple[NDArray, str]:
    """(the taut set the state asks for, the reason it is not acceptable or "")."""
    return check(prep, v[prep.topology.n_core:], _read(prep, v, w, taut), w, taut)


def _ipopt(prep: SeveralPrepared, v: NDArray, w: NDArray) -> tuple[NDArray | None, NDArray, int]:
    """IPOPT's answer (x, tensions per piece) and the taut set it finds, or None."""
    cfg = prep.config
    solver = ipopt(prep.topology, cfg.tol, cfg.max_iter)
    nc = prep.topology.n_core
    sol = solver(x0=v[:nc], p=prep.params(w, np.ones(len(prep.l0), dtype=bool)), lbg=-np.inf, ubg=0.0)
    stats = solver.stats()
    lam = np.asarray(sol["lam_g"]).ravel()
    taut = lam > SLACK
    if not stats.get("success", False):
        return None, taut, int(stats.get("iter_count", 0))
    tau = np.concatenate([np.full(n, max(lam[t], 0.0) if taut[t] else 0.0) for t, n in enumerate(prep.topology.pieces)])
    return np.concatenate([np.asarray(sol["x"]).ravel(), tau]), taut, int(stats.get("iter_count", 0))


def solve(design: Design, config: ReducedConfig, direction: str, memory: dict, initial: Any = None,
          condensed: bool = True) -> Shape:
    """The equilibrium of a several-tendon design at ``design.windings_mm``; never raises on solver failure.

    ``condensed`` (the default) tries the condensed Newton path (`cr_design.models.reduced.several_fast`)
    first; False solves with the full system only (the reference the tests and benchmarks compare with)."""
    t0 = time.perf_counter()
    prep = SeveralPrepared(design, config, direction)
    n = prep.topology.n_core + sum(prep.topology.pieces)
    w = np.array(design.windings_mm, dtype=float)
    taut = w[prep.motor] > 0.0
    key = _key(design, config, direction)
    last: Remembered | None = memory.get(key) if config.warm_start else None
    if not np.any(w) and not prep.has_loads:
        return shape_of(prep, np.zeros(n), None, w, np.zeros(len(taut), dtype=bool), True, "ok", 0, t0, "exact")
    iters, why, tol = 0, "", config.tol
    if condensed and config.solver in ("auto", "newton"):
        fast = several_fast.solve(prep, w, None if last is None else last.start, tol)
        if fast.ok:
            _remember(memory, key, Remembered(w.copy(), fast.v.copy(), fast.start))
            return shape_of(prep, fast.v, fast.read, w, fast.taut, True, "ok", fast.iterations, t0, "shooting")
        iters = fast.iterations
    w_from, v = (last.windings_mm, last.v.copy()) if last is not None else (np.zeros_like(w), np.zeros(n))
    method = "newton"
    ok = False
    if config.solver in ("auto", "newton"):
        v, ok, it = _continue(prep, v, w_from, w, taut, tol)
        iters += it
        for _ in range(2 * len(taut) + 1):
            if not ok:
                break
            want, why = _check(prep, v, w, taut)
            if why != "active set":
                break
            taut = want
            v, ok, it = _continue(prep, v, w, w, taut, tol)
            iters += it
        ok = ok and not why
    if not ok and config.solver in ("auto", "ipopt") and not np.any([r.friction_coefficient for r in design.routes]):
        method = "ipopt" if config.solver == "ipopt" else "newton+ipopt"
        vi, taut_i, it = _ipopt(prep, v if np.all(np.isfinite(v)) else np.zeros(n), w)
        iters += it
        if vi is not None:
            vp, polished, it = newton(prep, vi, prep.params(w, taut_i), tol)
            iters += it
            v, taut = (vp if polished else vi), taut_i
            _, why = _check(prep, v, w, taut)
            ok = not why
        else:
            why = "ipopt: no solution"
    if ok:
        read = _read(prep, v, w, taut)
        topo = condensed_topology(prep)
        z = z_of(prep, topo, float(v[0]), v[prep.topology.n_core:], read[5:])
        _remember(memory, key, Remembered(w.copy(), v.copy(), Start(w.copy(), z, taut.copy())))
        return shape_of(prep, v, read, w, taut, True, "ok", iters, t0, method)
    return shape_of(prep, np.zeros(n), None, w, taut, False, why or "newton: no convergence", iters, t0, method)


@dataclass(frozen=True)
class Remembered:
    """The last solution of a design: its windings, the full system's variables and the fast path's start."""

    windings_mm: NDArray[np.float64]
    v: NDArray[np.float64]
    start: Start


def _remember(memory: dict, key: tuple, entry: Remembered) -> None:
    if key not in memory and len(memory) >= 32:
        memory.pop(next(iter(memory)))
    memory[key] = entry


def shape_of(prep: SeveralPrepared, v: NDArray, read: list | None, w: NDArray, taut: NDArray, ok: bool, message: str,
             iters: int, t0: float, method: str) -> Shape:
    """The Shape of a several-tendon state (converged if ``ok``); ``read``: its read-out (`_read`), None: of the
    straight rod (computed here without building the full system)."""
    if read is None:
        read = _straight_read(prep)
    L, fs = prep.L, prep.force_scale
    X, Y, TH = (np.asarray(read[i]).ravel() for i in range(3))
    strain = np.asarray(read[3]).ravel()
    paths = np.asarray(read[4]).ravel() * L
    verts = [np.asarray(read[5 + t]).T * L for t in range(len(prep.layout))]
    tau = v[prep.topology.n_core:] if ok else np.zeros(sum(prep.topology.pieces))
    pieces = [np.maximum(tau[sl], 0.0) * fs * float(t) for sl, t in zip(prep.piece_slices(), taut)]  # slack: 0
    tensions = np.array([p[0] for p in pieces])
    friction = any(r.friction_coefficient for r in prep.design.routes)
    di = prep.grid.disc_index
    info = {"theta_rad": TH.tolist(), "axial_strain": strain.tolist(), "l0_mm": float(prep.l0[0]),
            "tendon_path_mm": float(paths[0]), "target_path_mm": float(prep.targets(w)[0] * L),
            "tendons_l0_mm": prep.l0.tolist(), "tendons_path_mm": paths.tolist(),
            "tendons_target_path_mm": (prep.targets(w) * L).tolist(), "taut": [bool(t) for t in taut],
            "stations": int(prep.grid.n_intervals + 1), "resolution_mm": prep.config.resolution_mm,
            "solver": method, "build_ms": 0.0}
    return Shape(
        model="reduced", design=prep.design, converged=bool(ok), message=message, s_mm=prep.grid.s_mm,
        x_mm=X * L, y_mm=Y * L, disc_xy_mm=np.column_stack([X[di] * L, Y[di] * L]), disc_angle_rad=TH[di],
        tendon_xy_mm=verts[0], tension_N=float(tensions[0]), iterations=int(iters),
        solve_ms=(time.perf_counter() - t0) * 1e3, info=info,
        segment_tensions_N=pieces[0] if friction else None, warm_start=WarmStart(TH, strain),
        tendon_tensions_N=tensions, tendon_vertices_mm=tuple(verts), tendon_piece_tensions_N=tuple(pieces),
    )


def _straight_read(prep: SeveralPrepared) -> list[NDArray]:
    """The read-out of the straight, unloaded rod (`_read`'s layout)."""
    k = prep.topology.n_intervals
    s = prep.grid.s_mm / prep.L
    verts = [np.vstack([s[st], off / prep.L]) for st, off in prep.layout]
    paths = np.array([np.hypot(*np.diff(vx, axis=1)).sum() for vx in verts])
    strain = np.zeros(k if prep.topology.axial else 0)
    return [s, np.zeros(k + 1), np.zeros(k + 1), strain, paths, *verts]
