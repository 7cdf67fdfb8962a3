"""Robust optimization against the nominal design on robots as built (the robust-design goals), in one run.

The plain circle on a base design (rigid 3 mm discs by default: data/designs/bases/rigid_3mm.json where
it exists, else the published circle's hardware with ``discs.rigid = true``):

* nominal: ``cr-design optimize --target circle --study plain --friction 0.2 --base-design BASE``
  (the reduced model's fitness at mu = 0.2);
* robust, before calibration: ``... --friction-range 0.1:0.3 --tolerance d=0.3,R=0.2,E=0.1
  --robust cvar:0.95 --retune`` (``--samples`` scenarios per candidate);
* robust, after calibration: the same with mu in 0.19-0.21.

Each design is then scored on the same 256 fresh robots as built (another seed than the
optimizer's), each re-wound to its own best winding within +-10 mm (0.5 mm steps), with mu in
0.1-0.3 and in 0.19-0.21: median and P95 of E. Goals: robust P95 <= 0.7x the nominal's and <= 1.0 %
before calibration, the robust run <= 120 s; after calibration P95 <= 0.35 %. Printed with wall
and CPU seconds and the load average (two cores shared by several users). The robust runs take
the robust default of the polish (descents only, `cr_design.optimize.robust.ROBUST_POLISH_PATIENCE`).

``--bound N`` also measures what the design space allows, before and after calibration: N random
segmentations of the plain grid (uniform, seeded), each at its grid-best nominal winding
(`cr_design.optimize.robust_fitness.scenario_E`), scored on the optimizer's 32 scenarios; the
best 150 by P95 re-scored on 64 validation robots (another seed), steepest descents on that P95
(one d-grid step between two segments) from the best 10; the local optima and the 10 best seen
scored on the same 256 fresh robots as the runs: the best of them is the bound (optimistic: it is
searched on P95 itself, on more robots than the optimizer's).

    python benchmarks/bench_robust.py                       # rigid discs (the issue's setting)
    python benchmarks/bench_robust.py --thin                # thin discs (the batched solver today)
    python benchmarks/bench_robust.py --bound 3000          # and the design space's bound
    python benchmarks/bench_robust.py --bound 3000 --json benchmarks/results/bench_robust.json
"""

from __future__ import annotations

import argparse
import os
import time
from dataclasses import replace

from record import ROOT, Record, add_json_option


def _base(args):
    from cr_design.io import load_design

    if args.base_design:
        return load_design(args.base_design), args.base_design
    if args.thin:
        return load_design(ROOT / "data" / "designs" / "table2_circle.json"), "table2_circle.json (thin discs)"
    rigid = ROOT / "data" / "designs" / "bases" / "rigid_3mm.json"
    if rigid.exists():
        return load_design(rigid), "data/designs/bases/rigid_3mm.json"
    d = load_design(ROOT / "data" / "designs" / "table2_circle.json")
    return replace(d, discs=replace(d.discs, rigid=True)), "table2_circle.json with rigid 3 mm discs"


def main() -> None:
    from cr_design.optimize import OptimizerConfig, optimize, study_problem
    from cr_design.optimize.robust import RobustConfig, robust_settings
    from cr_design.optimize.robust_fitness import RobustFitness, score_design
    from cr_design.robustness import FrictionRange, Tolerances, Uncertainty

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--base-design", metavar="FILE", help="base design (default: rigid 3 mm discs, see above)")
    ap.add_argument("--thin", action="store_true", help="thin discs (the published circle's hardware)")
    ap.add_argument("--samples", type=int, default=32, help="scenarios per candidate of the robust runs")
    ap.add_argument("--generations", type=int, default=100, help="GA generations of every run")
    ap.add_argument("--population", type=int, default=24, help="GA population of every run")
    ap.add_argument("--budget-s", type=float, default=None, help="wall-time budget of each run, s")
    ap.add_argument("--workers", type=int, default=None, help="processes (default: all CPUs)")
    ap.add_argument("--seed", type=int, default=0, help="the GA's seed")
    ap.add_argument("--fresh", type=int, default=256, help="fresh robots of the comparison")
    ap.add_argument("--bound", type=int, default=0, metavar="N",
                    help="also search N random designs and descents for the best P95 the design space allows")
    add_json_option(ap)
    args = ap.parse_args()
    rec = Record("bench_robust", "Robust optimization: the circle on robots as built")
    base, base_name = _base(args)
    tol = Tolerances(segment_mm=0.3, radius_mm=0.2, modulus_fraction=0.1)
    before = Uncertainty(FrictionRange(0.1, 0.3), tol)
    after = Uncertainty(FrictionRange(0.19, 0.21), tol)
    hardware = {"rod": base.rod, "disc_template": base.discs, "tendon": base.tendon, "radius_mm": base.discs.radius_mm}
    problem = study_problem("plain", "circle", friction_coefficient=0.2, **hardware)
    settings = {"generations": args.generations, "population": args.population, "budget_s": args.budget_s,
                "workers": args.workers}
    settings = {k: v for k, v in settings.items() if v is not None or k == "workers"}
    config = OptimizerConfig.from_settings(**settings)
    robust_config = OptimizerConfig.from_settings(**robust_settings(settings))
    print(f"base: {base_name}; load average {os.getloadavg()[0]:.2f}")

    def run(name, fitness):
        t0, c0 = time.perf_counter(), _cpu()
        result = optimize(problem, config if fitness is None else robust_config, args.seed, fitness=fitness,
                          progress=False)
        wall, cpu = time.perf_counter() - t0, _cpu() - c0
        d = result.design
        print(f"{name}: d = {', '.join(f'{v:g}' for v in d.segments_mm)} mm, w = {d.winding_mm:.4g} mm, nominal E = "
              f"{result.E_percent:.3f} %, {wall:.1f} s wall, {cpu:.1f} CPU s, load {os.getloadavg()[0]:.2f}")
        return result, wall, cpu

    fresh_seed = RobustConfig(before).rescore_seed
    rows = {}
    runs = [("nominal (mu = 0.2)", None, None),
            ("robust before calibration (mu 0.1-0.3)", before, before),
            ("robust after calibration (mu 0.19-0.21)", after, after)]
    for name, unc, _ in runs:
        fit = None if unc is None else RobustFitness(RobustConfig(unc, "cvar:0.95", args.samples, 10.0,
                                                                  fresh_samples=0))
        result, wall, cpu = run(name, fit)
        scores = {}
        for label, u in (("mu 0.1-0.3", before), ("mu 0.19-0.21", after)):
            s = score_design(result.design, problem, RobustConfig(u, "cvar:0.95", 2, 10.0), args.fresh, fresh_seed)
            scores[label] = s.statistics
            print(f"  {args.fresh} fresh robots, {label}, re-wound: median {s.statistics['median']:.3f} %, "
                  f"P95 {s.statistics['p95']:.3f} % ({s.statistics['converged']} converged)")
        rows[name] = (result, wall, cpu, scores)
        note = (f"d = {', '.join(f'{v:g}' for v in result.design.segments_mm)} mm, w = {result.design.winding_mm:.4g} mm; "
                f"{wall:.1f} s wall, {cpu:.1f} CPU s, load {os.getloadavg()[0]:.2f} at its end")
        rec.figure(f"{name}: nominal E", result.E_percent, "%", note)
        for label, st in scores.items():
            rec.figure(f"{name}: {label}, re-wound: P95 (median)", st["p95"], "%",
                       f"median {st['median']:.3f} %, {st['converged']} of {st['robots']} converged")
    nom = rows[runs[0][0]][3]
    rob_b, wall_b = rows[runs[1][0]][3], rows[runs[1][0]][1]
    rob_a = rows[runs[2][0]][3]
    ratio = rob_b["mu 0.1-0.3"]["p95"] / nom["mu 0.1-0.3"]["p95"]
    cpu_b = rows[runs[1][0]][2]
    goals = [("robust before calibration: P95 / nominal's P95 (goal <= 0.7)", ratio, ""),
             ("robust before calibration: P95 (goal <= 1.0 %)", rob_b["mu 0.1-0.3"]["p95"], "%"),
             ("robust before calibration: run wall time (goal <= 120 s)", wall_b, "s"),
             ("robust before calibration: run CPU time (goal <= 120 s)", cpu_b, "s"),
             ("robust after calibration: P95 (goal <= 0.35 %)", rob_a["mu 0.19-0.21"]["p95"], "%"),
             ("nominal after calibration: P95 (issue: 0.45 %)", nom["mu 0.19-0.21"]["p95"], "%")]
    for label, value, unit in goals:
        print(f"{label}: {value:.3f} {unit}")
        rec.figure(label, value, unit, f"base {base_name}; {args.samples} scenarios per candidate, "
                                       f"{args.population} x {args.generations}")
    if args.bound:
        for label, unc, key in (("before calibration (mu 0.1-0.3)", before, "mu 0.1-0.3"),
                                ("after calibration (mu 0.19-0.21)", after, "mu 0.19-0.21")):
            t0, c0 = time.perf_counter(), _cpu()
            best, seg, w, seen = bound(problem, unc, args.bound, args.samples, args.fresh, fresh_seed)
            ratio = best / nom[key]["p95"]
            print(f"design-space bound, {label}: best P95 {best:.4f} % ({ratio:.2f}x the nominal's) at d = {seg} mm, "
                  f"w = {w:.4g} mm; {seen} designs, {time.perf_counter() - t0:.0f} s wall, {_cpu() - c0:.0f} CPU s")
            rec.figure(f"design-space bound, {label}: best P95 on the {args.fresh} fresh robots", best, "%",
                       f"{ratio:.2f}x the nominal's; d = {seg} mm, w = {w:.4g} mm; {args.bound} random designs + "
                       f"descents, {seen} designs scored")
    rec.write(args.json)


def bound(problem, unc, n_random, samples, fresh, fresh_seed, validation=64, keep=150, starts=10, seed=7):
    """The best P95 (on ``fresh`` robots of ``fresh_seed``) found by the search of the module
    docstring (``--bound``): (P95 %, d mm as text, w mm, designs scored on the validation robots)."""
    import numpy as np

    from cr_design.optimize.robust import RobustConfig
    from cr_design.optimize.robust_fitness import scenario_E

    def cfg(n, s):
        return RobustConfig(unc, "cvar:0.95", n, 10.0, seed=s, fresh_samples=0)

    def p95(e):
        return np.quantile(np.where(np.isfinite(e), e, 200.0), 0.95, axis=1)

    n, k_max, k_sum = problem.n_segments, problem.d_grid.size - 1, problem.d_index_sum
    rng, ks = np.random.default_rng(seed), []
    while len(ks) < n_random:  # uniform over the compositions of k_sum into n parts <= k_max
        bars = np.sort(rng.choice(k_sum + n - 1, n - 1, replace=False))
        k = np.diff(np.concatenate([[-1], bars, [k_sum + n - 1]])) - 1
        if k.max() <= k_max:
            ks.append(tuple(int(v) for v in k))
    first = np.concatenate([p95(scenario_E(problem, cfg(samples, 0), [list(k) for k in ks[i:i + 500]])[1])
                            for i in range(0, len(ks), 500)])
    memo: dict = {}

    def score(cands):
        todo = [k for k in dict.fromkeys(cands) if k not in memo]
        if todo:
            memo.update(zip(todo, p95(scenario_E(problem, cfg(validation, 2), [list(k) for k in todo])[1])))
        return [memo[k] for k in cands]

    cands = [ks[i] for i in np.argsort(first)[:keep]]
    score(cands)
    ends = []
    for k in sorted(cands, key=memo.get)[:starts]:
        while True:
            nbrs = [tuple(v - (i == a) + (i == b) for i, v in enumerate(k))
                    for a in range(n) for b in range(n) if a != b and k[a] > 0 and k[b] < k_max]
            vals = score(nbrs)
            if min(vals) >= memo[k]:
                break
            k = nbrs[int(np.argmin(vals))]
        ends.append(k)
    final = list(dict.fromkeys(ends + sorted(memo, key=memo.get)[:starts]))
    designs, e = scenario_E(problem, cfg(fresh, fresh_seed), [list(k) for k in final])
    p = p95(e)
    i = int(np.argmin(p))
    return float(p[i]), ", ".join(f"{v:g}" for v in designs[i].segments_mm), designs[i].winding_mm, len(memo)


def _cpu() -> float:
    import resource

    own, kids = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


if __name__ == "__main__":
    main()
