"""Time ``cr-design simulate`` end to end (a fresh process, imports included) against the size limits.

    python benchmarks/bench_sizes.py [--segments 10 20 30 40 50]

For N segments of 4 mm (L = 4 N mm; 50 segments: 200 mm, 201 stations), with no crossing and with
crossings in segments N/5 and 3N/5, wound to 0.1 L; then the largest sizes the limits allow: 50
segments of 10 mm (401 stations, L = 500 mm) and 6 segments of 80 mm with two crossings (385).
Prints the wall time of the command (the issue's bound: 50 segments in <= 5 s), and the model's
build and solve times from ``--json``. The machine's load average is printed with the figures,
since the times scale with it.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def _run(design: dict, tmp: Path) -> tuple[float, dict]:
    path = tmp / "d.json"
    path.write_text(json.dumps(design))
    out = tmp / "shape.json"
    exe = Path(sys.executable).with_name("cr-design")
    t0 = time.perf_counter()
    proc = subprocess.run([str(exe), "simulate", str(path), "--json", str(out)], capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if proc.returncode not in (0, 1):
        raise SystemExit(f"simulate failed ({proc.returncode}): {proc.stderr.strip()}")
    return wall, json.loads(out.read_text())


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--segments", type=int, nargs="*", default=[10, 20, 30, 40, 50])
    args = ap.parse_args()
    cases = []
    for n in args.segments:
        seg = [4.0] * n
        cases.append((f"N = {n}, 4 mm", {"segments_mm": seg, "winding_mm": 0.1 * 4 * n}))
        cross = sorted({max(1, n // 5), max(1, 3 * n // 5)})
        cases.append((f"N = {n}, 4 mm, j = {cross}", {"segments_mm": seg, "crossings": cross, "winding_mm": 0.1 * 4 * n}))
    cases.append(("N = 50, 10 mm (401 stations)", {"segments_mm": [10.0] * 50, "winding_mm": 50.0}))
    cases.append(("N = 6, 80 mm, j = [2, 4] (385 stations)", {"segments_mm": [80.0] * 6, "crossings": [2, 4],
                                                              "winding_mm": 50.0}))
    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} CPUs")
    print(f"{'design':34s} {'wall s':>7s} {'build ms':>9s} {'solve ms':>9s} {'stations':>8s}  result")
    with tempfile.TemporaryDirectory() as tmp:
        for label, design in cases:
            wall, shape = _run(design, Path(tmp))
            info = shape.get("info", {})
            print(f"{label:34s} {wall:7.2f} {info.get('build_ms', 0):9.0f} {shape['solve_ms']:9.0f} "
                  f"{info.get('stations', 0):8d}  {'converged' if shape['converged'] else shape['message'][:60]}")


if __name__ == "__main__":
    main()
