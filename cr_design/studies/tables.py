"""Tables 2, 3 and 4: our optimized design per target next to the paper's published design.

For each target of the table: our d_n, j, w and E under the reduced and the Exudyn model; the
paper's design, the E it gets under our two models; the paper's reported bound.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

from cr_design.baseline import baseline_error_percent
from cr_design.setups import Setup
from cr_design.studies.common import StudyOutput, Table, write_output
from cr_design.studies.grid_optima import gap_percent, optimum_E_percent
from cr_design.studies.paper_data import STUDY_LABEL, TABLE_STUDY, Published, published_for_table
from cr_design.studies.presets import Settings
from cr_design.studies.records import Optimized, best_run, optimized_runs
from cr_design.studies.scoring import ModelScore, evaluate


@dataclass(frozen=True)
class TargetResult:
    """Everything the table, shape and bar-chart studies show about one target."""

    published: Published
    """The paper's design and bounds."""
    ours: Optimized
    """Our optimized design (the best run)."""
    runs: tuple[Optimized, ...]
    """Every optimizer run (one per seed)."""
    ours_reduced: ModelScore
    ours_exudyn: ModelScore
    paper_reduced: ModelScore
    """The paper's design under our reduced model."""
    paper_exudyn: ModelScore
    """The paper's design under the Exudyn model."""
    baseline_E_percent: float
    """E of the best constant-curvature arc of length L ([`cr_design.baseline`][cr_design.baseline]), %."""


def target_results(table: int, settings: Settings, out_dir: str | Path) -> list[TargetResult]:
    """Optimize (or read from the cache) and evaluate every target of one of the paper's tables."""
    out = []
    for pub in published_for_table(table, settings.setup):
        runs = optimized_runs(pub.key, pub.target, pub.study, settings, out_dir)
        ours = best_run(runs, out_dir, pub.key)
        m = pub.points
        out.append(TargetResult(
            pub, ours, tuple(runs),
            evaluate(ours.design, pub.target, m, "reduced"), evaluate(ours.design, pub.target, m, "exudyn"),
            evaluate(pub.design, pub.target, m, "reduced"), evaluate(pub.design, pub.target, m, "exudyn"),
            baseline_error_percent(pub.target, pub.design.length_mm, m),
        ))
    return out


COLUMNS = (
    "target", "seed", "j", "w (mm)", "w, paper's convention (mm)", "d_1..d_N (mm)", "E reduced (%)", "E Exudyn (%)",
    "paper j", "paper w (mm)", "paper w, paper's convention (mm)", "paper d_1..d_N (mm)",
    "paper design E reduced (%)", "paper design E Exudyn (%)", "constant curvature E (%)", "paper bound (%)",
    "grid optimum E reduced (%)", "gap to the optimum (% of it)",
)
FORMATS = ("s", "d", "g", ".4g", ".4g", "g", ".2f", ".2f", "g", ".4g", ".4g", "g", ".2f", ".2f", ".2f", "g", ".3f", ".1f")


def paper_winding_mm(design) -> float:
    """The winding in the paper's convention (natural lengths scaled by 1 - w/L): w L / l0, mm."""
    return design.winding_mm * design.length_mm / design.tendon_length_mm


def _row(r: TargetResult) -> tuple:
    d, p = r.ours.design, r.published.design
    return (
        r.published.label, r.ours.seed, list(d.crossings), d.winding_mm, paper_winding_mm(d), list(d.segments_mm),
        r.ours_reduced.E_percent, r.ours_exudyn.E_percent,
        list(p.crossings), p.winding_mm, paper_winding_mm(p), list(p.segments_mm),
        r.paper_reduced.E_percent, r.paper_exudyn.E_percent, r.baseline_E_percent, r.published.sim_bound_E_percent,
        optimum_E_percent(r.published.key), gap_percent(r.ours_reduced.E_percent, r.published.key),
    )


def run(table: int, out_dir: str | Path, quick: bool = False, workers: int | None = None,
        setup: Setup | None = None) -> StudyOutput:
    """Compute and write the paper's Table ``table`` (2, 3 or 4) as our results."""
    t0 = time.perf_counter()
    settings = Settings(quick=quick, workers=workers, setup=setup)
    results = target_results(table, settings, out_dir)
    study = TABLE_STUDY[table]
    tab = Table(
        f"table{table}",
        f"Table {table} ({STUDY_LABEL[study]} study): our optimized designs and the paper's",
        COLUMNS, tuple(_row(r) for r in results), FORMATS,
        note="w: this project's convention (tendon path l0 - w, NOTES.md), what design files hold; the paper's "
             "convention scales natural lengths by 1 - w/L (w L / l0); j is 1-based. "
             "E (Eq. 6) with the study's M; the paper's bound is its reported simulation bound. Constant curvature: "
             "the best single circular arc of length L (its curvature optimized, |turn| <= 360 deg). "
             "Grid optimum: the certified optimum of the study's whole grid (cr-design exhaustive, "
             "data/grid_optima.json; '-' where not enumerated yet); gap: (E - E_opt) / E_opt.",
    )
    beat = sum(1 for r in results if r.ours_reduced.E_percent <= r.paper_reduced.E_percent + 1e-9)
    within = sum(1 for r in results if r.published.sim_bound_E_percent is not None
                 and r.ours_reduced.E_percent <= r.published.sim_bound_E_percent)
    failures = [f"{r.published.label} ({who}, {model}): {ev.message}"
                for r in results
                for who, model, ev in (("ours", "reduced", r.ours_reduced), ("ours", "Exudyn", r.ours_exudyn),
                                       ("paper", "reduced", r.paper_reduced), ("paper", "Exudyn", r.paper_exudyn))
                if not ev.converged]
    seeds = ", ".join(str(v) for v in settings.seeds)
    notes = (
        (f"Optimizer: quick settings (population 16, 12 generations, then the polish with a larger solve cap), "
          f"seed {seeds}; " if quick else
         f"Optimizer: its default settings (population 24, the paper's stop rule: z <= 1 mm^2 after at least 100 "
         f"generations, else 100 generations), best of seeds {seeds}; ")
        + f"optimizer wall time per target {', '.join(f'{sum(x.wall_s for x in r.runs):.0f} s' for r in results)}; "
        f"E of every seed: {'; '.join(r.published.label + ' ' + ', '.join(f'{x.E_percent:.2f}' for x in r.runs) for r in results)} %.",
        f"Our design is at least as good as the paper's design under our model for {beat} of "
        f"{len(results)} targets; {within} of {len(results)} are within the paper's bound.",
    ) + ((f"Solves that failed (shown as '-'): {'; '.join(failures)}.",) if failures else ())
    data = {r.published.key: {
        "E_reduced_percent": r.ours_reduced.E_percent, "E_exudyn_percent": r.ours_exudyn.E_percent,
        "paper_E_reduced_percent": r.paper_reduced.E_percent, "paper_E_exudyn_percent": r.paper_exudyn.E_percent,
        "bound_percent": r.published.sim_bound_E_percent, "seed": r.ours.seed,
        "constant_curvature_E_percent": r.baseline_E_percent,
        "optimizer_wall_s": sum(x.wall_s for x in r.runs), "E_per_seed_percent": [x.E_percent for x in r.runs],
        "grid_optimum_E_percent": optimum_E_percent(r.published.key),
        "gap_to_optimum_percent": gap_percent(r.ours_reduced.E_percent, r.published.key),
    } for r in results}
    out = StudyOutput(f"table{table}", f"Table {table}: {STUDY_LABEL[study]} study", (tab,), (), notes,
                      time.perf_counter() - t0, data, tuple(failures))
    return write_output(out, out_dir)
