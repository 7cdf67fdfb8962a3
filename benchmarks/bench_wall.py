"""Where the time of ``cr-design optimize`` and ``cr-design reproduce`` goes; prints the figures.

``optimize`` (default): first the whole command as a fresh process (``python -m cr_design optimize
--target circle --study plain --out TMP --no-progress``, the defaults), ``--repeat`` times: wall
seconds and CPU seconds of the process and its pool workers. Then the same run in this process
with a timer around each phase: imports, the problem, the process pool's start, the GA's
generations (their fitness evaluations, the checkpoints), the final polish, the recompute of the
best design by the single-design model and the output files (JSON, the two plots).

``commands``: the optimize commands of the fast-path goals (defaults, ``--budget-s 5``, friction with
rigid discs, the inchworm with friction), one fresh process each: wall and CPU seconds, the
result, and the certified optimum of the grid (data/grid_optima.json) beside it.

``reproduce``: ``python -m cr_design reproduce --quick --out TMP`` (``--full`` for the full run)
as a fresh process, its wall and CPU seconds and the wall time of every study (reproduce.json).

The machine's load average is printed with every figure: on a shared machine wall time grows with
the load, CPU time much less. Numba's cache must be warm (run any optimize once first).

    python benchmarks/bench_wall.py                        # optimize, 3 runs + the phases
    python benchmarks/bench_wall.py --workers 1 --repeat 1
    python benchmarks/bench_wall.py reproduce              # reproduce --quick
    python benchmarks/bench_wall.py reproduce --full
    python benchmarks/bench_wall.py commands               # the optimize commands of the fast-path goals, one run each
    python benchmarks/bench_wall.py --json benchmarks/results/bench_wall_optimize.json   # for docs/benchmarks.md
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path

from record import Record, add_json_option

ROOT = Path(__file__).resolve().parents[1]


def _load() -> str:
    return f"load {os.getloadavg()[0]:.2f}"


def _children_cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def command(argv: list[str]) -> tuple[float, float, str]:
    """Run ``python -m cr_design ARGV`` as a fresh process: (wall s, CPU s of it and its children, stderr)."""
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    c0, t0 = _children_cpu(), time.perf_counter()
    p = subprocess.run([sys.executable, "-m", "cr_design", *argv], env=env, capture_output=True, text=True)
    wall, cpu = time.perf_counter() - t0, _children_cpu() - c0
    if p.returncode not in (0, 1):
        raise SystemExit(f"cr-design {' '.join(argv)} failed ({p.returncode}):\n{p.stderr}")
    return wall, cpu, p.stdout.strip().splitlines()[0] if p.stdout.strip() else ""


class Phases:
    """Wall and CPU (this process) seconds per named phase; nested phases count in both."""

    def __init__(self) -> None:
        self.wall: dict[str, float] = defaultdict(float)
        self.cpu: dict[str, float] = defaultdict(float)
        self.calls: dict[str, int] = defaultdict(int)

    @contextlib.contextmanager
    def __call__(self, name: str):
        w, c = time.perf_counter(), time.process_time()
        try:
            yield
        finally:
            self.wall[name] += time.perf_counter() - w
            self.cpu[name] += time.process_time() - c
            self.calls[name] += 1

    def wrap(self, owner, attr: str, name: str) -> None:
        """Time every call of ``owner.attr`` as phase ``name``."""
        fn = getattr(owner, attr)

        def timed(*a, **kw):
            with self(name):
                return fn(*a, **kw)

        setattr(owner, attr, timed)


def optimize_phases(argv: list[str], rec: Record) -> None:
    """One optimize run in this process, the CLI's own code, with timers around its phases."""
    ph = Phases()
    t_start = time.perf_counter()
    with ph("imports (cli, optimize)"):
        from cr_design.cli import build_parser
        from cr_design.cli import optimize as cli_optimize
        from cr_design.optimize import observers, optimizer

        parser = build_parser()
    gens: list[float] = []
    orig_gen = optimizer._generation

    def generation(*a, **kw):
        w = time.perf_counter()
        try:
            return orig_gen(*a, **kw)
        finally:
            gens.append(time.perf_counter() - w)

    optimizer._generation = generation
    from cr_design.optimize import parallel

    ph.wrap(parallel, "_warm_worker", "process pool: kernel loaded before the fork")
    ph.wrap(optimizer._executor, "__exit__", "process pool: shut down")
    ph.wrap(optimizer, "evaluate_on", "GA: fitness evaluations")
    ph.wrap(observers, "save_checkpoint", "GA: checkpoints")
    ph.wrap(optimizer, "polish_stage", "final polish")
    ph.wrap(optimizer, "make_result", "recompute the best design (single-design model)")
    ph.wrap(cli_optimize, "write_outputs", "output files (JSON, 2 plots)")
    import cr_design.cli._common as common

    ph.wrap(common, "save_figure", "  of which: plots saved")
    args = parser.parse_args(argv)
    with ph("whole command (after imports)"):
        cli_optimize.run(args)
    total = time.perf_counter() - t_start
    print(f"\nphases of one run in this process ({' '.join(argv)}), {_load()} at the end:")
    print(f"{'phase':52s} {'wall s':>7s} {'cpu s':>7s} {'calls':>5s}")
    for name in ph.wall:
        print(f"{name:52s} {ph.wall[name]:7.2f} {ph.cpu[name]:7.2f} {ph.calls[name]:5d}")
    print(f"{'GA: generations (incl. evaluations, checkpoints)':52s} {sum(gens):7.2f} {'':>7s} {len(gens):5d}")
    if len(gens) > 1:
        rest = sorted(gens[1:])[len(gens[1:]) // 2]
        print(f"{'  the first (starts the pool) / median of the others':52s} {gens[0]:7.2f} {rest:7.3f}")
    print(f"{'total':52s} {total:7.2f} {time.process_time():7.2f} (this process; pool workers not included)")
    for name in ph.wall:
        rec.figure(f"in-process run, phase: {name.strip()}", round(ph.wall[name], 2), "s wall",
                   f"{ph.cpu[name]:.2f} CPU s of this process, {ph.calls[name]} calls")
    rec.figure("in-process run, phase: GA generations (incl. evaluations, checkpoints)", round(sum(gens), 2), "s wall",
               f"{len(gens)} generations")


def run_optimize(args, rec: Record) -> None:
    base = ["optimize", "--target", args.target, "--study", args.study, "--no-progress", "--force"]
    if args.workers:
        base += ["--workers", str(args.workers)]
    print(f"cpus {os.cpu_count()}, python -m cr_design {' '.join(base)} --out TMP")
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(args.repeat):
            wall, cpu, line = command(base + ["--out", str(Path(tmp) / f"run{i}")])
            print(f"run {i + 1}: wall {wall:6.2f} s, cpu {cpu:6.2f} s (process and workers), {_load()}: {line}")
            rec.figure(f"cr-design {' '.join(base[:5])}: run {i + 1}", round(wall, 2), "s wall",
                       f"{cpu:.2f} CPU s (process and workers), {_load()} at its end; {line}")
        if not args.no_phases:
            optimize_phases(base + ["--out", str(Path(tmp) / "phases")], rec)


#: The optimize commands of the fast-path goals: (label, arguments, key of the certified optimum in
#: data/grid_optima.json friction_optima, or None).
COMMANDS: tuple[tuple[str, list[str], str | None], ...] = (
    ("plain circle, defaults (goal <= 5 s)", ["--target", "circle", "--study", "plain"], None),
    ("plain circle, --budget-s 5 (goal <= 6 s)", ["--target", "circle", "--study", "plain", "--budget-s", "5"], None),
    ("plain circle, mu 0.2, rigid 3 mm discs (goal <= 10 s, at the grid optimum)",
     ["--target", "circle", "--study", "plain", "--friction", "0.2", "--base-design",
      "data/designs/bases/rigid_3mm.json"], "table2_circle_mu0.2_wind_rigid3mm"),
    ("plain circle, mu 0.2, rigid 3 mm discs, --budget-s 5 (goal <= 6 s)",
     ["--target", "circle", "--study", "plain", "--friction", "0.2", "--base-design",
      "data/designs/bases/rigid_3mm.json", "--budget-s", "5"], None),
    ("inchworm b=0.606, penetration-2, mu 0.2 (at the grid optimum)",
     ["--target", "inchworm:b=0.606", "--study", "penetration-2", "--friction", "0.2"], "table4_b0606_mu0.2_wind"),
)


def run_commands(args, rec: Record) -> None:
    """Each of `COMMANDS` as a fresh process (seed 0): wall and CPU seconds, the load, the result and,
    with friction, the certified optimum of its grid next to it."""
    optima = json.loads((ROOT / "data" / "grid_optima.json").read_text())["friction_optima"]
    print(f"cpus {os.cpu_count()}, {_load()} at the start")
    with tempfile.TemporaryDirectory() as tmp:
        for i, (label, argv, key) in enumerate(COMMANDS):
            out = Path(tmp) / f"c{i}"
            extra = ["--workers", str(args.workers)] if args.workers else []
            wall, cpu, _ = command(["optimize", *argv, *extra, "--no-progress", "--out", str(out)])
            rep = json.loads((out / "report.json").read_text())
            d = [round(v) for v in rep["design"]["segments_mm"]]
            w = rep["poses"][0]["w_grid_value"]
            got = f"E {rep['E_percent']:.5f} %, d = {' '.join(map(str, d))}, w = {w:g}, {rep['evaluations']} evaluations"
            if key is not None:
                o = optima[key]
                at = d == [round(v) for v in o["segments_mm"]] and w == o["w_grid_value"]
                got += (f"; certified E {o['E_percent']:.5f} % at d = {' '.join(str(round(v)) for v in o['segments_mm'])}, "
                        f"w = {o['w_grid_value']:g}: {'at it' if at else 'not at it'}")
            print(f"{label}: wall {wall:.2f} s, cpu {cpu:.2f} s, {_load()}: {got}", flush=True)
            rec.figure(f"cr-design optimize {' '.join(argv)}", round(wall, 2), "s wall",
                       f"{cpu:.2f} CPU s, {_load()} at its end; {got}")


def run_reproduce(args, rec: Record) -> None:
    argv = ["reproduce", "--force"] + ([] if args.full else ["--quick"])
    if args.workers:
        argv += ["--workers", str(args.workers)]
    if args.only:
        argv += ["--only", args.only]
    print(f"cpus {os.cpu_count()}, {_load()} at the start: python -m cr_design {' '.join(argv)} --out TMP")
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "reproduce"
        wall, cpu, _ = command(argv + ["--out", str(out)])
        print(f"wall {wall:.1f} s, cpu {cpu:.1f} s (process and workers), {_load()} at the end")
        obj = json.loads((out / "reproduce.json").read_text())
        print(f"{'study':18s} {'wall s':>7s}")
        for name, st in obj["studies"].items():
            print(f"{name:18s} {st['wall_s']:7.1f}")
            rec.figure(f"study {name}", round(st["wall_s"], 1), "s wall")
        print(f"{'all studies':18s} {obj['wall_s']:7.1f}")
        rec.figure(f"cr-design {' '.join(argv[:1] + argv[2:])}: the whole command", round(wall, 1), "s wall",
                   f"{cpu:.1f} CPU s (process and workers), {_load()} at the end")
        rec.figure("all studies (reproduce.json)", round(obj["wall_s"], 1), "s wall")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("what", nargs="?", choices=("optimize", "reproduce", "commands"), default="optimize")
    ap.add_argument("--target", default="circle", help="optimize: target spec (default circle)")
    ap.add_argument("--study", default="plain", help="optimize: study (default plain)")
    ap.add_argument("--workers", type=int, help="--workers of the command (default: its own)")
    ap.add_argument("--repeat", type=int, default=3, help="optimize: fresh-process runs (default 3)")
    ap.add_argument("--no-phases", action="store_true", help="optimize: skip the in-process run with phase timers")
    ap.add_argument("--full", action="store_true", help="reproduce: the full run instead of --quick")
    ap.add_argument("--only", metavar="STUDIES", help="reproduce: --only STUDIES")
    add_json_option(ap)
    args = ap.parse_args()
    if args.what == "commands":
        rec = Record("bench_wall_commands", "Wall time of the optimize commands of the fast-path goals (seed 0, fresh processes)")
        run_commands(args, rec)
        rec.write(args.json)
        return
    rec = Record(f"bench_wall_{args.what}", f"Wall time of cr-design {args.what}"
                 + (" (full run)" if args.full else " --quick" if args.what == "reproduce" else " on defaults"))
    (run_reproduce if args.what == "reproduce" else run_optimize)(args, rec)
    rec.write(args.json)


if __name__ == "__main__":
    main()
