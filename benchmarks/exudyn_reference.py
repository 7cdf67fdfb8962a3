"""The Exudyn model from the straight rod against an independent reference equilibrium.

    python benchmarks/exudyn_reference.py [--random K] [--seed S] [--json PATH]

For the nine published designs and K random ones (default 6, seed 0: 3-8 segments of 15-45 mm,
0-2 crossings, R 8-12 mm, w 5-25 % of l0), runs ``cr-design simulate DESIGN --model exudyn
--start straight --json`` (in this process, through the command line's own entry point) and
solves the continuous elastica of :mod:`cr_design.models.reference.elastica` (scipy solve_ivp + root; no
Hencky chain, no Exudyn) cold, by continuation in w from the straight rod. Prints per design the
crossings, the winding, the largest centreline distance at equal arc length in % of L (target <=
0.15 %), the tension difference and both CPU times (``time.process_time``); then the worst
distance. Neither side uses the reduced model. Exit code 1 if a design misses the target.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import tempfile
import time
from pathlib import Path

import numpy as np
from record import Record, add_json_option

NAMES = ["table2_circle", "table2_clothoid", "table2_lemniscate", "table3_two_half_circles", "table3_sine",
         "table3_hf", "table4_b0912", "table4_b0606", "table4_b03"]
TARGET_PERCENT = 0.15


def random_designs(k: int, seed: int) -> list:
    """``k`` random designs with the main tendon wound (w > 0), 0-2 crossings."""
    from cr_design.design import Design, Discs

    rng = np.random.default_rng(seed)
    out = []
    for _ in range(k):
        n = int(rng.integers(3, 9))
        segs = tuple(float(v) for v in rng.integers(3, 10, size=n) * 5.0)
        crossings = tuple(sorted(int(j) for j in rng.choice(np.arange(1, n + 1), size=int(rng.integers(0, 3)),
                                                            replace=False)))
        base = Design(segments_mm=segs, crossings=crossings, discs=Discs(radius_mm=float(rng.uniform(8.0, 12.0))))
        out.append(base.with_winding(float(rng.uniform(0.05, 0.25)) * base.tendon_length_mm))
    return out


def compare(name: str, path: Path, design) -> dict:
    """The straight-start Exudyn shape of the file at ``path`` against the elastica."""
    from cr_design.cli import main
    from cr_design.models.reference import elastica

    out = path.with_suffix(".shape.json")
    t0 = time.process_time()
    with contextlib.redirect_stdout(io.StringIO()):  # simulate's summary
        code = main(["simulate", str(path), "--model", "exudyn", "--start", "straight", "--json", str(out)])
    exudyn_cpu = time.process_time() - t0
    doc = json.loads(out.read_text())
    s, xy = np.asarray(doc["s_mm"]), np.column_stack([doc["x_mm"], doc["y_mm"]])
    t0 = time.process_time()
    ref = elastica.solve(design, s_eval_mm=s)
    ref_cpu = time.process_time() - t0
    dist = float(np.hypot(*(ref.xy_mm - xy).T).max()) if ref.converged and len(ref.s_mm) == len(s) else np.inf
    return dict(name=name, crossings=design.crossings, w=design.winding_mm, ok=code == 0 and bool(doc["converged"]),
                ref_ok=ref.converged, message=doc["message"] if code else ref.message,
                pct=100.0 * dist / design.length_mm, dT=float(doc["tension_N"]) - float(ref.piece_tensions_N[0]),
                exudyn_cpu=exudyn_cpu, ref_cpu=ref_cpu, start=doc["info"].get("start"))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--random", type=int, default=6, metavar="K", help="random designs (default 6)")
    ap.add_argument("--seed", type=int, default=0, help="their seed (default 0)")
    add_json_option(ap)
    args = ap.parse_args()
    rec = Record("exudyn_reference", "Exudyn from the straight rod vs the continuous elastica")
    from cr_design.io import data_path, load_design, save_design

    cases = [(n, load_design(data_path("designs", f"{n}.json"))) for n in NAMES]
    cases += [(f"random{i}", d) for i, d in enumerate(random_designs(args.random, args.seed))]
    tmp = Path(tempfile.mkdtemp(prefix="cr_ref_"))
    head = (f"{'design':24s} {'j':8s} {'w mm':>7s} {'ok':>3s} {'d %L':>8s} {'dT N':>9s} {'exudyn cpu s':>12s} "
            f"{'elastica cpu s':>14s}")
    print(f"Exudyn --start straight (simulate's entry point) vs the continuous elastica, target <= "
          f"{TARGET_PERCENT} % of L")
    print(head)
    print("-" * len(head))
    rows = []
    for name, d in cases:
        path = tmp / f"{name}.json"
        save_design(path, d)
        r = compare(name, path, d)
        rows.append(r)
        print(f"{name:24s} {str(list(r['crossings'])):8s} {r['w']:7.2f} {'yes' if r['ok'] and r['ref_ok'] else 'NO':>3s} "
              f"{r['pct']:8.5f} {r['dT']:+9.5f} {r['exudyn_cpu']:12.2f} {r['ref_cpu']:14.2f}"
              + ("" if r["ok"] and r["ref_ok"] else f"  {r['message']}"), flush=True)
    worst = max(r["pct"] for r in rows)
    met = sum(r["ok"] and r["ref_ok"] and r["pct"] <= TARGET_PERCENT for r in rows)
    print()
    print(f"{met}/{len(rows)} designs within {TARGET_PERCENT} % of L; largest distance {worst:.5f} % of L; "
          f"crossings 0/1/2: {sum(len(r['crossings']) == 0 for r in rows)}/{sum(len(r['crossings']) == 1 for r in rows)}"
          f"/{sum(len(r['crossings']) == 2 for r in rows)}")
    rec.figure(f"designs within {TARGET_PERCENT} % of L", f"{met}/{len(rows)}", "",
               f"{len(NAMES)} published and {args.random} random designs (seed {args.seed}), 0-2 crossings")
    rec.figure("largest centreline distance, Exudyn --start straight vs elastica", round(worst, 5), "% of L")
    rec.figure("Exudyn CPU per design, median", round(float(np.median([r['exudyn_cpu'] for r in rows])), 2), "CPU s")
    rec.figure("elastica CPU per design, median", round(float(np.median([r['ref_cpu'] for r in rows])), 2), "CPU s")
    rec.write(args.json)
    return 0 if met == len(rows) else 1


if __name__ == "__main__":
    raise SystemExit(main())
