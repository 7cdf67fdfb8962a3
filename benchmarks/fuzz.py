"""Fuzz the reduced model: solve N random designs and count the outcomes.

    python benchmarks/fuzz.py N SEED [--workers K] [--resolution MM] [--single]

Random designs as a new user might write them: N = 1..10 segments of 5..60 mm, R = 3..20 mm,
0..3 crossings, a random winding up to 0.7 l0 either way, gravity in 20 % of them; 5 % carry a
deliberate mistake (a segment under 1 mm, 60 segments, a winding beyond l0, R inside the rod, a
NaN) and must be refused as input. Every design is solved cold, as ``cr-design simulate`` does:
on the batched solver where it covers the design (no gravity) and converges there, else on
the single-design model (``--single``: always). ``--resolution`` other than the model's 1.25 mm
makes the topology builds, most of the time, several times cheaper.

Prints the counts by outcome -- converged (taut), slack (converged with both tendons slack),
beyond reach, solver failure, refused as input, crash (any other exception: a bug) -- the solver
failures' share of the designs within reach, the slowest case and, for every non-converged
design, its reason (``cr_design.failures.failure_kind`` of ``Shape.message``). Exit code 1
if anything crashed.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
import traceback
from collections import Counter
from concurrent.futures import ProcessPoolExecutor

import numpy as np

OUTCOMES = ("converged", "slack", "beyond reach", "solver failure", "refused as input", "crash")


def random_case(rng: np.random.Generator) -> dict:
    """One random design (as keyword arguments of ``Design``) and whether it has gravity."""
    n = int(rng.integers(1, 11))
    case = {
        "segments_mm": [float(v) for v in rng.integers(1, 13, size=n) * 5.0],
        "crossings": sorted(int(j) for j in rng.choice(np.arange(1, n + 1), size=min(n, int(rng.integers(0, 4))),
                                                        replace=False)),
        "radius_mm": float(rng.uniform(3.0, 20.0)),
        "winding_frac": float(rng.uniform(0.0, 0.7) * rng.choice([-1.0, 1.0])),
        "gravity": bool(rng.random() < 0.2),
        "mistake": None,
    }
    if rng.random() < 0.05:
        case["mistake"] = str(rng.choice(["short segment", "too many segments", "beyond l0", "R inside rod", "NaN"]))
    return case


def _design(case: dict):
    from cr_design.design import Design, Discs

    segs, radius, frac = list(case["segments_mm"]), case["radius_mm"], case["winding_frac"]
    mistake = case["mistake"]
    if mistake == "short segment":
        segs[0] = 0.5
    elif mistake == "too many segments":
        segs = [5.0] * 60
    elif mistake == "R inside rod":
        radius = 1.5
    base = Design(segments_mm=tuple(segs), crossings=tuple(case["crossings"]), discs=Discs(radius_mm=radius))
    w = frac * base.tendon_length_mm
    if mistake == "beyond l0":
        w = 1.2 * base.tendon_length_mm
    elif mistake == "NaN":
        w = math.nan
    return base.with_winding(w)


def run_case(case: dict, resolution_mm: float = 1.25, batched: bool = True) -> tuple[str, float, str]:
    """(outcome, seconds, message) of one case; never raises. ``batched``: on the batched solver
    where it covers the design and the winding converges there (`cr_design.models.batch.shapes`),
    else (and for every failure, so that its reason is the reduced model's) on ``ReducedModel``."""
    from cr_design.errors import InputError
    from cr_design.models import ReducedConfig, ReducedModel
    from cr_design.models.batch.shapes import sweep_shapes
    from cr_design.failures import failure_kind

    t0 = time.perf_counter()
    try:
        design = _design(case)
        config = ReducedConfig(gravity=case["gravity"], warm_start=False, resolution_mm=resolution_mm)
        design.check_winding(design.winding_mm)
        shapes = sweep_shapes(design, [design.winding_mm], "wind", config) if batched else None
        shape = shapes[0] if shapes else ReducedModel(config).solve(design)
    except InputError as exc:
        return "refused as input", time.perf_counter() - t0, str(exc)
    except Exception:  # noqa: BLE001 - a crash is what the fuzz looks for
        return "crash", time.perf_counter() - t0, traceback.format_exc(limit=3).strip().splitlines()[-1]
    dt = time.perf_counter() - t0
    if shape.converged:
        slack = shape.tension_N == 0.0 and shape.antagonist_tension_N == 0.0 and design.winding_mm != 0.0
        return ("slack" if slack else "converged"), dt, shape.message
    return failure_kind(shape), dt, shape.message


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("n", type=int, help="number of random designs")
    ap.add_argument("seed", type=int, help="random seed")
    ap.add_argument("--workers", type=int, default=1, help="processes (default 1)")
    ap.add_argument("--resolution", type=float, default=1.25, help="station spacing, mm (default 1.25, the model's)")
    ap.add_argument("--single", action="store_true",
                    help="every design on the single-design model (default: the batched solver where it applies)")
    args = ap.parse_args(argv)
    if args.n < 1 or args.seed < 0 or args.workers < 1:
        ap.error("N and --workers must be >= 1, SEED >= 0")
    rng = np.random.default_rng(args.seed)
    cases = [random_case(rng) for _ in range(args.n)]
    t0 = time.perf_counter()
    results = []
    with ProcessPoolExecutor(args.workers) if args.workers > 1 else _Serial() as ex:
        runs = ex.map(run_case, cases, [args.resolution] * len(cases), [not args.single] * len(cases), chunksize=4)
        for i, res in enumerate(runs, start=1):
            results.append(res)
            if res[0] in ("solver failure", "crash"):  # at once, so that a run cut short still tells
                print(f"  case {i - 1} {res[0]}: {_describe(cases[i - 1])}: {res[2]}", file=sys.stderr, flush=True)
            if i % max(1, args.n // 20) == 0 or i == args.n:
                so_far = Counter(r[0] for r in results)
                print(f"  {i}/{args.n} designs, {time.perf_counter() - t0:.0f} s: "
                      + ", ".join(f"{k} {so_far[k]}" for k in OUTCOMES if so_far[k]), file=sys.stderr, flush=True)
    counts = Counter(r[0] for r in results)
    print(f"fuzz: {args.n} random designs, seed {args.seed}, resolution {args.resolution:g} mm,"
          f" {time.perf_counter() - t0:.0f} s")
    for k in OUTCOMES:
        print(f"  {k:18s} {counts.get(k, 0):5d}")
    within = counts["converged"] + counts["slack"] + counts["solver failure"]
    share = 100.0 * counts["solver failure"] / within if within else 0.0
    print(f"  solver failures: {share:.2f} % of the {within} designs within reach")
    slow = max(range(len(results)), key=lambda i: results[i][1])
    print(f"  slowest: case {slow} ({results[slow][0]}, {results[slow][1]:.2f} s): {_describe(cases[slow])}")
    for i, (kind, _, msg) in enumerate(results):
        if kind not in ("converged", "slack", "refused as input"):
            print(f"  case {i} {kind}: {_describe(cases[i])}: {msg}")
    return 1 if counts["crash"] else 0


def _describe(case: dict) -> str:
    d = ", ".join(f"{v:g}" for v in case["segments_mm"])
    return (f"d = [{d}] mm, j = {case['crossings'] or 'none'}, R = {case['radius_mm']:.2f} mm, "
            f"w = {case['winding_frac']:+.3f} l0{', gravity' if case['gravity'] else ''}"
            + (f", mistake: {case['mistake']}" if case["mistake"] else ""))


class _Serial:
    """The executor interface, in this process."""

    def __enter__(self) -> _Serial:
        return self

    def __exit__(self, *exc) -> None:
        return None

    @staticmethod
    def map(fn, *items, chunksize: int = 1):
        return map(fn, *items)


if __name__ == "__main__":
    sys.exit(main())
