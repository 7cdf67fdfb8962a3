"""Benchmark of the reduced model's several-tendon solve: the condensed Newton path against the full one.

    python benchmarks/bench_several.py [--repeats N] [--old-repeats N] [--resolution MM] [--json PATH]

Designs: N = 6, L = 180 mm, two tendons with one crossing each (one with friction, one with a tendon
ending mid-rod). For each path (``old``: the full Newton on all chain variables,
``several_solve.solve(..., condensed=False)``; ``new``: the condensed Newton path, the default):
- build: constructing the path's CasADi functions for the design's topology (caches cleared), s;
- cold: a solve with nothing remembered, from the straight rod (continuation included), ms;
- warm: a solve remembered at the windings - 0.5 mm per motor, ms (median of the repeats);
each as wall and CPU time of this process, and how far the new path's answer is from the old one (mm).
Times include the Shape. The machine's load average is printed beside them.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

import numpy as np

from cr_design.design import Design, TendonRoute
from cr_design.models.reduced import ReducedConfig, several, several_shooting, several_solve
from record import Record, add_json_option

SEGMENTS = (30.0, 25.0, 35.0, 30.0, 25.0, 35.0)
DESIGNS = {
    "opposed": Design(SEGMENTS, tendons=(TendonRoute(10.0, (2,), None, None, 0), TendonRoute(-10.0, (4,), None, None, 1)),
                      windings_mm=(8.0, 3.0)),
    "same side, mid-rod": Design(SEGMENTS, tendons=(TendonRoute(10.0, (5,), None, None, 0),
                                                    TendonRoute(8.0, (2,), 4, None, 1)), windings_mm=(4.0, 6.0)),
    "friction 0.1": Design(SEGMENTS, tendons=(TendonRoute(10.0, (2,), None, 0.1, 0), TendonRoute(-10.0, (4,), None, 0.1, 1)),
                           windings_mm=(8.0, 3.0)),
}


def _timed(fn):
    w, c = time.perf_counter(), time.process_time()
    out = fn()
    return out, (time.perf_counter() - w) * 1e3, (time.process_time() - c) * 1e3


def _median(runs: list[tuple]) -> tuple[float, float]:
    return statistics.median(r[1] for r in runs), statistics.median(r[2] for r in runs)


def bench(design: Design, cfg: ReducedConfig, new: bool, repeats: int) -> dict:
    """build (s), cold and warm (ms), wall and CPU, and the last Shape of one path on one design."""
    prep = several.SeveralPrepared(design, cfg, "wind")
    several.system.cache_clear()
    several_shooting.build.cache_clear()
    if new:
        _, bw, bc = _timed(lambda: several_shooting.build(several_shooting.condensed_topology(prep)))
    else:
        _, bw, bc = _timed(lambda: several.system(prep.topology))
    solve = lambda d, memory: several_solve.solve(d, cfg, "wind", memory, condensed=new)  # noqa: E731
    cold = [_timed(lambda: solve(design, {})) for _ in range(repeats)]
    before = design.with_windings(tuple(np.array(design.windings_mm) - 0.5))
    warm = []
    for _ in range(repeats):
        memory: dict = {}
        solve(before, memory)
        warm.append(_timed(lambda: solve(design, memory)))
    shape = warm[-1][0]
    return {"build": (bw / 1e3, bc / 1e3), "cold": _median(cold), "warm": _median(warm), "shape": shape,
            "solvers": sorted({r[0].info["solver"] for r in cold + warm}),
            "converged": all(r[0].converged for r in cold + warm)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=20, help="solves per figure of the new path")
    parser.add_argument("--old-repeats", type=int, default=3, help="solves per figure of the old path")
    parser.add_argument("--resolution", type=float, default=ReducedConfig().resolution_mm, help="station spacing, mm")
    add_json_option(parser)
    args = parser.parse_args()
    rec = Record("bench_several", "Several tendons: the condensed Newton path against the full Newton")
    cfg = ReducedConfig(resolution_mm=args.resolution)
    print(f"load average at the start {os.getloadavg()[0]:.2f} (2 cores); wall / CPU")
    print(f"{'design':20s} {'path':4s} {'K':>4s} {'build s':>13s} {'cold ms':>15s} {'warm ms':>15s}  solver")
    for name, d in DESIGNS.items():
        rows = {}
        for new in (False, True):
            r = rows[new] = bench(d, cfg, new, args.repeats if new else args.old_repeats)
            k = len(r["shape"].s_mm) - 1
            print(f"{name:20s} {'new' if new else 'old':4s} {k:4d} {r['build'][0]:6.2f} /{r['build'][1]:6.2f} "
                  f"{r['cold'][0]:7.1f} /{r['cold'][1]:7.1f} {r['warm'][0]:7.1f} /{r['warm'][1]:7.1f}  "
                  f"{','.join(r['solvers'])}{'' if r['converged'] else ' (FAILED)'}")
            for what in ("build", "cold", "warm"):
                unit = "s" if what == "build" else "ms"
                for clock, v in zip(("wall", "CPU"), r[what]):
                    rec.figure(f"{name}, {'new' if new else 'old'} path, {what} ({clock})", v, unit)
        dx = float(np.abs(rows[True]["shape"].xy_mm - rows[False]["shape"].xy_mm).max())
        print(f"{'':20s} new - old centreline {dx:.2e} mm; speed-up warm {rows[False]['warm'][0] / rows[True]['warm'][0]:.0f}x, "
              f"cold {rows[False]['cold'][0] / rows[True]['cold'][0]:.0f}x (wall)")
        rec.figure(f"{name}, new - old centreline", dx, "mm")
    print(f"load average at the end {os.getloadavg()[0]:.2f}")
    rec.write(args.json)


if __name__ == "__main__":
    main()
