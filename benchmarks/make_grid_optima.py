"""Regenerate data/grid_optima.json: the certified grid optimum of each of the paper's nine problems.

For each published design (data/published.json) it runs ``cr-design exhaustive --target T --study S
--out WORK/KEY`` (resumable: a killed run continues with the same command) and merges the
optimum into data/grid_optima.json, keeping the entries of the problems not named.

    python benchmarks/make_grid_optima.py --work /tmp/optima --workers 2                  # all nine
    python benchmarks/make_grid_optima.py --work /tmp/optima table4_inchworm_b0606        # one
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path


def main() -> int:
    from cr_design.cli import main as cli
    from cr_design.io import data_path, dumps, write_text_atomic
    from cr_design.reading import read_json

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("keys", nargs="*", help="design keys (default: all nine)")
    ap.add_argument("--work", required=True, help="folder for the runs (one sub-folder per problem)")
    ap.add_argument("--workers", type=int, default=None)
    args = ap.parse_args()
    published = {d["design"]: d for d in read_json(data_path("published.json"), "published.json")["designs"]}
    keys = args.keys or list(published)
    unknown = [k for k in keys if k not in published]
    if unknown:
        print(f"make_grid_optima.py: unknown key(s) {', '.join(unknown)}; expected {', '.join(published)}", file=sys.stderr)
        return 2
    path = Path(__file__).resolve().parents[1] / "data" / "grid_optima.json"
    current = read_json(path, "grid_optima.json") if path.is_file() else {
        "schema_version": 1,
        "note": "The certified optimum of each paper problem's whole grid (every segmentation summing to L, every "
                "crossing choice, every winding) by cr-design exhaustive; keys as in published.json. E and z are "
                "of the reduced model (default ReducedConfig); E_recomputed_percent is a cold single-design solve.",
        "regenerate": "python benchmarks/make_grid_optima.py --work DIR [KEY ...]",
        "optima": {},
    }
    for key in keys:
        pub = published[key]
        out = Path(args.work) / key
        argv = ["exhaustive", "--target", pub["target"], "--study", pub["study"]]
        if (out / "run.json").is_file():
            argv = ["exhaustive", "--resume", str(out)]
        else:
            argv += ["--out", str(out)]
        if args.workers:
            argv += ["--workers", str(args.workers)]
        load = os.getloadavg()[0]
        if cli(argv) != 0:
            return 1
        rep = read_json(out / "report.json", "report.json")
        best = rep["best"][0]
        current["optima"][key] = {
            "target": pub["target"], "study": pub["study"], "E_percent": rep["E_percent"], "z_mm2": rep["z_mm2"],
            "E_recomputed_percent": rep["E_recomputed_percent"], "segments_mm": best["segments_mm"],
            "crossings": best["crossings"], "w_grid_value": best["w_grid_value"], "winding_mm": best["winding_mm"],
            "evaluated": rep["evaluated"], "failed": rep["failed"], "wall_s": rep["wall_s"],
            "conditions": f"{os.cpu_count()} cpus, load average {load:.1f} at the start",
            "command": f"cr-design exhaustive --target {pub['target']} --study {pub['study']} --out DIR",
        }
        write_text_atomic(path, dumps(current))
        print(f"{key}: E = {rep['E_percent']:.4f} % -> {path}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
