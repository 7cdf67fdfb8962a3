"""Robustness: the nominal, the friction-aware and the robust design of every target on the same robots as built.

For each of the nine published targets (its study's N, M, L, grids and crossings; the published
hardware, thin discs):

* nominal: the table study's design (frictionless, `cr_design.studies.tables`; read from its cache);
* friction-aware: optimized at mu = `NOMINAL_MU` (the reduced model's fitness with friction);
* robust: optimized for the CVaR95 of E over `Settings`' scenarios (quick: `QUICK_SCENARIOS`,
  full: `FULL_SCENARIOS`) of robots as built, each re-wound
  ([`RobustFitness`][cr_design.optimize.robust_fitness.RobustFitness]).

The uncertainty is `UNCERTAINTY` (mu in 0.1-0.3, d_n +-0.3 mm, R +-0.2 mm, E +-10 %, before
calibration). All three designs are then scored on the same fresh robots (quick: `QUICK_ROBOTS`,
full: `FULL_ROBOTS`, another seed than the optimizer's), each re-wound to its own best winding
within +-`RETUNE_MM` (0.5 mm steps): median and P95 of E, a table and a bar chart. Quick mode is
deterministic (generation caps, `cr_design.studies.presets.Purpose.ROBUST`, never wall time).
"""

from __future__ import annotations

import time
from pathlib import Path

from cr_design.robustness import FrictionRange, Tolerances, Uncertainty
from cr_design.setups import Setup
from cr_design.studies.common import StudyOutput, Table, write_figure, write_output
from cr_design.studies.paper_data import published
from cr_design.studies.presets import Purpose, Settings
from cr_design.studies.records import best_run, optimized, optimized_runs

#: What is uncertain (before calibration), the friction-aware design's mu and the re-winding span, mm.
UNCERTAINTY = Uncertainty(FrictionRange(0.1, 0.3), Tolerances(segment_mm=0.3, radius_mm=0.2, modulus_fraction=0.1))
NOMINAL_MU = 0.2
RETUNE_MM = 10.0
#: Scenarios per candidate of the robust optimization, and robots of the comparison (quick, full).
QUICK_SCENARIOS, FULL_SCENARIOS = 8, 32
QUICK_ROBOTS, FULL_ROBOTS = 64, 256
#: Seed of the comparison's robots (never the optimizer's scenario seed, 0).
ROBOTS_SEED = 2024
KINDS = ("nominal", "friction-aware", "robust")


def run(out_dir: str | Path, quick: bool = False, workers: int | None = None, setup: Setup | None = None
        ) -> StudyOutput:
    """The three designs of every target on the same robots as built (module docstring)."""
    from cr_design.optimize import optimize, study_problem
    from cr_design.optimize.robust import RobustConfig
    from cr_design.optimize.robust_fitness import RobustFitness, score_design

    t0 = time.perf_counter()
    settings = Settings(quick=quick, workers=workers, setup=setup)
    robust = RobustConfig(UNCERTAINTY, "cvar:0.95", QUICK_SCENARIOS if quick else FULL_SCENARIOS, RETUNE_MM,
                          fresh_samples=0)
    robots = QUICK_ROBOTS if quick else FULL_ROBOTS
    config = settings.optimizer_config(Purpose.ROBUST)
    rows, data, failed = [], {}, []
    for pub in published(setup):
        target = pub.target
        nominal = best_run(optimized_runs(pub.key, target, pub.study, settings, out_dir), out_dir, pub.key).design
        aware = optimized(f"robustness_{pub.key}_mu{NOMINAL_MU:g}", target, pub.study, settings, out_dir,
                          purpose=Purpose.ROBUST, friction_coefficient=NOMINAL_MU).design
        extra = {} if setup is None else {"radius_mm": setup.radius_mm}
        problem = study_problem(pub.study, target, friction_coefficient=NOMINAL_MU, **extra)
        best = optimize(problem, config, settings.seed, fitness=RobustFitness(robust), progress=False).design
        _save(out_dir, f"robustness_{pub.key}_robust", best)
        data[pub.key] = {}
        for kind, design in zip(KINDS, (nominal, aware, best)):
            s = score_design(design, problem, robust, robots, ROBOTS_SEED).statistics
            rows.append((pub.label, kind, design.winding_mm, list(design.segments_mm), s["median"], s["p95"],
                         s["converged"], s["robots"]))
            data[pub.key][kind] = {"median_percent": s["median"], "p95_percent": s["p95"],
                                   "converged": s["converged"], "robots": s["robots"]}
            if s["converged"] < s["robots"]:
                failed.append(f"{pub.label} ({kind}): {s['robots'] - s['converged']} of {s['robots']} robots failed")
    table = Table("robustness", f"E on {robots} robots as built, each re-wound (mu 0.1-0.3, d +-0.3 mm, "
                                f"R +-0.2 mm, E +-10 %)",
                  ("target", "design", "w (mm)", "d_1..d_N (mm)", "median E (%)", "P95 E (%)", "converged", "robots"),
                  tuple(rows), ("s", "s", ".4g", "g", ".3f", ".3f", "d", "d"),
                  note="nominal: the table study's frictionless design; friction-aware: optimized at mu = 0.2; "
                       "robust: optimized for the CVaR95 of E over robots as built, each re-wound within +-10 mm. "
                       "Every design at its own winding, every robot re-wound to its best within +-10 mm (0.5 mm "
                       "steps), the same robots for the three designs.")
    fig = write_figure(_figure(data), out_dir, "robustness",
                       "Median (bar) and P95 (whisker) of E on the same robots as built, each re-wound: nominal, "
                       "friction-aware and robust designs per target.")
    better = sum(1 for v in data.values() if v["robust"]["p95_percent"] is not None
                 and v["robust"]["p95_percent"] <= min(v[k]["p95_percent"] or float("inf") for k in KINDS[:2]))
    notes = (f"{'Quick' if quick else 'Full'} mode: robust optimization over {robust.samples} scenarios per candidate "
             f"(optimizer: {config.ga.population} x {config.termination.generations} generations"
             f"{'' if config.termination.budget_s is None else f', {config.termination.budget_s:g} s cap'}); "
             f"the comparison on {robots} fresh robots (seed {ROBOTS_SEED}); thin discs (the published hardware).",
             f"The robust design has the lowest P95 of the three for {better} of {len(data)} targets.")
    out = StudyOutput("robustness", "Robustness: designs on robots as built", (table,), (fig,), notes,
                      time.perf_counter() - t0, data, tuple(failed))
    return write_output(out, out_dir)


def _save(out_dir: str | Path, name: str, design) -> None:
    """Write a design under ``out_dir/designs/``."""
    from cr_design import io

    io.save_design(Path(out_dir) / "designs" / f"{name}.json", design)


def _figure(data: dict):
    """Grouped bars (median) with a whisker to P95, per target and design."""
    import matplotlib.pyplot as plt
    import numpy as np

    keys = list(data)
    x = np.arange(len(keys))
    fig, ax = plt.subplots(figsize=(9.0, 3.6))
    width = 0.26
    for k, (kind, colour) in enumerate(zip(KINDS, ("0.6", "tab:blue", "tab:orange"))):
        med = np.array([data[t][kind]["median_percent"] or np.nan for t in keys], dtype=float)
        p95 = np.array([data[t][kind]["p95_percent"] or np.nan for t in keys], dtype=float)
        pos = x + (k - 1) * width
        ax.bar(pos, med, width, color=colour, label=kind)
        ax.errorbar(pos, med, yerr=[np.zeros_like(med), np.clip(p95 - med, 0, None)], fmt="none", ecolor="k",
                    capsize=2, lw=0.8)
    ax.set_xticks(x, [k.replace("table", "T").replace("_", " ") for k in keys], rotation=30, ha="right", fontsize=8)
    ax.set_ylabel("E (%): median, whisker to P95")
    ax.legend(fontsize=8, frameon=False)
    fig.tight_layout()
    return fig
