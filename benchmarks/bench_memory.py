"""Memory of one process that solves many random designs on the single-design model (``ReducedModel``).

    python benchmarks/bench_memory.py                 # 1,000 designs, seed 0
    python benchmarks/bench_memory.py --designs 200 --json benchmarks/results/bench_memory.json

Random designs of every kind the reduced model takes: 1..8 segments of 10..40 mm, 0..2 crossings,
R = 5..15 mm, capstan friction (mu = 0.1..0.3) in half of them, rigid 3 mm discs in half, gravity
in half, the winding 0.1..0.4 l0 either way (the antagonist taut where w < 0), each solved on the
slip branch of a random direction by one model (a new topology, most of the time, for each
design). Prints the resident memory (now and at its peak) every 50 designs and at the end, the
topologies the process keeps built (`cr_design.models.reduced.compiled`) and what they hold.
The goal: the peak under 1.5 GB (it passed 4.7 GB after about 140 designs when the cache was
bounded by count alone).
"""

from __future__ import annotations

import argparse
import os
import resource
import time
from dataclasses import replace

import numpy as np

from record import Record, add_json_option


def _peak_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def random_design(rng: np.random.Generator):
    """(design at its winding, gravity, direction) of one random case."""
    from cr_design.design import Design, Discs, Tendon

    n = int(rng.integers(1, 9))
    crossings = sorted(int(j) for j in rng.choice(np.arange(1, n + 1), size=min(n, int(rng.integers(0, 3))),
                                                   replace=False))
    rigid = bool(rng.random() < 0.5)
    mu = float(rng.uniform(0.1, 0.3)) if rng.random() < 0.5 else 0.0
    d = Design(segments_mm=tuple(float(v) for v in rng.integers(2, 9, size=n) * 5.0), crossings=tuple(crossings),
               discs=Discs(radius_mm=float(rng.uniform(5.0, 15.0)), rigid=rigid), tendon=Tendon(friction_coefficient=mu))
    w = float(rng.uniform(0.1, 0.4) * rng.choice([-1.0, 1.0])) * d.tendon_length_mm
    return d.with_winding(w), bool(rng.random() < 0.5), str(rng.choice(["wind", "release"]))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--designs", type=int, default=1000, help="random designs (default 1000)")
    ap.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    add_json_option(ap)
    args = ap.parse_args()
    from cr_design.models import ReducedConfig, ReducedModel
    from cr_design.models.reduced import compiled

    rec = Record("bench_memory", "Memory of one process solving random designs (ReducedModel)")
    rng = np.random.default_rng(args.seed)
    models = {g: ReducedModel(ReducedConfig(gravity=g)) for g in (False, True)}
    t0 = time.perf_counter()
    ok = 0
    for i in range(1, args.designs + 1):
        design, gravity, direction = random_design(rng)
        ok += models[gravity].solve(design, direction=direction).converged
        if i % 50 == 0 or i == args.designs:
            print(f"  {i} designs, {time.perf_counter() - t0:.0f} s: resident {compiled.resident_bytes() / 2**20:.0f} MB,"
                  f" peak {_peak_mb():.0f} MB; {compiled.kept()} topologies kept, holding"
                  f" {compiled.held_bytes() / 2**20:.0f} MB", flush=True)
    peak = _peak_mb()
    load = f"load {os.getloadavg()[0]:.2f}"
    print(f"bench_memory: {args.designs} random designs (seed {args.seed}), {ok} converged, "
          f"{time.perf_counter() - t0:.0f} s; peak resident {peak:.0f} MB ({load})")
    rec.figure(f"peak resident memory, {args.designs} random designs", peak, "MB",
               f"friction, rigid discs, gravity, both directions mixed; seed {args.seed}; {ok} converged; {load}")
    rec.figure("designs per second", args.designs / (time.perf_counter() - t0), "1/s")
    rec.write(args.json)


if __name__ == "__main__":
    main()
