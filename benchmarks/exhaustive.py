"""Ground truth for the GA: the global optimum of a reduced design problem by exhaustive search.

Every (d_1..d_N, w) on the grids (sum d_n = L) is evaluated with exactly the fitness the GA uses
(a cold reduced-model solve per point, the ``w-gene`` fitness), in parallel. Then the GA runs on
the same problem for a few seeds; printed: the global optimum, each GA result, its rank among
all grid points, and the evaluations it needed compared with the size of the grid.

With ``--fitness w-sweep`` every segmentation is evaluated once, by the w-sweep fitness with a
stride of 1 (a warm-started sweep over every w-grid value up to past the minimum, then a cold
solve of the best): the best winding of each segmentation, so that larger grids (N = 6) fit in
minutes. Ranks are then among segmentations.

    python benchmarks/exhaustive.py                                  # circle, N = 4, d 15..90/15, w 1..125/2
    python benchmarks/exhaustive.py --target lemniscate --seeds 0 1 2 3
    python benchmarks/exhaustive.py --study penetration-2 --target inchworm:b=0.606 --segments 4 \
        --d-grid 10:50:10 --w-grid 1:75:2 --crossings 2
    python benchmarks/exhaustive.py --target clothoid --segments 6 --d-grid 10:90:10 --w-grid 1:125:1 \
        --fitness w-sweep --seeds 0                                 # the plain study, 10 mm grid
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np


def compositions(total: int, parts: int, high: int):
    """All integer vectors of ``parts`` entries in 0..high that sum to ``total`` (lexicographic)."""
    if parts == 1:
        if 0 <= total <= high:
            yield (total,)
        return
    for first in range(max(0, total - high * (parts - 1)), min(high, total) + 1):
        for rest in compositions(total - first, parts - 1, high):
            yield (first,) + rest


def _grid(text: str):
    from cr_design.optimize.grid import Grid

    lo, hi, st = (float(v) for v in text.split(":"))
    return Grid(lo, hi, st)


def main() -> None:
    from cr_design.metrics import error_percent_from_z
    from cr_design.optimize import FitnessConfig, OptimizerConfig, optimize, study_problem
    from cr_design.optimize.batch_fitness import REDUCED_MODEL
    from cr_design.optimize.parallel import chunks, local_executor

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--study", default="plain")
    ap.add_argument("--target", default="circle")
    ap.add_argument("--segments", type=int, default=4)
    ap.add_argument("--d-grid", type=_grid, default="15:90:15")
    ap.add_argument("--w-grid", type=_grid, default="1:125:2")
    ap.add_argument("--crossings", default=None, help="fixed crossings, e.g. 2 or 2,4 (default: the study's, "
                                                      "'free' is not supported here)")
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    ap.add_argument("--population", type=int, default=24)
    ap.add_argument("--generations", type=int, default=100)
    ap.add_argument("--workers", type=int, default=None)
    ap.add_argument("--fitness", choices=("w-gene", "w-sweep"), default="w-gene",
                    help="w-gene: every (d, w) point; w-sweep: every d with its best w (stride-1 sweep)")
    args = ap.parse_args()
    crossings = tuple(int(v) for v in args.crossings.split(",")) if args.crossings else None
    problem = study_problem(args.study, args.target, n_segments=args.segments, d_grid=args.d_grid,
                            w_grid=args.w_grid, crossings=crossings)
    if problem.crossings == "free":
        raise SystemExit("exhaustive.py: give --crossings (free crossings are not enumerated)")
    sweep = args.fitness == "w-sweep"
    config = FitnessConfig(variant=args.fitness, sweep_stride=1)
    ds = list(compositions(problem.d_index_sum, problem.n_segments, problem.d_grid.size - 1))
    genomes = ds if sweep else [d + (w,) for d in ds for w in range(problem.w_grid.size)]
    size = f"{len(ds)} segmentations, each at its best of {problem.w_grid.size} windings" if sweep else \
        f"{len(ds)} segmentations x {problem.w_grid.size} windings = {len(genomes)} points"
    print(f"cpus {os.cpu_count()}, load average {os.getloadavg()[0]:.2f}; problem: {args.target}, study {args.study}, "
          f"N = {problem.n_segments}, d grid {problem.d_grid}, w grid {problem.w_grid}, crossings "
          f"{problem.crossings}: {size}", flush=True)
    t0 = time.perf_counter()
    with local_executor(args.workers, batched=True) as (ex, workers):
        futures = [ex.submit(REDUCED_MODEL, problem, config, part) for part in chunks(genomes, 8 * workers)]
        evals = []
        for k, f in enumerate(futures, start=1):
            evals.extend(f.result())
            print(f"\r  {k}/{len(futures)} batches, {time.perf_counter() - t0:.0f} s", end="", file=sys.stderr, flush=True)
        print(file=sys.stderr)
    z = np.array([e.z_mm2 for e in evals])
    failed = sum(e.failed_solves for e in evals)
    order = np.argsort(z, kind="stable")
    L, M = problem.length_mm, problem.points
    print(f"exhaustive search: {time.perf_counter() - t0:.1f} s, {failed} failed solves")
    print("best grid points:")
    for r in order[:5]:
        g, wi = (genomes[r], evals[r].w_index[0]) if sweep else (genomes[r][:-1], genomes[r][-1])
        print(f"  d = {list(map(int, problem.segments_mm(g)))}, w = {problem.w_grid.value(wi):g}: "
              f"z = {z[r]:.4f} mm^2, E = {error_percent_from_z(z[r], M, L):.4f} %")
    z_best = float(z[order[0]])
    sorted_z = z[order]
    for variant in ("w-gene", "w-sweep"):
        for seed in args.seeds:
            cfg = OptimizerConfig.from_settings(population=args.population, generations=args.generations,
                                                variant=variant, workers=args.workers)
            r = optimize(problem, cfg, seed=seed, progress=False)
            rank = int(np.searchsorted(sorted_z, r.z_mm2 - 1e-9 * max(1.0, r.z_mm2))) + 1
            print(f"GA {variant:7s} seed {seed}: E = {r.E_percent:.4f} % (global optimum "
                  f"{error_percent_from_z(z_best, M, L):.4f} %), z / z_opt = {r.z_mm2 / z_best:.3f}, rank {rank} of "
                  f"{len(genomes)}, {r.evaluations} evaluations ({100 * r.evaluations / len(genomes):.1f} % of the grid), "
                  f"{r.solves} solves, {r.wall_s:.1f} s, d = {list(map(int, r.design.segments_mm))}, "
                  f"w = {r.poses[0].w_grid_value:g}", flush=True)


if __name__ == "__main__":
    main()
