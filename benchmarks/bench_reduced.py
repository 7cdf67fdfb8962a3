"""Benchmark of the reduced model on the nine published designs (prints a table; no files written).

    python benchmarks/bench_reduced.py [--resolution MM] [--repeats N] [--compare] [--no-refine] [--friction MU]
                                       [--clock cpu|wall] [--json PATH]

Per design at the given resolution (default: the model's default):
- build: first-use construction of the shooting (fast-path) functions, ms;
- cold: a fresh model, no warm start: linear-beam predictor + continuation (median), ms;
- warm: re-solve at w from the converged shape at w - 1 mm (median), ms;
- sweep: ``sweep(design, 0..125 mm step 1)`` from a fresh model (126 solves), ms, and failures
  (count@first failed winding);
- reach: where the sweep found the design's reach (two guide holes meet), mm of winding;
- refine: max centreline distance to the same model at half the spacing, % of L (the model is
  second order, so this is about 3/4 of the discretization error; a quarter of the default
  spacing would need more stations than the model's limit of 401).
With ``--codegen`` the fast path runs compiled to C (first use compiles; the build column then
includes it). With ``--compare``: IPOPT cold and warm (the robust path) and Newton on the uncondensed optimality
conditions (CasADi rootfinder, 2K + 1 unknowns) from the same warm start, ms. Times are taken
around the call, including the Python read-out and the Shape: CPU time of this process
(``--clock cpu``, the default: the shared machine's load does not enter) or wall clock (``--clock wall``).

With ``--friction MU``: the same cold and warm solves of each design with capstan friction mu on
the wind and the release branch (:mod:`cr_design.models.reduced.hysteresis`), next to the frictionless
ones of the same run, and their ratio (target: <= 2). A cold friction solve is the cold frictionless
solve plus Newton on the friction system from it (one exact Jacobian, 6-11 iterations), so the ratio
is 1 + that Newton's time / the cold frictionless time.

Last, under gravity (``--no-gravity`` skips it): the heavy design of the wrong-equilibrium report
(segments 25 30 55 25 20 20 50 mm, R = 13.06 mm, w = 23.46 mm): cold (load and winding
continuation), warm (from w - 1 mm) and IPOPT cold, ms, with the tip of each.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
from dataclasses import replace

import numpy as np

from cr_design.design import Design, Discs, Tendon
from cr_design.io import data_path, load_design
from cr_design.models import ReducedConfig, ReducedModel
from cr_design.models.reduced.problem import Prepared
from record import Record, add_json_option

NAMES = ["table2_circle", "table2_clothoid", "table2_lemniscate", "table3_two_half_circles", "table3_sine",
         "table3_hf", "table4_b0912", "table4_b0606", "table4_b03"]


CLOCK = {"cpu": time.process_time, "wall": time.perf_counter}
_clock = time.process_time


def _timed(fn):
    t = _clock()
    out = fn()
    return out, (_clock() - t) * 1e3


def bench_design(name: str, res: float, repeats: int, compare: bool, refine: bool, codegen: bool = False) -> dict:
    d = load_design(data_path("designs", f"{name}.json"))
    cfg = ReducedConfig(resolution_mm=res, codegen=codegen)
    first = ReducedModel(cfg).solve(d)
    row = {"name": name, "K": len(first.s_mm) - 1, "build": first.info["build_ms"], "ok": first.converged}
    row["cold"] = statistics.median(_timed(lambda: ReducedModel(cfg).solve(d))[1] for _ in range(repeats))
    model = ReducedModel(cfg)
    warm = []
    for _ in range(repeats):
        model.solve(d.with_winding(d.winding_mm - 1.0))
        sh, ms = _timed(lambda: model.solve(d))
        warm.append(ms)
    row["warm"] = statistics.median(warm)
    row["warm_iter"] = sh.iterations
    ws = np.arange(0.0, 126.0)
    sweeps = []
    for _ in range(max(2, repeats // 5)):
        shapes, ms = _timed(lambda: ReducedModel(cfg).sweep(d, ws))
        sweeps.append(ms)
    row["sweep"] = min(sweeps)
    row["sweep_failed"] = sum(not s.converged for s in shapes)
    row["sweep_first_fail"] = next((s.winding_mm for s in shapes if not s.converged), None)
    row["reach"] = next((s.info["reach_winding_mm"] for s in shapes if "reach_winding_mm" in s.info), None)
    if refine:
        fine = ReducedModel(ReducedConfig(resolution_mm=res / 2)).solve(d)
        row["refine_pct"] = 100 * float(np.linalg.norm(first.xy_mm - fine.point_at(first.s_mm), axis=1).max()) / d.length_mm
    if compare:
        ip = ReducedConfig(resolution_mm=res, solver="ipopt")
        ReducedModel(ip).solve(d)  # build
        row["ipopt_cold"] = statistics.median(_timed(lambda: ReducedModel(ip).solve(d))[1] for _ in range(3))
        m = ReducedModel(ip)
        t = []
        for _ in range(3):
            m.solve(d.with_winding(d.winding_mm - 1.0))
            t.append(_timed(lambda: m.solve(d))[1])
        row["ipopt_warm"] = statistics.median(t)
        prob = Prepared(d, cfg)
        prev = ReducedModel(cfg)
        prev.solve(d.with_winding(d.winding_mm - 1.0))
        st = prev.state_of(d)
        z0 = np.concatenate([st.core, [st.lam_main]])
        prob.comp.kkt_newton(z0, prob.p)  # build
        t = []
        for _ in range(3):
            (z, ok, it), ms = _timed(lambda: prob.comp.kkt_newton(z0, prob.p))
            t.append(ms)
        row["kkt_warm"] = statistics.median(t)
        row["kkt_ok"] = ok
        row["kkt_diff"] = float(np.abs(z[:-1] - model.state_of(d).core).max())
    return row


def bench_friction(name: str, res: float, repeats: int, mu: float, direction: str) -> dict:
    """Cold and warm solves (as in :func:`bench_design`) with friction mu on one slip branch, ms,
    each interleaved with the same frictionless solve (``cold0``, ``warm0``), so that both see the
    same load of the machine."""
    free = load_design(data_path("designs", f"{name}.json"))
    d = replace(free, tendon=Tendon(mu))
    cfg = ReducedConfig(resolution_mm=res)
    first = ReducedModel(cfg).solve(d, direction=direction)  # builds the friction functions
    row = {"ok": first.converged}
    cold0, cold = [], []
    for _ in range(repeats):
        cold0.append(_timed(lambda: ReducedModel(cfg).solve(free))[1])
        cold.append(_timed(lambda: ReducedModel(cfg).solve(d, direction=direction))[1])
    row["cold0"], row["cold"] = statistics.median(cold0), statistics.median(cold)
    row["cold_ratio"] = statistics.median(b / a for a, b in zip(cold0, cold))  # of adjacent pairs
    model, model0 = ReducedModel(cfg), ReducedModel(cfg)
    warm0, warm = [], []
    for _ in range(repeats):
        model0.solve(free.with_winding(free.winding_mm - 1.0))
        warm0.append(_timed(lambda: model0.solve(free))[1])
        model.solve(d.with_winding(d.winding_mm - 1.0), direction=direction)
        sh, ms = _timed(lambda: model.solve(d, direction=direction))
        warm.append(ms)
        row["ok"] = row["ok"] and sh.converged
    row["warm0"], row["warm"] = statistics.median(warm0), statistics.median(warm)
    row["warm_ratio"] = statistics.median(b / a for a, b in zip(warm0, warm))
    row["warm_iter"] = sh.iterations
    return row


def print_friction(rows: list[dict], args, rec: Record) -> None:
    """The friction table: cold and warm with friction next to the frictionless ones of ``rows``."""
    print(f"friction mu = {args.friction:g} (cold and warm as above, each interleaved with the frictionless solve of "
          "cold0 / warm0; ratio = median over the adjacent pairs of friction / frictionless)")
    print(f"{'design':26s} {'branch':8s} {'cold0':>7s} {'cold':>7s} {'ratio':>5s} {'warm0':>6s} {'warm':>6s} "
          f"{'ratio':>5s} {'it':>3s} ok")
    ratios = {"cold": [], "warm": []}
    for r in rows:
        for direction in ("wind", "release"):
            f = bench_friction(r["name"], args.resolution, args.repeats, args.friction, direction)
            rc, rw = f["cold_ratio"], f["warm_ratio"]
            ratios["cold"].append(rc)
            ratios["warm"].append(rw)
            print(f"{r['name']:26s} {direction:8s} {f['cold0']:7.2f} {f['cold']:7.2f} {rc:5.2f} {f['warm0']:6.2f} "
                  f"{f['warm']:6.2f} {rw:5.2f} {f['warm_iter']:3d} {f['ok']}", flush=True)
    print(f"friction / frictionless: cold median {statistics.median(ratios['cold']):.2f} "
          f"(worst {max(ratios['cold']):.2f}), warm median {statistics.median(ratios['warm']):.2f} "
          f"(worst {max(ratios['warm']):.2f})")
    for kind in ("cold", "warm"):
        rec.figure(f"friction mu = {args.friction:g} / frictionless, {kind} solve: median", 
                   round(statistics.median(ratios[kind]), 2), "x",
                   f"range {min(ratios[kind]):.2f}-{max(ratios[kind]):.2f} over {len(rows)} designs, both branches")


def bench_gravity(res: float, repeats: int, rec: Record) -> None:
    """Cold, warm and IPOPT solves of the heavy design under gravity (see the module docstring)."""
    d = Design(segments_mm=(25.0, 30.0, 55.0, 25.0, 20.0, 20.0, 50.0), discs=Discs(radius_mm=13.06),
               winding_mm=23.46)
    cfg = ReducedConfig(resolution_mm=res, gravity=True)
    ip = ReducedConfig(resolution_mm=res, gravity=True, solver="ipopt")
    ReducedModel(cfg).solve(d), ReducedModel(ip).solve(d)  # build
    n = max(3, repeats // 3)
    cold = [_timed(lambda: ReducedModel(cfg).solve(d)) for _ in range(n)]
    model = ReducedModel(cfg)
    warm = []
    for _ in range(n):
        model.solve(d.with_winding(d.winding_mm - 1.0))
        warm.append(_timed(lambda: model.solve(d)))
    ipopt = [_timed(lambda: ReducedModel(ip).solve(d)) for _ in range(n)]
    print("gravity, heavy design (R 13.06 mm, w 23.46 mm):")
    for label, runs in (("cold", cold), ("warm", warm), ("ipopt cold", ipopt)):
        sh = runs[-1][0]
        print(f"  {label:10s} {statistics.median(ms for _, ms in runs):7.2f} ms  converged {sh.converged}  "
              f"tip ({sh.tip_mm[0]:.2f}, {sh.tip_mm[1]:.2f}) mm  {sh.iterations} iterations")
        rec.figure(f"gravity, heavy design: {label} solve", round(statistics.median(ms for _, ms in runs), 2), "ms",
                   f"converged {sh.converged}, {sh.iterations} iterations")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--resolution", type=float, default=ReducedConfig().resolution_mm)
    ap.add_argument("--repeats", type=int, default=15)
    ap.add_argument("--compare", action="store_true", help="also time IPOPT and the uncondensed KKT Newton")
    ap.add_argument("--no-refine", dest="refine", action="store_false", help="skip the refinement error")
    ap.add_argument("--designs", nargs="*", default=NAMES)
    ap.add_argument("--codegen", action="store_true", help="the fast path compiled to C (ReducedConfig.codegen)")
    ap.add_argument("--no-gravity", dest="gravity", action="store_false", help="skip the gravity case")
    ap.add_argument("--friction", type=float, metavar="MU", help="also time solves with capstan friction mu")
    ap.add_argument("--clock", choices=tuple(CLOCK), default="cpu",
                    help="cpu (default): CPU time of this process; wall: wall clock (distorted by the machine's load)")
    add_json_option(ap)
    args = ap.parse_args()
    rec = Record("bench_reduced", "Reduced model: solve times on the nine published designs"
                 + (f", and with friction mu = {args.friction:g}" if args.friction is not None else ""))
    global _clock
    _clock = CLOCK[args.clock]
    load0 = os.getloadavg()
    print(f"reduced model, resolution {args.resolution:g} mm, codegen {args.codegen}, {args.clock} time, "
          f"{os.cpu_count()} cores, load average {load0[0]:.2f} {load0[1]:.2f} {load0[2]:.2f}")
    head = (f"{'design':26s} {'K':>4s} {'build':>7s} {'cold':>7s} {'warm':>6s} {'it':>3s} {'sweep':>7s} {'fail':>9s}"
            f" {'reach':>7s}")
    if args.refine:
        head += f" {'refine%L':>9s}"
    if args.compare:
        head += f" {'ip_cold':>8s} {'ip_warm':>8s} {'kkt_warm':>8s}"
    print(head + "   (ms)")
    rows = []
    for name in args.designs:
        r = bench_design(name, args.resolution, args.repeats, args.compare, args.refine, args.codegen)
        rows.append(r)
        fail = f"{r['sweep_failed']}" + (f"@{r['sweep_first_fail']:g}" if r["sweep_failed"] else "")
        line = (f"{name:26s} {r['K']:4d} {r['build']:7.0f} {r['cold']:7.2f} {r['warm']:6.2f} {r['warm_iter']:3d} "
                f"{r['sweep']:7.1f} {fail:>9s} {r['reach'] if r['reach'] is not None else float('nan'):7.2f}")
        if args.refine:
            line += f" {r['refine_pct']:9.4f}"
        if args.compare:
            line += f" {r['ipopt_cold']:8.1f} {r['ipopt_warm']:8.1f} {r['kkt_warm']:8.1f}"
        print(line, flush=True)
    med = {k: statistics.median(r[k] for r in rows) for k in ("cold", "warm", "sweep")}
    print(f"{'median':26s} {'':4s} {'':7s} {med['cold']:7.2f} {med['warm']:6.2f} {'':3s} {med['sweep']:7.1f}")
    print(f"worst: cold {max(r['cold'] for r in rows):.2f} ms, warm {max(r['warm'] for r in rows):.2f} ms, "
          f"sweep {max(r['sweep'] for r in rows):.1f} ms"
          + (f", refinement {max(r['refine_pct'] for r in rows):.4f} % of L" if args.refine else ""))
    unit = f"ms ({args.clock})"
    rec.figure("cold solve, median over the designs", round(med["cold"], 2), unit,
               f"worst {max(r['cold'] for r in rows):.2f} ms; resolution {args.resolution:g} mm, codegen {args.codegen}")
    rec.figure("warm solve (from w - 1 mm), median", round(med["warm"], 2), unit,
               f"worst {max(r['warm'] for r in rows):.2f} ms")
    rec.figure("sweep 0..125 mm (126 solves), median", round(med["sweep"], 1), unit,
               f"worst {max(r['sweep'] for r in rows):.1f} ms")
    if args.refine:
        rec.figure("discretization error (vs half the spacing), worst", round(max(r['refine_pct'] for r in rows), 4),
                   "% of L")
    if args.compare:
        for key, label in (("ipopt_cold", "IPOPT cold"), ("ipopt_warm", "IPOPT warm"), ("kkt_warm", "KKT Newton warm")):
            rec.figure(f"{label}, median", round(statistics.median(r[key] for r in rows), 1), unit)
    if args.friction is not None:
        print_friction(rows, args, rec)
    if args.gravity:
        bench_gravity(args.resolution, args.repeats, rec)
    load1 = os.getloadavg()
    print(f"load average at the end {load1[0]:.2f} {load1[1]:.2f} {load1[2]:.2f}")
    rec.write(args.json)


if __name__ == "__main__":
    main()
