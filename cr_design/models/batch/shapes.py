"""The reduced model's sweep of one design on the batched solver: one [`Shape`][cr_design.shape.Shape] per winding.

`sweep_shapes(design, windings_mm, direction, config)` returns what
``ReducedModel(config).sweep(design, windings_mm, direction=direction)`` returns, solved by the
batched kernels: frictionless, the sorted distinct windings in one call of
[`cr_design.models.batch.solver.sweep`][cr_design.models.batch.solver.sweep] (a frictionless
equilibrium does not depend on the path); with friction, a row of growing |w| wound on the ``wind``
slip branch (or of falling |w| on ``release``) by `cr_design.models.batch.friction.sweep_slip`, any
other path (reversals, the tendon sticking) by `cr_design.models.batch.hysteresis.sweep_path`. The
centreline, disc poses, both tendons' vertices, the tensions and the diagnostics are read from the
stations' positions (the Hencky chain's angles and strains recovered exactly,
`chain_angles`), so the Shapes agree with the single-design model's to rounding
(tests/test_batch_shapes.py, with a spring tendon, per-guide friction factors and rigid discs
tests/test_batch_spring.py: <= 1e-6 mm).

A frictionless winding w < 0 is the mirror image (y -> -y) of |w|, the antagonist taut: the discrete
equations are symmetric. Where the batch does not cover the sweep (`covers`: gravity, whose w < 0
is no mirror image and whose w = 0 is no straight rod; a kernel not yet compiled) or any winding
fails (the reduced model
then says why, its reach included), it returns None and the caller solves with the reduced model.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from cr_design.design import Design
from cr_design.models.reduced.config import ReducedConfig
from cr_design.shape import Shape, WarmStart


def kernel_cached(dispatcher: Any) -> bool:
    """Whether Numba's cache holds a compiled version of ``dispatcher`` (a ``cache=True`` kernel):
    then loading it takes a fraction of a second, else the first call compiles it (minutes of CPU)."""
    stats = getattr(dispatcher, "stats", None)
    if stats is None or not getattr(stats, "cache_path", None):
        return True  # another Numba: assume it is there
    name = f"{Path(dispatcher.py_func.__code__.co_filename).stem}.{dispatcher.py_func.__name__}-*.nbi"
    return any(Path(stats.cache_path).glob(name))


def _plan(design: Design, ws: NDArray[np.float64], direction: str) -> str | None:
    """Which batched sweep solves ``ws``: ``"frictionless"``, ``"slip"`` (one slip branch), ``"path"``
    (with reversals), or None (not covered)."""
    if design.tendon.friction_coefficient == 0.0:
        return "frictionless"
    nz = ws[ws != 0.0]
    lead = int(np.argmax(ws != 0.0)) if len(nz) else len(ws)
    if len(nz) and np.all(ws[lead:] != 0.0) and len(set(np.sign(nz))) == 1:
        growing = np.all(np.diff(np.abs(ws[lead:])) > 0)
        falling = lead == 0 and np.all(np.diff(np.abs(ws)) < 0)
        if (growing and (direction == "wind" or lead > 0 or len(ws) == 1)) or (falling and direction == "release"):
            return "slip"
    return "path"


def covers(design: Design, windings_mm: NDArray[np.float64], direction: str, config: ReducedConfig,
           compile: bool = False) -> bool:
    """Whether `sweep_shapes` solves this sweep (else None comes back: use the reduced model);
    unless ``compile``, only with the kernels it needs in Numba's cache."""
    from cr_design.models.batch import solver

    ws = np.asarray(windings_mm, dtype=float).ravel()
    if not solver.applies(config) or config.gravity or len(ws) == 0:
        return False
    plan = _plan(design, ws, direction)
    if plan is None:
        return False
    return compile or all(kernel_cached(k) for k in _kernels(plan))


def _kernels(plan: str) -> list[Any]:
    """The compiled entry points a plan calls."""
    if plan == "frictionless":
        from cr_design.models.batch.sweep_kernel import sweep_many

        return [sweep_many]
    if plan == "slip":
        from cr_design.models.batch.friction_lanes import sweep_lanes

        return [sweep_lanes]
    from cr_design.models.batch.path_kernel import walk

    return [walk]


def sweep_shapes(design: Design, windings_mm: NDArray[np.float64] | list[float], direction: str = "wind",
                 config: ReducedConfig | None = None, compile: bool = False) -> list[Shape] | None:
    """The reduced model's sweep of ``design`` through ``windings_mm`` (in order) on the batched solver.

    Args:
        design: thin or rigid discs; any friction coefficient (its design winding is ignored).
        windings_mm: the sweep, shape (W,), mm, each below l0 in size.
        direction: the first step's slip branch with friction (``wind`` or ``release``).
        config: the reduced model's settings.
        compile: compile a kernel that is not in Numba's cache (else None: a command line does not
            wait minutes for a sweep that the reduced model solves in seconds).
    Returns:
        One converged Shape per winding, or None where the batch does not cover the sweep
        (`covers`) or a winding failed.
    """
    config = config or ReducedConfig()
    ws = np.asarray(windings_mm, dtype=float).ravel()
    if len(ws):
        for w in (ws.min(), ws.max()):
            design.check_winding(float(w), field_name="windings_mm")
    if not covers(design, ws, direction, config, compile):
        return None
    t0 = time.perf_counter()
    plan = _plan(design, ws, direction)
    from cr_design.models.batch.chain import prepare

    chain = prepare([design], config.resolution_mm, config.axial, friction=plan != "frictionless")
    s = chain.s_mm[:, 0]
    stuck: NDArray | None = None
    runs: NDArray | None = None  # with friction every run's tension (rigid discs: the runs in the holes too)
    dirs = step_directions(ws, direction)
    if plan == "frictionless":
        from cr_design.models.batch.solver import sweep

        pos = np.unique(np.abs(ws[ws != 0.0]))  # w < 0: the mirror image of |w| (the antagonist taut)
        pos = pos[np.concatenate([[True], np.diff(pos) > 1e-9])] if len(pos) else pos  # repeats to rounding: one
        xy = np.zeros((len(ws), len(s), 2))
        xy[:, :, 0] = s
        tension = np.zeros((len(ws), 1))
        iters = np.zeros(len(ws), dtype=np.int64)
        if len(pos):
            res = sweep([design], pos[None, :], s, config, chain=chain)
            if not res.converged.all():
                return None
            at = np.clip(np.searchsorted(pos, np.abs(ws) - 1e-9), 0, len(pos) - 1)
            on = ws != 0.0
            xy[on] = res.points_mm[0, at[on]]
            xy[ws < 0.0, :, 1] *= -1.0
            tension[on, 0] = res.tension_N[0, at[on]]
            seen: set[int] = set()
            for i in np.flatnonzero(on):  # each distinct winding's iterations counted once
                if at[i] not in seen:
                    iters[i] = res.iterations[0, at[i]]
                    seen.add(int(at[i]))
    elif plan == "slip":
        from cr_design.models.batch.friction import sweep_slip

        lead = int(np.argmax(ws != 0.0))
        row = ws[lead:] if dirs[lead] == "wind" else ws[::-1]
        res = sweep_slip([design], row[None, :], s, dirs[lead], config, chain=chain)
        if not res.converged.all():
            return None
        pts, ten, its, run = res.points_mm[0], res.tension_N[0], res.iterations[0], res.run_tension_N[0]
        if dirs[lead] != "wind":
            pts, ten, its, run = pts[::-1], ten[::-1], its[::-1], run[::-1]
        runs = np.concatenate([np.zeros((lead, run.shape[1])), run])
        xy = np.concatenate([np.stack([np.broadcast_to(s, (lead, len(s))), np.zeros((lead, len(s)))], axis=-1), pts])
        tension = np.concatenate([np.zeros((lead, ten.shape[1])), ten])
        iters = np.concatenate([np.zeros(lead, dtype=np.int64), its])
        stuck = np.zeros((len(ws), max(ten.shape[1] - 1, 0)), dtype=bool)
    else:
        from cr_design.models.batch.hysteresis import sweep_path

        res, stuck_b = sweep_path([design], ws[None, :], s, direction, config)
        if not res.converged.all():
            return None
        xy, tension, iters, stuck = res.points_mm[0], res.tension_N[0], res.iterations[0], stuck_b[0]
        runs = res.run_tension_N[0]
    ms = (time.perf_counter() - t0) * 1e3 / len(ws)
    return _shapes(design, chain, config, ws, xy, tension, iters, ms, dirs if stuck is not None else None, stuck,
                   runs)


def step_directions(ws, first: str) -> list[str]:
    """Each sweep step's direction, as the reduced model's hysteresis sweep takes it: the first
    step's is ``first``, then ``wind`` where |w| grows, ``release`` where it shrinks, else the last one."""
    out, prev_w, prev = [], 0.0, first
    for k, w in enumerate(float(v) for v in ws):
        d = first if k == 0 else "wind" if abs(w) > abs(prev_w) else "release" if abs(w) < abs(prev_w) else prev
        out.append(d)
        prev_w, prev = w, d
    return out


def chain_angles(xy: NDArray[np.float64], spacing: NDArray[np.float64], axial: bool
                 ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The Hencky chain's station angles and interval strains from its station positions.

    Each interval of the chain (`cr_design.models.reduced.kinematics.chain_positions`) moves by
    g (1 + eps) cos(h) along the mean angle m of its end stations (h: half their difference), so
    theta_{k+1} = 2 m - theta_k from theta_0 = 0 (the clamp), and eps = |d| / (g cos h) - 1.

    Args:
        xy: station positions, shape (W, K + 1, 2), mm. spacing: g_k, shape (K,), mm.
        axial: whether the rod stretches (else the strains are empty).
    Returns:
        Angles, shape (W, K + 1), rad, and strains, shape (W, K) (or (W, 0)).
    """
    d = np.diff(xy, axis=1)
    mean = np.arctan2(d[..., 1], d[..., 0])
    nw, k = mean.shape
    theta = np.zeros((nw, k + 1))
    for i in range(k):
        m = theta[:, i] + (mean[:, i] - theta[:, i] + np.pi) % (2.0 * np.pi) - np.pi  # the branch near theta_k
        theta[:, i + 1] = 2.0 * m - theta[:, i]
    if not axial:
        return theta, np.zeros((nw, 0))
    half = 0.5 * np.diff(theta, axis=1)
    return theta, np.hypot(d[..., 0], d[..., 1]) / (spacing * np.cos(half)) - 1.0


def _vertices(X, Y, TH, st, side, disc, R):
    """Tendon vertices (x, y), shape (W, V + 1, 2): holes at offset side R on the discs, the
    centreline at the crossings."""
    x, y, a = X[:, st], Y[:, st], TH[:, st]
    off = np.where(disc, side * R, 0.0)
    return np.stack([x - off * np.sin(a), y + off * np.cos(a)], axis=-1)


def _shapes(design: Design, chain: Any, config: ReducedConfig, ws: NDArray, xy: NDArray, tension: NDArray,
            iters: NDArray, ms: float, dirs: list[str] | None, stuck: NDArray | None,
            runs: NDArray | None = None) -> list[Shape]:
    """One Shape per winding from the stations' positions (W, K + 1, 2) and tensions (W, V) (one
    column without friction), in the reduced model's form (`cr_design.models.reduced.assemble.shape_of`)."""
    from cr_design.models.reduced.grid import station_grid, straight_tendon_mm

    grid = station_grid(design, config.resolution_mm)
    s = grid.s_mm
    TH, EPS = chain_angles(xy, np.diff(s), config.axial)
    X, Y = xy[..., 0], xy[..., 1]
    st, side, disc = chain.vertex_station[:, 0], chain.vertex_side, chain.vertex_disc
    R = design.discs.radius_mm
    vm, va = _vertices(X, Y, TH, st, side, disc, R), _vertices(X, Y, TH, st, -side, disc, R)
    if design.discs.rigid:  # guide 0, the base disc's face, is held by the clamp unstretched (kernel.py)
        b0 = float(chain.base_guide[0]) * design.length_mm
        vm[:, 0], va[:, 0] = (b0, side[0] * R), (b0, -side[0] * R)
    lm, la = (np.hypot(*np.moveaxis(np.diff(v, axis=1), -1, 0)).sum(axis=1) for v in (vm, va))
    l0 = straight_tendon_mm(design, grid)
    di = grid.disc_index
    mu = design.tendon.friction_coefficient
    fields = design.__dict__
    dxy = np.stack([X[:, di], Y[:, di]], axis=-1)
    th_lists, eps_lists = TH.tolist(), EPS.tolist()
    out = []
    for i, w in enumerate(float(v) for v in ws):
        at_w = object.__new__(Design)  # design.with_winding(w) without validating the design W times over:
        at_w.__dict__.update(fields, winding_mm=w)  # only the winding differs, and sweep_shapes checked it
        info: dict[str, Any] = {
            "theta_rad": th_lists[i], "axial_strain": eps_lists[i], "l0_mm": l0,
            "tendon_path_mm": float(lm[i]), "antagonist_path_mm": float(la[i]), "target_path_mm": l0 - w,
            "stations": int(grid.n_intervals + 1), "resolution_mm": config.resolution_mm,
            "solver": "exact" if w == 0.0 else "batch", "build_ms": 0.0}
        main, ant, pieces = float(tension[i, 0]), 0.0, None
        if dirs is not None:  # friction: the pieces' tensions (the straight rod: zeros, frictionless info)
            pieces = np.zeros(tension.shape[1])
        if dirs is not None and w != 0.0:  # the step's direction and stuck guides
            info.update(direction=dirs[i], friction_coefficient=mu,
                        stuck_guides=[int(g) + 1 for g in np.flatnonzero(stuck[i])])
            pieces = tension[i].copy()
            if design.discs.rigid:  # every run's tension, the runs inside the holes included
                info["run_tensions_N"] = runs[i].tolist()
            if w < 0.0:
                info["antagonist_segment_tensions_N"] = pieces.tolist()
                main, ant, pieces = 0.0, main, np.zeros_like(pieces)
        elif w < 0.0:
            main, ant = 0.0, main
        out.append(Shape(
            model="reduced", design=at_w, converged=True, message="ok", s_mm=s,
            x_mm=X[i], y_mm=Y[i], disc_xy_mm=dxy[i], disc_angle_rad=TH[i, di],
            tendon_xy_mm=vm[i], tension_N=main, antagonist_tension_N=ant, antagonist_xy_mm=va[i],
            iterations=int(iters[i]), solve_ms=ms, info=info, segment_tensions_N=pieces,
            warm_start=WarmStart(TH[i], EPS[i])))
    return out


def sweep_or_model(model: Any, design: Design, windings_mm: NDArray[np.float64] | list[float],
                   direction: str = "wind", compile: bool = False) -> list[Shape]:
    """``model.sweep(design, windings_mm, direction=direction)``, on the batched solver where it
    covers the sweep of a reduced model (`sweep_shapes`; the same Shapes), else on ``model``."""
    if getattr(model, "name", None) == "reduced":
        shapes = sweep_shapes(design, windings_mm, direction, model.config, compile)
        if shapes is not None:
            return shapes
    return model.sweep(design, windings_mm, direction=direction)
