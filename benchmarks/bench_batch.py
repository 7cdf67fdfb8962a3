"""Equilibria per second per core: the single-design reduced model vs the batched solver, in one run.

For each of the nine published designs' studies (plain, penetration (i), penetration (ii)) a set
of segmentations of the study's grid (the published one first, then random ones of the same
topology class) is wound through the study's whole w grid:

* single: ``ReducedModel.sweep`` (the warm-started continuation the GA's w-sweep uses) on a few
  segmentations;
* batched: :func:`cr_design.models.batch.solver.sweep` on ``--batch`` segmentations in one call;
* friction wind / release: the same segmentations with capstan friction ``--mu`` on the wind and
  on the release slip branch (:func:`cr_design.models.batch.friction.sweep_slip`), the deviation
  against ``ReducedModel.sweep`` (wind) and ``ReducedModel.solve`` (release) of ``--single-friction``
  of them (centreline, mm; piece tensions, relative);
* friction loop: ``--loops`` of them wound up the w grid and back down (stick after the reversal,
  :func:`cr_design.models.batch.hysteresis.sweep_path`), against ``ReducedModel.sweep`` of the same path;
* rigid, rigid friction wind / release: the same segmentations with rigid discs ``--rigid-mm``
  thick (the guides at the disc faces), frictionless and with friction ``--mu`` on both slip
  branches, against cold ``ReducedModel.solve`` of the first one at every fourth winding;
* gravity, rigid gravity, friction gravity: the same segmentations under the weight of rod and
  discs (``--gravity-deg``, -90: -y; each design settles under its weight first), thin and rigid
  discs frictionless and thin discs with friction ``--mu`` winding, against cold
  ``ReducedModel.solve`` with gravity of the first one at every fourth winding;
* spring, spring per-guide: the same segmentations with a spring tendon of ``--spring-k`` N/mm
  (``ReducedConfig.tendon = "spring"``), frictionless and with friction ``--mu`` on the wind branch
  with per-guide friction factors (seeded, in [0.5, 1.5]), against cold ``ReducedModel.solve``
  of the first one at every fourth winding.

Printed per study: equilibria, CPU seconds (``time.process_time``) and wall seconds, equilibria per
CPU second (one process, one core: the figure that the machine's load distorts least), the work
per equilibrium (residuals, Jacobians, and marches of the whole group of lanes, the batched
solver's unit of residual work), failed points, and the largest deviation between the two
solvers' centrelines on the segmentations both solved. The machine's load average is printed
too: this project's machine has two cores shared by several users, so figures vary with the load.

    python benchmarks/bench_batch.py                 # 400 segmentations per study, 3 single sweeps
    python benchmarks/bench_batch.py --batch 2000 --single 5
    python benchmarks/bench_batch.py --json benchmarks/results/bench_batch.json   # for docs/benchmarks.md
    python benchmarks/bench_batch.py --mu 0               # without the friction rows
    python benchmarks/bench_batch.py --no-gravity         # without the gravity rows
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np
from record import Record, add_json_option


def main() -> None:
    from cr_design.io import data_path
    from cr_design.reading import read_json
    from cr_design.models import ReducedConfig, ReducedModel
    from cr_design.models.batch.solver import sweep
    from cr_design.models.batch.friction import sweep_slip
    from cr_design.optimize import study_problem
    from cr_design.optimize.exhaustive import compositions

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--batch", type=int, default=400, help="segmentations per study in the batched run")
    ap.add_argument("--single", type=int, default=3, help="segmentations per study swept by the single-design model")
    add_json_option(ap)
    ap.add_argument("--mu", type=float, default=0.2, help="friction coefficient of the friction rows (0: none)")
    ap.add_argument("--single-friction", type=int, default=1,
                    help="segmentations per study and branch solved by the single-design friction model")
    ap.add_argument("--rigid-mm", type=float, default=3.0,
                    help="disc thickness of the rigid-disc rows (frictionless and friction wind / release; 0: none)")
    ap.add_argument("--loops", type=int, default=100,
                    help="segmentations per study wound up and back (friction loop row)")
    ap.add_argument("--gravity-deg", type=float, default=-90.0,
                    help="direction of gravity of the gravity rows, degrees from +x (default -90: -y)")
    ap.add_argument("--no-gravity", action="store_true", help="without the gravity rows")
    ap.add_argument("--spring-k", type=float, default=1.0,
                    help="tendon stiffness of the spring rows, N/mm (frictionless and per-guide friction wind; 0: none)")
    args = ap.parse_args()
    rec = Record("bench_batch", "Batched solver: equilibria per CPU second")
    published = read_json(data_path("published.json"), "published.json")
    print(f"cpus {os.cpu_count()}, load average {os.getloadavg()[0]:.2f} (1 process)")
    print(f"{'study / target':34s} {'solver':8s} {'equilibria':>10s} {'cpu s':>7s} {'wall s':>7s} {'eq/cpu s':>8s} "
          f"{'res/eq':>6s} {'jac/eq':>6s} {'march':>6s} {'failed':>6s} {'max dev mm':>10s}")
    seen = set()
    totals = {"single": [0, 0.0, 0.0], "batched": [0, 0.0, 0.0], "friction wind": [0, 0.0, 0.0],
              "friction release": [0, 0.0, 0.0], "friction loop": [0, 0.0, 0.0], "rigid": [0, 0.0, 0.0],
              "rigid friction wind": [0, 0.0, 0.0], "rigid friction release": [0, 0.0, 0.0],
              "gravity": [0, 0.0, 0.0], "rigid gravity": [0, 0.0, 0.0], "friction gravity": [0, 0.0, 0.0]}
    for entry in _designs(published):
        study, target, seg, crossings = entry
        key = (study, crossings)
        if key in seen:
            continue
        seen.add(key)
        problem = study_problem(study, target)
        step, lo = problem.d_grid.step, problem.d_grid.minimum
        k0 = tuple(int(round((d - lo) / step)) for d in seg)
        ks = compositions(problem.d_index_sum, problem.n_segments, problem.d_grid.size - 1)
        rng = np.random.default_rng(0)
        pick = [k0] + [ks[i] for i in rng.choice(len(ks), min(len(ks), args.batch) - 1, replace=False)]
        jg = crossings if problem.crossings == "free" else ()
        designs = [problem.base_design(k, jg) for k in pick]
        ws = np.array([[problem.winding_mm(d, v) for v in problem.w_grid.values] for d in designs])
        s = np.linspace(0.0, problem.length_mm, 13)
        sweep(designs[:1], ws[:1], s)  # compile / load the kernel
        t0, c0 = time.perf_counter(), time.process_time()
        res = sweep(designs, ws, s)
        tb, cb = time.perf_counter() - t0, time.process_time() - c0
        model = ReducedModel(ReducedConfig())
        model.sweep(designs[-1], ws[-1][:3])  # build the topology's CasADi functions (not timed)
        t0, c0 = time.perf_counter(), time.process_time()
        singles = [model.sweep(d, ws[b]) for b, d in enumerate(designs[:args.single])]
        ts, cs = time.perf_counter() - t0, time.process_time() - c0
        dev = 0.0
        failed_single = 0
        for b, shapes in enumerate(singles):
            for w, sh in enumerate(shapes):
                failed_single += 0 if sh.converged else 1
                if sh.converged and res.converged[b, w]:
                    dev = max(dev, float(np.abs(sh.point_at(s) - res.points_mm[b, w]).max()))
        n_s, n_b = args.single * ws.shape[1], ws.size
        for key, n, c, t in (("single", n_s, cs, ts), ("batched", n_b, cb, tb)):
            totals[key][0] += n
            totals[key][1] += c
            totals[key][2] += t
        label = f"{study} {','.join(map(str, crossings)) or '-'} ({target})"
        ev = res.evaluations.sum(axis=0) / n_b
        marches = res.marches / n_b
        print(f"{label:34s} {'single':8s} {n_s:10d} {cs:7.2f} {ts:7.2f} {n_s / cs:8.0f} {'':>6s} {'':>6s} {'':>6s} "
              f"{failed_single:6d}")
        print(f"{'':34s} {'batched':8s} {n_b:10d} {cb:7.2f} {tb:7.2f} {n_b / cb:8.0f} {ev[0]:6.2f} "
              f"{ev[1]:6.2f} {marches:6.3f} {int((~res.converged).sum()):6d} {dev:10.2e}", flush=True)
        rec.figure(f"{label}: batched", round(n_b / cb), "equilibria per CPU s",
                   f"{n_b} equilibria; {ev[0]:.2f} residuals, {ev[1]:.2f} Jacobians, {marches:.3f} group marches "
                   f"per equilibrium; {int((~res.converged).sum())} failed")
        rec.figure(f"{label}: single-design sweep", round(n_s / cs), "equilibria per CPU s", f"{n_s} equilibria")
        rec.figure(f"{label}: largest centreline deviation, batched vs single", float(dev), "mm")
        if args.mu > 0.0:
            _friction_rows(designs, ws, s, args, totals, sweep_slip, model)
        if args.rigid_mm > 0.0:
            _rigid_rows(designs, ws, s, args, totals, sweep, sweep_slip)
        if not args.no_gravity:
            _gravity_rows(designs, ws, s, args, totals, sweep, sweep_slip)
        if args.spring_k > 0.0:
            _spring_rows(designs, ws, s, args, totals, sweep, sweep_slip)
    for name, (n, c, t) in totals.items():
        if n == 0:
            continue
        print(f"all studies, {name}: {n} equilibria in {t:.1f} s wall = {n / t:.0f} equilibria/s/core; "
              f"{c:.1f} s of CPU = {n / c:.0f} equilibria per CPU second")
    speedup = totals['batched'][0] / totals['batched'][1] / (totals['single'][0] / totals['single'][1])
    print(f"speed-up {speedup:.1f}x; load average now {os.getloadavg()[0]:.2f}")
    for name, (n, c, t) in totals.items():
        if n:
            rec.figure(f"all studies, {name}", round(n / c), "equilibria per CPU s", f"{n} equilibria, {t:.1f} s wall")
    rec.figure("speed-up, batched over single-design (per CPU second)", round(speedup, 1), "x")
    rec.write(args.json)


def _friction_rows(designs, ws, s, args, totals, sweep_slip, model) -> None:
    """The friction rows of a study: both slip branches batched, and their deviation from the
    single-design friction model on ``args.single_friction`` segmentations."""
    from dataclasses import replace

    fr = [replace(d, tendon=replace(d.tendon, friction_coefficient=args.mu)) for d in designs]
    sweep_slip(fr[:1], ws[:1], s)  # compile / load the kernel
    for direction in ("wind", "release"):
        t0, c0 = time.perf_counter(), time.process_time()
        res = sweep_slip(fr, ws, s, direction)
        tb, cb = time.perf_counter() - t0, time.process_time() - c0
        dev = tdev = 0.0
        for b in range(min(args.single_friction, len(fr))):
            if direction == "wind":
                shapes = model.sweep(fr[b], ws[b], direction="wind")
            else:
                shapes = [model.solve(replace(fr[b], winding_mm=float(w)), direction="release") for w in ws[b]]
            for w, sh in enumerate(shapes):
                if sh.converged and res.converged[b, w]:
                    dev = max(dev, float(np.abs(sh.point_at(s) - res.points_mm[b, w]).max()))
                    tdev = max(tdev, float(np.abs(res.tension_N[b, w] / sh.segment_tensions_N - 1.0).max()))
        n = ws.size
        key = f"friction {direction}"
        totals[key][0] += n
        totals[key][1] += cb
        totals[key][2] += tb
        ev = res.evaluations.sum(axis=0) / n
        print(f"{'':34s} {'fr ' + direction[:4]:8s} {n:10d} {cb:7.2f} {tb:7.2f} {n / cb:8.0f} {ev[0]:6.2f} "
              f"{ev[1]:6.2f} "
              f"{'':>6s} {int((~res.converged).sum()):6d} {dev:10.2e} (tension rel {tdev:.1e})", flush=True)
    _loop_row(fr[:args.loops], np.concatenate([ws, ws[:, -2::-1]], axis=1)[:args.loops], s, args, totals, model)


def _rigid_rows(designs, ws, s, args, totals, sweep, sweep_slip) -> None:
    """The rigid-disc rows of a study (discs ``args.rigid_mm`` thick): frictionless, and with
    friction ``args.mu`` on both slip branches; the deviation against cold single-design solves
    of the first segmentation at every fourth winding."""
    from dataclasses import replace

    from cr_design.models import ReducedConfig

    rd = [replace(d, discs=replace(d.discs, rigid=True, thickness_mm=args.rigid_mm)) for d in designs]
    fr = [replace(d, tendon=replace(d.tendon, friction_coefficient=args.mu)) for d in rd]
    runs = [("rigid", rd, None)] + ([("rigid friction wind", fr, "wind"), ("rigid friction release", fr, "release")]
                                    if args.mu > 0.0 else [])
    for key, ds, direction in runs:
        solve = (lambda d_, w_, s_: sweep(d_, w_, s_)) if direction is None else (
            lambda d_, w_, s_, direction=direction: sweep_slip(d_, w_, s_, direction))
        _timed_row(key, "rigid" if direction is None else "rg " + direction[:4], ds, ws, s, solve,
                   ReducedConfig(), direction, totals)


def _timed_row(key, label, ds, ws, s, solve, config, direction, totals, fresh=False) -> None:
    """One row of extra options: ``solve(designs, windings, s)`` timed on the whole batch (after a
    first call that compiles or loads its kernels), its counts added to ``totals[key]``, and its
    largest centreline deviation against single-design solves with ``config`` of the first design at
    every fourth winding (``fresh``: a new reduced model for each, nothing remembered), printed."""
    from dataclasses import replace

    from cr_design.models import ReducedModel

    solve(ds[:1], ws[:1], s)  # compile / load the kernels
    t0, c0 = time.perf_counter(), time.process_time()
    res = solve(ds, ws, s)
    tb, cb = time.perf_counter() - t0, time.process_time() - c0
    dev = 0.0
    model = ReducedModel(config)
    for w in range(0, ws.shape[1], 4):
        sh = (ReducedModel(config) if fresh else model).solve(replace(ds[0], winding_mm=float(ws[0, w])),
                                                              direction=direction or "wind")
        if sh.converged and res.converged[0, w]:
            dev = max(dev, float(np.abs(sh.point_at(s) - res.points_mm[0, w]).max()))
    n = ws.size
    row = totals.setdefault(key, [0, 0.0, 0.0])
    for i, v in enumerate((n, cb, tb)):
        row[i] += v
    ev = res.evaluations.sum(axis=0) / n
    print(f"{'':34s} {label:8s} {n:10d} {cb:7.2f} {tb:7.2f} {n / cb:8.0f} {ev[0]:6.2f} {ev[1]:6.2f} "
          f"{'':>6s} {int((~res.converged).sum()):6d} {dev:10.2e}", flush=True)


def _gravity_rows(designs, ws, s, args, totals, sweep, sweep_slip) -> None:
    """The gravity rows of a study (``args.gravity_deg``): thin discs and rigid discs (``args.rigid_mm``,
    if any) frictionless, thin discs with friction ``args.mu`` (if any) winding; the deviation against
    cold single-design solves with gravity of the first segmentation at every fourth winding."""
    from dataclasses import replace

    from cr_design.models import ReducedConfig

    config = ReducedConfig(gravity=True, gravity_direction_deg=args.gravity_deg)
    runs = [("gravity", designs, None)]
    if args.rigid_mm > 0.0:
        runs.append(("rigid gravity", [replace(d, discs=replace(d.discs, rigid=True, thickness_mm=args.rigid_mm))
                                       for d in designs], None))
    if args.mu > 0.0:
        runs.append(("friction gravity", [replace(d, tendon=replace(d.tendon, friction_coefficient=args.mu))
                                          for d in designs], "wind"))
    for key, ds, direction in runs:
        solve = (lambda d_, w_, s_: sweep(d_, w_, s_, config)) if direction is None else (
            lambda d_, w_, s_, direction=direction: sweep_slip(d_, w_, s_, direction, config))
        label = {"gravity": "gravity", "rigid gravity": "rg grav", "friction gravity": "fr grav"}[key]
        _timed_row(key, label, ds, ws, s, solve, config, direction, totals, fresh=True)


def _loop_row(fr, ws, s, args, totals, model) -> None:
    """The friction loop row: up the w grid and back down, with hysteresis."""
    from cr_design.models.batch.hysteresis import sweep_path

    sweep_path(fr[:1], ws[:1, :3], s)  # compile / load the kernel
    t0, c0 = time.perf_counter(), time.process_time()
    res, _ = sweep_path(fr, ws, s)
    tb, cb = time.perf_counter() - t0, time.process_time() - c0
    dev = tdev = 0.0
    for b in range(min(args.single_friction, len(fr))):
        for w, sh in enumerate(model.sweep(fr[b], ws[b], direction="wind")):
            if sh.converged and res.converged[b, w]:
                dev = max(dev, float(np.abs(sh.point_at(s) - res.points_mm[b, w]).max()))
                tdev = max(tdev, float(np.abs(res.tension_N[b, w] / sh.segment_tensions_N - 1.0).max()))
    n = ws.size
    for i, v in enumerate((n, cb, tb)):
        totals["friction loop"][i] += v
    ev = res.evaluations.sum(axis=0) / n
    print(f"{'':34s} {'fr loop':8s} {n:10d} {cb:7.2f} {tb:7.2f} {n / cb:8.0f} {ev[0]:6.2f} {ev[1]:6.2f} "
          f"{'':>6s} {int((~res.converged).sum()):6d} {dev:10.2e} (tension rel {tdev:.1e})", flush=True)


def _designs(published):
    """(study, target, segments, crossings) of the published designs (data/published.json)."""
    for row in published["designs"]:
        yield row["study"], row["target"], tuple(float(v) for v in row["segments_mm"]), tuple(row["crossings"])


def _spring_rows(designs, ws, s, args, totals, sweep, sweep_slip) -> None:
    """The spring-tendon rows of a study (k = ``args.spring_k``): frictionless, and with friction
    ``args.mu`` and per-guide factors on the wind branch; the deviation against cold single-design
    solves of the first segmentation at every fourth winding."""
    from dataclasses import replace

    from cr_design.models import ReducedConfig
    from cr_design.models.reduced.topology import guide_holes

    d0 = designs[0]
    n = len(guide_holes(d0.n_segments, d0.crossings, d0.discs.rigid))
    factors = tuple(float(v) for v in np.random.default_rng(0).uniform(0.5, 1.5, n))
    fr = [replace(d, tendon=replace(d.tendon, friction_coefficient=args.mu)) for d in designs]
    runs = [("spring", designs, None, ReducedConfig(tendon="spring", tendon_stiffness_N_mm=args.spring_k))]
    if args.mu > 0.0:
        runs.append(("spring per-guide wind", fr, "wind", ReducedConfig(
            tendon="spring", tendon_stiffness_N_mm=args.spring_k, guide_friction_factors=factors)))
    for key, ds, direction, cfg in runs:
        solve = (lambda d_, w_, s_, cfg=cfg: sweep(d_, w_, s_, cfg)) if direction is None else (
            lambda d_, w_, s_, cfg=cfg: sweep_slip(d_, w_, s_, "wind", cfg))
        _timed_row(key, "spring" if direction is None else "sp guide", ds, ws, s, solve, cfg, direction, totals)


if __name__ == "__main__":
    main()
