"""Timing: the speed figures of the models and the optimizer, re-measured on this machine.

The benchmark scripts (benchmarks/) print the same kind of figures in more detail; this study
measures a few of them itself so that the installed package can report them.
"""

from __future__ import annotations

import math
import os
import platform
import statistics
import time
from pathlib import Path

import numpy as np

from cr_design.setups import Setup
from cr_design.studies.common import StudyOutput, Table, write_output
from cr_design.studies.paper_data import STUDY_W_MAX_MM, published
from cr_design.studies.presets import Settings
from cr_design.studies.records import optimized_runs


def _ms(fn, repeat: int) -> list[float]:
    out = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        out.append(1e3 * (time.perf_counter() - t0))
    return out


def measure_reduced(repeat: int) -> dict[str, float]:
    """Reduced model: first solve of a new model, warm re-solves and a w-sweep, ms."""
    from cr_design.models import ReducedModel

    designs = [p.design for p in published()]
    for d in designs:  # build (compile) each topology's NLP once, as any long-running process has
        ReducedModel().solve(d)
    cold = []
    for d in designs:
        model = ReducedModel()
        t0 = time.perf_counter()
        model.solve(d)
        cold.append(1e3 * (time.perf_counter() - t0))
    model = ReducedModel()
    warm = []
    for d in designs:
        model.solve(d)
        warm += _ms(lambda d=d: model.solve(d), repeat)
    circle = designs[0]
    windings = np.arange(0.0, STUDY_W_MAX_MM["plain"] + 0.5, 1.0)
    model.sweep(circle, windings)
    sweep = _ms(lambda: model.sweep(circle, windings), max(1, repeat // 2))
    return {"cold_ms": statistics.median(cold), "warm_ms": statistics.median(warm), "sweep_ms": statistics.median(sweep),
            "sweep_points": len(windings)}


def measure_exudyn(quick: bool) -> dict[str, float]:
    """Exudyn model: one static solve per published design (warm-started from the reduced shape), ms."""
    from cr_design.models import simulate

    times = []
    for p in published()[: 3 if quick else None]:
        t0 = time.perf_counter()
        shape = simulate(p.design, model="exudyn")
        times.append(1e3 * (time.perf_counter() - t0) if shape.converged else math.nan)
    finite = [t for t in times if t == t]
    return {"solve_ms": statistics.median(finite) if finite else math.nan, "designs": len(times)}


def run(out_dir: str | Path, quick: bool = False, workers: int | None = None,
        setup: Setup | None = None) -> StudyOutput:
    """Measure and tabulate the speed figures (figure, measured, target, verdict)."""
    t0 = time.perf_counter()
    settings = Settings(quick=quick, workers=workers, setup=setup)
    red = measure_reduced(3 if quick else 20)
    exu = measure_exudyn(quick)
    plain = [r for p in published(settings.setup) if p.study == "plain"
             for r in optimized_runs(p.key, p.target, p.study, settings, out_dir)]
    evals = [(o.report.get("evaluations") or 0) / o.wall_s for o in plain if o.wall_s > 0]
    rows = [
        ("reduced model, cold solve (new model, NLP built, median of 9 designs)", red["cold_ms"], "ms", 10.0),
        ("reduced model, warm solve (median)", red["warm_ms"], "ms", 2.0),
        (f"reduced model, w-sweep 0..125 mm ({red['sweep_points']} windings)", red["sweep_ms"], "ms", 150.0),
        (f"Exudyn model, one solve (median of {exu['designs']} designs)", exu["solve_ms"], "ms", 100.0),
        (f"optimizer, plain study, wall per run (max of {len(plain)})", max(o.wall_s for o in plain), "s",
         None if quick else 60.0),
        ("optimizer, plain study, evaluations per second (mean)", float(np.mean(evals)) if evals else math.nan,
         "1/s", None),
    ]
    table_rows = tuple((name, value, unit, goal, "-" if goal is None or value != value
                        else ("meets" if value <= goal else "misses")) for name, value, unit, goal in rows)
    tab = Table("timing", "Speed figures measured on this machine",
                ("figure", "measured", "unit", "target", "verdict"), table_rows, ("s", ".3g", "s", "g", "s"),
                note="Quick mode uses fewer repeats; optimizer figures come from this run's table studies.")
    notes = (f"Machine: {platform.processor() or platform.machine()}, {os.cpu_count()} CPUs, Python "
             f"{platform.python_version()}; other processes may share the CPUs.",)
    out = StudyOutput("timing", "Timing", (tab,), (), notes, time.perf_counter() - t0,
                      {"reduced": red, "exudyn": exu})
    return write_output(out, out_dir)
