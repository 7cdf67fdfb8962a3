"""Equilibria per CPU second of several-tendon bodies: the reduced model vs the batched several-tendon solver.

The bodies are random two-motor genomes of the penetration (i) study (L = 180 mm, N = 6, tendon t on
motor t, random sides, crossings and end discs). For each body:

* batched sweep: motor 0 swept through its whole signed grid (-75..75 mm, the optimizer's motor
  grid) with motor 1 fixed, each winding continued from the last
  (:func:`cr_design.models.batch.several_solver.sweep`, what the coordinate search and a winding
  grid need);
* batched cold: single solves from the straight rod at ``--cold`` random windings per body;
* reduced: cold ``ReducedModel.solve`` (the several-motor evaluator's model) at the first
  ``--single`` of those windings, the largest deviation of the two centrelines where both
  solved (mm) and the points where they differ (co-contracted antagonists have several
  equilibria: `cr_design.models.batch.several_solver`).

Printed: equilibria, CPU seconds (``time.process_time``), wall seconds, equilibria per CPU second,
failed points, the deviation and the load average (this project's machine has two cores shared by
several users).

    python benchmarks/bench_several_batch.py
    python benchmarks/bench_several_batch.py --bodies 20 --single 2 --json benchmarks/results/bench_several_batch.json
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np
from record import Record, add_json_option


def main() -> None:
    from cr_design.models.batch.several_solver import applies, prepare, sweep
    from cr_design.optimize import study_problem
    from cr_design.optimize.config import FitnessConfig, GAConfig
    from cr_design.optimize.ga import GeneticAlgorithm
    from cr_design.optimize.motor_fitness import MotorEvaluator
    from cr_design.optimize.motors import Body, motor_values

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--bodies", type=int, default=10, help="random two-motor bodies")
    ap.add_argument("--cold", type=int, default=20, help="cold batched solves per body")
    ap.add_argument("--single", type=int, default=1, help="cold reduced-model solves per body")
    ap.add_argument("--seed", type=int, default=0)
    add_json_option(ap)
    args = ap.parse_args()
    rec = Record("bench_several_batch", "Several tendons: batched solver throughput")
    problem = study_problem("penetration-1", ["circle", "two-half-circles", "sine"], motors=2)
    ev = MotorEvaluator(problem, FitnessConfig(variant="w-gene"))
    cfg = ev.batch_config
    ga = GeneticAlgorithm(ev.layout, GAConfig(), np.random.default_rng(args.seed))
    rng = np.random.default_rng(args.seed + 1)
    values = motor_values(problem)
    bodies = []
    while len(bodies) < args.bodies:
        body = Body(problem, ev.layout, ga.random_genome())
        d = body.design((len(values) // 2,) * 2)
        if d is not None and applies(d, cfg):
            bodies.append((body, d))
    sweep(prepare(bodies[0][1], cfg), [[1.0, 1.0]])  # load (or compile) the kernels outside the timing
    rows = {}

    def timed(label, fn):
        c0, w0 = time.process_time(), time.perf_counter()
        n, failed = fn()
        c, w = time.process_time() - c0, time.perf_counter() - w0
        rows[label] = (n, failed, c, w)
        print(f"{label:16s} {n:7d} equilibria  {c:8.2f} CPU s  {w:8.2f} wall s  {n / c:10.1f} /CPU s  {failed} failed",
              flush=True)

    indices = [rng.integers(0, len(values), (args.cold, 2)) for _ in bodies]

    def batched_sweep():
        n = failed = 0
        for (body, d), idx in zip(bodies, indices):
            w = np.array([body.windings_mm((i, idx[0, 1])) for i in range(len(values))])
            s = sweep(prepare(d, cfg), w)
            n, failed = n + len(w), failed + int((~s.converged).sum())
        return n, failed

    cold = []

    def batched_cold():
        n = failed = 0
        for (body, d), idx in zip(bodies, indices):
            chain = prepare(d, cfg)
            for row in idx:
                s = sweep(chain, [body.windings_mm(row)])
                cold.append(s)
                n, failed = n + 1, failed + int(not s.converged[0])
        return n, failed

    dev = [0.0, 0, 0]  # largest deviation, points both solved, points that differ by more than 1e-6 mm

    def reduced():
        n = failed = 0
        for k, ((body, d), idx) in enumerate(zip(bodies, indices)):
            for j, row in enumerate(idx[:args.single]):
                shape = ev.model.solve(d.with_windings(body.windings_mm(row)))
                b = cold[k * args.cold + j]
                if shape.converged and b.converged[0]:
                    e = float(np.abs(b.xy_mm[0] - shape.xy_mm).max())
                    dev[0], dev[1], dev[2] = max(dev[0], e), dev[1] + 1, dev[2] + int(e > 1e-6)
                elif shape.converged != bool(b.converged[0]):
                    dev[2] += 1
                n, failed = n + 1, failed + int(not shape.converged)
        return n, failed

    timed("batched sweep", batched_sweep)
    timed("batched cold", batched_cold)
    timed("reduced cold", reduced)
    print(f"largest centreline deviation batched vs reduced: {dev[0]:.2e} mm on {dev[1]} points both solved; "
          f"{dev[2]} points differ (> 1e-6 mm, or one of the two failed);  load average {os.getloadavg()}")
    for label, (n, failed, c, w) in rows.items():
        rec.figure(f"{label}, equilibria per CPU second", round(n / c, 2), "1/s")
        rec.figure(f"{label}, equilibria", n, "")
        rec.figure(f"{label}, failed", failed, "")
    rec.figure("largest centreline deviation, batched vs reduced", dev[0], "mm")
    rec.figure("points where batched and reduced differ (> 1e-6 mm or one failed)", dev[2], "")
    rec.write(args.json)


if __name__ == "__main__":
    main()
