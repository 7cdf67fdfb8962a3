"""Optimizer convergence: best E per generation, for every target (seed 0, from the table studies)
and for one target per study over several seeds."""

from __future__ import annotations

import time
from pathlib import Path

from cr_design.setups import Setup
from cr_design.studies.common import StudyOutput, Table, write_figure, write_output
from cr_design.studies.paper_data import STUDY_LABEL, published
from cr_design.studies.presets import Settings
from cr_design.studies.records import optimized_runs

#: A quick run re-optimizes these targets (one per penetration study) with a second seed; the full
#: run shows every target over the seeds of its table (best of three).
QUICK_SEED_TARGETS = ("table3_sine", "table4_b0606")
QUICK_SEEDS = (0, 1)


def run(out_dir: str | Path, quick: bool = False, workers: int | None = None,
        setup: Setup | None = None) -> StudyOutput:
    """Best E per generation over seeds; a table of final E, generations and evaluations per run."""
    from cr_design.plotting.report import plot_convergence

    t0 = time.perf_counter()
    settings = Settings(quick=quick, workers=workers, setup=setup)
    histories: dict[str, dict[str, list[float]]] = {}
    bounds: dict[str, float | None] = {}
    rows = []
    first: dict[str, list[float]] = {}
    for pub in published(settings.setup):
        multi = not quick or pub.key in QUICK_SEED_TARGETS
        seeds = (tuple(settings.seed + s for s in QUICK_SEEDS) if quick else settings.seeds) if multi else None
        runs = optimized_runs(pub.key, pub.target, pub.study, settings, out_dir, seeds=seeds)
        first[pub.label] = list(runs[0].history)
        if not multi:
            continue
        panel = f"{pub.label} ({STUDY_LABEL[pub.study]})"
        histories[panel] = {f"seed {r.seed}": list(r.history) for r in runs}
        bounds[panel] = pub.sim_bound_E_percent
        for r in runs:
            rep = r.report
            rows.append((pub.label, r.seed, r.E_percent, len(r.history), rep.get("evaluations"),
                         rep.get("failed_solves"), rep.get("stop_reason"), r.wall_s))
    if quick:
        histories[f"all nine targets (seed {settings.seed})"] = first
    fig = plot_convergence(histories, bounds, title="Optimizer convergence: best E per generation")
    figure = write_figure(fig, out_dir, "convergence",
                         "Best shape error E per generation (log scale), one line per seed, the paper's bound "
                         "dashed" + ("; last panel: every target, first seed." if quick else "."))
    tab = Table("convergence", "Optimizer runs over seeds",
                ("target", "seed", "final E (%)", "generations", "evaluations", "failed solves", "stop", "wall (s)"),
                tuple(rows), ("s", "d", ".3f", "d", "g", "g", "s", ".1f"),
                note="Final E is recomputed from the saved design by a fresh reduced-model solve.")
    spread = {}
    for panel, lines in histories.items():
        finals = [h[-1] for h in lines.values() if h]
        if finals and len(lines) > 1 and not panel.startswith("all nine"):
            spread[panel] = (min(finals), max(finals))
    notes = tuple(f"{panel}: best E after the last generation from {lo:.2f} % to {hi:.2f} % over seeds."
                  for panel, (lo, hi) in spread.items())
    out = StudyOutput("convergence", "Optimizer convergence", (tab,), (figure,), notes, time.perf_counter() - t0,
                      {"final_E_range_percent": {k: list(v) for k, v in spread.items()}})
    return write_output(out, out_dir)
