"""Benchmark the optimizer's two variants on the paper's nine targets; print the figures.

For each target (with its study's settings, data/published.json) and each variant (w-sweep:
the GA searches d and j, each candidate's winding comes from a warm-started sweep; w-gene: w is
a gene, one solve per candidate), one run per seed under the same wall-time budget. Printed:
final E, the paper's bound, the time to reach half the bound and the bound, evaluations,
solves and failed solves; then a summary per variant (median time to half the bound, median
final E), and the multi-target inchworm case (one body, three poses) next to the separate
designs.

    python benchmarks/bench_optimizer.py                      # all, 45 s per run, seed 0
    python benchmarks/bench_optimizer.py --budget-s 60 --seeds 0 1 --targets circle sine
    python benchmarks/bench_optimizer.py --only multi
"""

from __future__ import annotations

import argparse
import os
import statistics
import time


def _load_published() -> list[dict]:
    from cr_design.io import data_path
    from cr_design.reading import read_json

    return read_json(data_path("published.json"))["designs"]


def _fmt(v, spec=".2f", none="-"):
    return none if v is None else format(v, spec)


def single_runs(args) -> dict:
    from cr_design.optimize import OptimizerConfig, optimize, study_problem

    rows, by_target = [], {}
    for entry in _load_published():
        if args.targets and entry["target"] not in args.targets:
            continue
        bound = float(entry["sim_bound_E_percent"])
        problem = study_problem(entry["study"], entry["target"])
        for variant in args.variants:
            for seed in args.seeds:
                cfg = OptimizerConfig.from_settings(population=args.population, generations=10_000,
                                                    budget_s=args.budget_s, variant=variant, workers=args.workers,
                                                    min_generations=args.min_generations)
                t0 = time.perf_counter()
                r = optimize(problem, cfg, seed=seed, progress=False)
                wall = time.perf_counter() - t0
                row = dict(target=entry["target"], study=entry["study"], variant=variant, seed=seed, bound=bound,
                           E=r.E_percent, t_half=r.time_to_reach(bound / 2), t_bound=r.time_to_reach(bound),
                           gens=r.generations, evals=r.evaluations, solves=r.solves, failed=r.failed_solves,
                           wall=wall, stop=r.stop_reason, d=r.design.segments_mm, j=r.design.crossings,
                           w=r.poses[0].w_grid_value)
                rows.append(row)
                by_target.setdefault(entry["target"], []).append(row)
                print(f"{row['target']:18s} {variant:8s} seed {seed}: E = {row['E']:6.3f} % (bound {bound:g} %), "
                      f"t(E<=bound/2) = {_fmt(row['t_half'], '.1f')} s, gens {row['gens']}, evals {row['evals']}, "
                      f"solves {row['solves']}, failed {row['failed']}, wall {wall:.1f} s [{row['stop']}]  "
                      f"d = {list(map(int, row['d']))} j = {list(row['j'])} w = {row['w']:g}", flush=True)
    print("\n| target | study | bound E % | variant | E % (per seed) | t to bound/2 s | t to bound s | evaluations | failed |")
    print("|---|---|---|---|---|---|---|---|---|")
    for target, rs in by_target.items():
        for variant in args.variants:
            v = [r for r in rs if r["variant"] == variant]
            if not v:
                continue
            es = " / ".join(f"{r['E']:.2f}" for r in v)
            th = " / ".join(_fmt(r["t_half"], ".1f") for r in v)
            tb = " / ".join(_fmt(r["t_bound"], ".1f") for r in v)
            ev = " / ".join(str(r["evals"]) for r in v)
            fl = " / ".join(str(r["failed"]) for r in v)
            print(f"| {target} | {v[0]['study']} | {v[0]['bound']:g} | {variant} | {es} | {th} | {tb} | {ev} | {fl} |")
    print("\nsummary per variant (over all targets and seeds):")
    for variant in args.variants:
        v = [r for r in rows if r["variant"] == variant]
        if not v:
            continue
        reached = [r for r in v if r["t_half"] is not None]
        penalty = [r["t_half"] if r["t_half"] is not None else 2 * args.budget_s for r in v]
        print(f"  {variant:8s}: median final E {statistics.median(r['E'] for r in v):.3f} %, "
              f"worst E / bound {max(r['E'] / r['bound'] for r in v):.2f}, reached bound/2 in {len(reached)}/{len(v)}, "
              f"median t(bound/2) {statistics.median(penalty):.1f} s (unreached counted as 2x budget), "
              f"all <= bound: {all(r['E'] <= r['bound'] for r in v)}")
    return by_target


def _published_E(spec: str) -> float:
    """E of the paper's own design for ``spec`` in the reduced model (the design file in data/)."""
    from cr_design.io import data_path, load_design
    from cr_design.metrics import shape_error
    from cr_design.models import simulate
    from cr_design.targets import make_target

    entry = next(e for e in _load_published() if e["target"] == spec)
    design = load_design(data_path("designs", f"{entry['design']}.json"))
    shape = simulate(design)
    target = make_target(spec, design.length_mm)
    s, txy = target.representative_points(6 if entry["study"] != "penetration-1" else 9)
    return shape_error(shape.point_at(s), txy, design.length_mm).E_percent


def multi_run(args) -> None:
    from cr_design.optimize import OptimizerConfig, optimize, study_problem

    specs = [e["target"] for e in _load_published() if e["study"] == "penetration-2"]
    separate = {}
    for spec in specs:
        best = None
        for seed in args.seeds:
            r = optimize(study_problem("penetration-2", spec),
                         OptimizerConfig.from_settings(population=args.population, generations=10_000,
                                                       budget_s=args.budget_s, workers=args.workers,
                                                       min_generations=args.min_generations),
                         seed=seed, progress=False)
            best = r if best is None or r.E_percent < best.E_percent else best
        separate[spec] = best.E_percent
        published = _published_E(spec)
        print(f"separate design {spec}: E = {best.E_percent:.3f} % d = {list(map(int, best.design.segments_mm))} "
              f"w = {best.poses[0].w_grid_value:g} (the paper's Table 4 design in this model: E = {published:.3f} %)",
              flush=True)
    for monotone, objective, variant in args.multi_cases:
        best = None
        for seed in args.seeds:
            problem = study_problem("penetration-2", specs, monotone=monotone, objective=objective)
            r = optimize(problem, OptimizerConfig.from_settings(population=args.population, generations=10_000,
                                                                budget_s=args.multi_budget_s, workers=args.workers,
                                                                min_generations=args.min_generations,
                                                                variant=variant),
                         seed=seed, progress=False)
            best = r if best is None or r.z_mm2 < best.z_mm2 else best
        ratios = [p.E_percent / separate[p.target] for p in best.poses]
        print(f"one body ({variant}, objective {objective}, monotone {monotone}): "
              f"d = {list(map(int, best.design.segments_mm))}, evals {best.evaluations}, wall {best.wall_s:.0f} s")
        for p, q in zip(best.poses, ratios):
            print(f"  {p.target:18s} w = {p.w_grid_value:4g} (winding_mm {p.winding_mm:.2f}): E = {p.E_percent:.3f} % "
                  f"vs separate {separate[p.target]:.3f} % -> ratio {q:.2f}")
        print(f"  every pose within 1.5x of the separate designs: {all(q <= 1.5 for q in ratios)}", flush=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--budget-s", type=float, default=45.0, help="wall-time budget per single-target run, s")
    ap.add_argument("--multi-budget-s", type=float, default=90.0, help="wall-time budget per multi-target run, s")
    ap.add_argument("--seeds", type=int, nargs="+", default=[0])
    ap.add_argument("--targets", nargs="*", help="restrict to these target specs")
    ap.add_argument("--variants", nargs="+", default=["w-sweep", "w-gene"])
    ap.add_argument("--population", type=int, default=24)
    ap.add_argument("--min-generations", type=int, default=100)
    ap.add_argument("--workers", type=int, default=None)
    ap.add_argument("--only", choices=("single", "multi"))
    ap.add_argument("--multi-variants", nargs="+", default=["w-sweep", "w-gene"])
    args = ap.parse_args()
    args.multi_cases = [(m, o, v) for v in args.multi_variants for m, o in ((True, "sum"), (False, "sum"), (True, "max"))]
    print(f"cpus {os.cpu_count()}, load average {os.getloadavg()[0]:.2f} (the machine is shared)", flush=True)
    if args.only != "multi":
        single_runs(args)
    if args.only != "single":
        multi_run(args)
    print(f"load average at the end {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
