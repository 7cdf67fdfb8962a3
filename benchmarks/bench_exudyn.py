"""Benchmark the Exudyn model: one verification per published design, warm-started from the
reduced shape; print the figures.

For each of the nine published designs (and gravity off/on): the reduced model's solve (at its
default stations, and at 2.5 mm for comparison), then the Exudyn solve warm-started from the
default reduced shape, ``--repeat`` times (median). Printed per design: the Exudyn static solve
(Newton with load steps; the target is <= 100 ms), building the multibody system, the whole
``solve`` call, Newton iterations, load steps, the largest centreline distance to the reduced
shape (default stations and 2.5 mm) in % of L, and the tension difference. Then the straight
start (``start="straight"``: load steps from the straight rod, nothing taken from the reduced
model): its Exudyn time, the CPU time of the whole call (``time.process_time``, fair under load),
its load steps and its largest centreline distance to the reduced shape (target <= 0.1 % of L),
next to the warm start's CPU time.

    python benchmarks/bench_exudyn.py                 # all nine, gravity off and on, 5 repeats
    python benchmarks/bench_exudyn.py --designs table2_circle table4_b03 --repeat 11 --no-gravity
    python benchmarks/bench_exudyn.py --repeat 1      # one solve each: the 18 straight starts, quickly
    python benchmarks/bench_exudyn.py --friction 0.1 0.3 --repeat 3   # friction table only (no gravity)
    python benchmarks/bench_exudyn.py --friction 0 0.1 0.3 --rigid --repeat 1   # the same with rigid discs

``--friction MU ...``: for each design, each MU and both directions, the reduced model's friction
shape (1.25 mm stations), then the Exudyn solve warm-started from it (its own friction, median of
``--repeat``) next to the frictionless Exudyn solve of the same design: the Exudyn time, the time
of the friction fixed point, its iterations and static solves, the ratio to frictionless, and the
largest centreline distance (% of L) and piece-tension difference (%) to the reduced model.
"""

from __future__ import annotations

import argparse
import statistics
import time

from record import Record, add_json_option

NAMES = ["table2_circle", "table2_clothoid", "table2_lemniscate", "table3_two_half_circles", "table3_sine",
         "table3_hf", "table4_b0912", "table4_b0606", "table4_b03"]


def run(names: list[str], gravity: bool, repeat: int, cold: bool) -> list[dict]:
    from cr_design.io import data_path, load_design
    from cr_design.models import get_model
    from cr_design.models.exudyn.model import ExudynModel
    from cr_design.verify import compare_shapes

    rows = []
    for name in names:
        d = load_design(data_path("designs", f"{name}.json"))
        reduced_model = get_model("reduced", gravity=gravity)
        reduced_model.solve(d)  # build the NLP of this topology once
        t0 = time.perf_counter()
        reduced = reduced_model.solve(d)
        reduced_ms = 1e3 * (time.perf_counter() - t0)
        coarse = get_model("reduced", gravity=gravity, resolution_mm=2.5).solve(d)
        model = ExudynModel(gravity=gravity)
        cpu0 = time.process_time()
        shapes = [model.solve(d, initial=reduced) for _ in range(repeat)]
        warm_cpu = (time.process_time() - cpu0) / repeat
        e = shapes[-1]
        row = dict(design=name, gravity=gravity, converged=all(s.converged for s in shapes), message=e.message,
                   reduced_ms=reduced_ms,
                   exudyn_ms=statistics.median(s.info["exudyn_ms"] for s in shapes),
                   build_ms=statistics.median(s.info["build_ms"] for s in shapes),
                   call_ms=statistics.median(s.solve_ms for s in shapes),
                   iterations=e.iterations, steps=e.info["load_steps"], elements=e.info["elements"],
                   d_default=compare_shapes(reduced, e).max_distance_percent,
                   d25=compare_shapes(coarse, e).max_distance_percent,
                   dT=e.tension_N - reduced.tension_N, T=e.tension_N, warm_cpu=warm_cpu)
        if cold:
            cpu0 = time.process_time()
            c = ExudynModel(gravity=gravity, start="straight").solve(d)
            row.update(cold_ms=c.info["exudyn_ms"], cold_steps=c.info["load_steps"], cold_ok=c.converged,
                       cold_cpu=time.process_time() - cpu0, cold_d=compare_shapes(reduced, c).max_distance_percent,
                       cold_message=c.message)
        rows.append(row)
    return rows


def run_friction(names: list[str], mus: list[float], repeat: int, rigid: bool = False,
                 rec: Record | None = None) -> None:
    """Print the friction table of the module docstring (``rigid``: with 3 mm rigid discs in both models)."""
    from dataclasses import replace

    from cr_design.design import Tendon
    from cr_design.io import data_path, load_design
    from cr_design.models.exudyn.model import ExudynModel
    from cr_design.verify import compare_shapes

    model = ExudynModel(reduced_resolution_mm=1.25)
    head = (f"{'design':24s} {'mu':>4s} {'direction':9s} {'ok':>3s} {'exudyn ms':>9s} {'friction ms':>11s} "
            f"{'outer':>5s} {'solves':>6s} {'free ms':>7s} {'ratio':>5s} {'d %L':>7s} {'dT_piece %':>10s}")
    print(head)
    print("-" * len(head))
    rows = []
    for name in names:
        d = load_design(data_path("designs", f"{name}.json"))
        if rigid:
            d = replace(d, discs=replace(d.discs, rigid=True))
        free_ref = model.reduced_shape(d)
        free = statistics.median(model.solve(d, initial=free_ref).info["exudyn_ms"] for _ in range(repeat))
        for mu in mus:
            dm = replace(d, tendon=Tendon(friction_coefficient=mu))
            for direction in ("wind", "release"):
                ref = model.reduced_shape(dm, direction)
                shapes = [model.solve(dm, initial=ref, direction=direction) for _ in range(repeat)]
                e = shapes[-1]
                c = compare_shapes(ref, e)
                row = dict(ok=all(s.converged for s in shapes), ms=statistics.median(s.info["exudyn_ms"] for s in shapes),
                           fr=statistics.median(s.info.get("friction_ms", 0.0) for s in shapes), d=c.max_distance_percent,
                           dT=c.piece_tension_difference_percent, friction=ref.segment_tensions_N is not None)
                rows.append(row)
                print(f"{name:24s} {mu:4.2f} {direction:9s} {'yes' if row['ok'] else 'NO':>3s} {row['ms']:9.1f} "
                      f"{row['fr']:11.1f} {e.info.get('friction_outer', 0):5d} {e.info.get('friction_solves', 0):6d} "
                      f"{free:7.1f} {row['ms'] / free:5.1f} {row['d']:7.4f} {row['dT']:10.4f}"
                      + ("" if row["friction"] else "  (reduced model without friction)")
                      + ("" if e.converged else f"  {e.message}"))
    print()
    print(f"converged {sum(r['ok'] for r in rows)}/{len(rows)}; Exudyn friction solve median "
          f"{statistics.median(r['ms'] for r in rows):.1f} ms, worst {max(r['ms'] for r in rows):.1f} ms; largest "
          f"distance to the reduced friction shape {max(r['d'] for r in rows):.4f} % of L (target 0.1 %), largest "
          f"piece-tension difference {max(r['dT'] for r in rows):.3f} %")
    if rec is not None:
        what = f"mu {', '.join(f'{m:g}' for m in mus)}, both directions, {len(names)} designs" + (", rigid discs" if rigid else "")
        rec.figure("Exudyn friction solves converged", f"{sum(r['ok'] for r in rows)}/{len(rows)}", "", what)
        rec.figure("Exudyn friction solve, median", round(statistics.median(r['ms'] for r in rows), 1), "ms wall",
                   f"worst {max(r['ms'] for r in rows):.1f} ms")
        rec.figure("largest centreline distance, Exudyn vs reduced, with friction", round(max(r['d'] for r in rows), 4),
                   "% of L", what)
        rec.figure("largest piece-tension difference, Exudyn vs reduced", round(max(r['dT'] for r in rows), 3), "%", what)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--designs", nargs="+", default=NAMES, choices=NAMES, metavar="NAME")
    ap.add_argument("--repeat", type=int, default=5, help="Exudyn solves per design (median), default 5")
    ap.add_argument("--no-gravity", action="store_true", help="only gravity off")
    ap.add_argument("--no-cold", action="store_true", help="skip the straight starts")
    ap.add_argument("--friction", nargs="+", type=float, metavar="MU",
                    help="only the friction table at these friction coefficients (both directions)")
    ap.add_argument("--rigid", action="store_true", help="the friction table with rigid discs (3 mm) in both models")
    add_json_option(ap)
    args = ap.parse_args()
    rec = Record("bench_exudyn", "Exudyn model: solve times and agreement with the reduced model")
    import exudyn

    if args.friction:
        print(f"Exudyn {exudyn.__version__}; element length 5 mm; friction: warm start from the reduced friction "
              f"shape (1.25 mm stations); median of {args.repeat} solves" + ("; rigid discs" if args.rigid else ""))
        run_friction(args.designs, args.friction, args.repeat, args.rigid, rec)
        rec.write(args.json)
        return

    from cr_design.models import ReducedConfig

    res = ReducedConfig().resolution_mm
    print(f"Exudyn {exudyn.__version__}; element length 5 mm; warm start from the reduced shape ({res:g} mm "
          f"stations, its default); median of {args.repeat} solves")
    head = (f"{'design':24s} {'g':>1s} {'ok':>3s} {'exudyn ms':>9s} {'build ms':>8s} {'call ms':>7s} {'it':>3s} "
            f"{'steps':>5s} {'E':>3s} {'d(dflt) %L':>10s} {'d(2.5) %L':>9s} {'dT N':>9s} {'T N':>7s} {'reduced ms':>10s}"
            f" {'warm cpu s':>10s} | {'straight: ms':>12s} {'cpu s':>6s} {'steps':>5s} {'d %L':>7s}")
    print(head)
    print("-" * len(head))
    all_rows = []
    for gravity in ([False] if args.no_gravity else [False, True]):
        rows = run(args.designs, gravity, args.repeat, not args.no_cold)
        all_rows += rows
        for r in rows:
            cold = (f" {r['warm_cpu']:10.3f} | {r['cold_ms']:12.1f} {r['cold_cpu']:6.2f} {r['cold_steps']:5d} "
                    f"{r['cold_d']:7.4f}" + ("" if r["cold_ok"] else f" (failed: {r['cold_message']})")
                    ) if "cold_ms" in r else ""
            print(f"{r['design']:24s} {int(r['gravity']):1d} {'yes' if r['converged'] else 'NO':>3s} {r['exudyn_ms']:9.1f} "
                  f"{r['build_ms']:8.1f} {r['call_ms']:7.1f} {r['iterations']:3d} {r['steps']:5d} {r['elements']:3d} "
                  f"{r['d_default']:10.4f} {r['d25']:9.4f} {r['dT']:+9.5f} {r['T']:7.4f} {r['reduced_ms']:10.2f}{cold}")
            if not r["converged"]:
                print(f"    {r['message']}")
    ok = [r for r in all_rows if r["converged"]]
    worst = max(r["exudyn_ms"] for r in all_rows)
    print()
    print(f"converged {len(ok)}/{len(all_rows)}; Exudyn solve median over designs "
          f"{statistics.median(r['exudyn_ms'] for r in all_rows):.1f} ms, worst {worst:.1f} ms "
          f"(target <= 100 ms: {'met' if worst <= 100 else 'NOT met'}); whole solve call worst "
          f"{max(r['call_ms'] for r in all_rows):.1f} ms")
    print(f"largest distance to the reduced shape: {max(r['d_default'] for r in all_rows):.4f} % of L at its default "
          f"{res:g} mm stations, {max(r['d25'] for r in all_rows):.4f} % of L at 2.5 mm (agreement target 0.1 %)")
    cold = [r for r in all_rows if "cold_ms" in r]
    if cold:
        worst = max(r["cold_d"] for r in cold)
        print(f"straight starts: converged {sum(r['cold_ok'] for r in cold)}/{len(cold)}, largest distance to the "
              f"reduced shape {worst:.4f} % of L (target <= 0.1 %: {'met' if worst <= 0.1 else 'NOT met'}); CPU per "
              f"solve call median {statistics.median(r['cold_cpu'] for r in cold):.2f} s, worst "
              f"{max(r['cold_cpu'] for r in cold):.2f} s (warm start median "
              f"{statistics.median(r['warm_cpu'] for r in cold):.3f} s)")
    what = f"{len(args.designs)} published designs, gravity {'off' if args.no_gravity else 'off and on'}"
    rec.figure("Exudyn solves converged (warm start)", f"{len(ok)}/{len(all_rows)}", "", what)
    rec.figure("Exudyn static solve warm-started from the reduced shape, median",
               round(statistics.median(r['exudyn_ms'] for r in all_rows), 1), "ms wall",
               f"worst {max(r['exudyn_ms'] for r in all_rows):.1f} ms; whole solve call worst "
               f"{max(r['call_ms'] for r in all_rows):.1f} ms")
    rec.figure("largest centreline distance, Exudyn vs reduced (default stations)",
               round(max(r['d_default'] for r in all_rows), 4), "% of L", what)
    if cold:
        rec.figure("straight start: largest centreline distance to the reduced shape", round(max(r['cold_d'] for r in cold), 4),
                   "% of L", f"converged {sum(r['cold_ok'] for r in cold)}/{len(cold)}")
        rec.figure("straight start: CPU per solve call, median", round(statistics.median(r['cold_cpu'] for r in cold), 2),
                   "CPU s", f"range {min(r['cold_cpu'] for r in cold):.2f}-{max(r['cold_cpu'] for r in cold):.2f} s; "
                   f"warm start median {statistics.median(r['warm_cpu'] for r in cold):.3f} s")
    rec.write(args.json)


if __name__ == "__main__":
    main()
