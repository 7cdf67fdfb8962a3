"""What ``cr-design simulate`` costs per winding: the command as fresh processes, and the sweep in this process.

The command (``python -m cr_design simulate DESIGN ...``), ``--repeat`` times each, the best wall
and CPU seconds: one winding; a sweep of 2 windings and of N (default 1,000, 0..124.875 mm) with the
table on stdout; the sweep of 126 windings (0:125:1) and of N with ``--json``. The cost per extra
winding is (t_N - t_2) / (N - 2): the fixed costs (imports, loading the compiled kernels) cancel.
Then in this process: the same N windings by the batched solver (`cr_design.models.batch.shapes`,
what simulate uses where it applies) and by ``ReducedModel.sweep`` (the single-design model, what
it used before), ms per winding, and their largest difference on the centreline, mm.

Numba's cache must be warm (run the script once first; the first run compiles the kernels).

    python benchmarks/bench_simulate.py
    python benchmarks/bench_simulate.py --json benchmarks/results/bench_simulate.json   # docs/benchmarks.md
"""

from __future__ import annotations

import argparse
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from record import Record, add_json_option

ROOT = Path(__file__).resolve().parents[1]
DESIGN = ROOT / "data" / "designs" / "table2_circle.json"


def _children_cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def run(argv: list[str], repeat: int) -> tuple[float, float]:
    """Best wall and CPU seconds of ``python -m cr_design simulate DESIGN ARGV`` over ``repeat`` runs."""
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    best = (np.inf, np.inf)
    for _ in range(repeat):
        c0, t0 = _children_cpu(), time.perf_counter()
        p = subprocess.run([sys.executable, "-m", "cr_design", "simulate", str(DESIGN), *argv], env=env,
                           capture_output=True, text=True)
        wall, cpu = time.perf_counter() - t0, _children_cpu() - c0
        if p.returncode != 0:
            raise SystemExit(f"simulate {' '.join(argv)} failed ({p.returncode}):\n{p.stderr}")
        best = min(best, (wall, cpu))
    return best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--windings", type=int, default=1000, help="N, the long sweep's windings (default 1000)")
    ap.add_argument("--repeat", type=int, default=3, help="runs of each command (the best counts; default 3)")
    add_json_option(ap)
    args = ap.parse_args()
    rec = Record("bench_simulate", "cr-design simulate: cost per winding")
    n = args.windings
    step = 125.0 / n
    long_sweep = f"0:{125.0 - step:g}:{step:g}"
    load = f"load {os.getloadavg()[0]:.2f}"
    with tempfile.TemporaryDirectory() as tmp:
        out = str(Path(tmp) / "shapes.json")
        one = run(["--winding", "20"], args.repeat)
        two = run(["--sweep", "0:1:1"], args.repeat)
        many = run(["--sweep", long_sweep], args.repeat)
        two_j = run(["--sweep", "0:1:1", "--json", out], args.repeat)
        j126 = run(["--sweep", "0:125:1", "--json", out], args.repeat)
        many_j = run(["--sweep", long_sweep, "--json", out], args.repeat)
    print(f"simulate --winding 20: {one[0]:.2f} s wall, {one[1]:.2f} s CPU ({load})")
    rec.figure("simulate, one winding", one[0], "s wall", f"{one[1]:.2f} CPU s, {load}")
    for label, a, b, m in (("table", two, many, n), ("--json", two_j, j126, 126), ("--json", two_j, many_j, n)):
        wall, cpu = (b[0] - a[0]) / (m - 2) * 1e3, (b[1] - a[1]) / (m - 2) * 1e3
        print(f"simulate --sweep, {m} windings, {label}: {wall:.3f} ms wall, {cpu:.3f} ms CPU per extra winding "
              f"({b[0]:.2f} s wall in all)")
        rec.figure(f"simulate --sweep {label}, per extra winding over {m}", wall, "ms wall",
                   f"{cpu:.3f} ms CPU; {b[0]:.2f} s wall for the whole command; {load}")

    from cr_design.io import load_design
    from cr_design.models import ReducedModel
    from cr_design.models.batch.shapes import sweep_shapes

    design = load_design(DESIGN)
    ws = np.linspace(0.0, 125.0 - step, n)
    sweep_shapes(design, ws[:3])  # the kernel loaded
    t0 = time.perf_counter()
    batched = sweep_shapes(design, ws)
    tb = (time.perf_counter() - t0) / n * 1e3
    if batched is None:
        raise SystemExit("the batched solver does not cover the sweep (is Numba's cache warm?)")
    model = ReducedModel()
    model.sweep(design, ws[:3])
    t0 = time.perf_counter()
    reduced = ReducedModel().sweep(design, ws)
    tr = (time.perf_counter() - t0) / n * 1e3
    dev = max(float(np.max(np.abs(b.xy_mm - r.xy_mm))) for b, r in zip(batched, reduced))
    print(f"in-process sweep of {n} windings: batched {tb:.3f} ms, ReducedModel.sweep {tr:.3f} ms per winding; "
          f"largest difference {dev:.1e} mm")
    rec.figure(f"in-process sweep of {n} windings, batched (sweep_shapes)", tb, "ms per winding")
    rec.figure(f"in-process sweep of {n} windings, ReducedModel.sweep", tr, "ms per winding")
    rec.figure("batched vs ReducedModel, largest centreline difference", f"{dev:.1e}", "mm")
    rec.write(args.json)


if __name__ == "__main__":
    main()
