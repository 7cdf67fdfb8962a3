"""Model agreement: the reduced model against the Exudyn model on every published and every
optimized design (largest centreline distance at equal arc length, tip distance, tensions)."""

from __future__ import annotations

import math
import time
from pathlib import Path

from cr_design.setups import Setup
from cr_design.studies.common import StudyOutput, Table, write_figure, write_output
from cr_design.studies.presets import Settings
from cr_design.studies.scoring import evaluate
from cr_design.studies.tables import target_results

#: Agreement tolerance of the issue (0.1 % of L), for the verdict column and the plot.
TOLERANCE_PERCENT = 0.1


def compare(reduced, exudyn) -> dict[str, float]:
    """Distances between two shapes of one design, in % of L, and their tensions in N.

    The measure of ``cr-design verify`` ([`cr_design.verify.compare_shapes`][cr_design.verify.compare_shapes]: the largest
    centreline distance at equal arc length, at the coarser model's stations) and the tip
    distance; NaN when either shape is missing or did not converge.
    """
    if reduced is None or exudyn is None or not (reduced.converged and exudyn.converged):
        return {"max_distance_percent": math.nan, "tip_distance_percent": math.nan,
                "tension_reduced_N": reduced.tension_N if reduced is not None else math.nan,
                "tension_exudyn_N": exudyn.tension_N if exudyn is not None else math.nan}
    from cr_design.verify import compare_shapes

    c = compare_shapes(reduced, exudyn, TOLERANCE_PERCENT)
    length = reduced.length_mm
    return {"max_distance_percent": c.max_distance_percent, "tip_distance_percent": 100.0 * c.tip_distance_mm / length,
            "tension_reduced_N": float(reduced.tension_N), "tension_exudyn_N": float(exudyn.tension_N)}


def _solve_ms(ev) -> float:
    return float(ev.shape.solve_ms) if ev.shape is not None else math.nan


def run(out_dir: str | Path, quick: bool = False, workers: int | None = None,
        setup: Setup | None = None) -> StudyOutput:
    """Compare both models on the nine published designs and on our nine optimized designs."""
    from cr_design.plotting.report import plot_agreement

    t0 = time.perf_counter()
    settings = Settings(quick=quick, workers=workers, setup=setup)
    rows, labels, md, td = [], [], [], []
    for table in (2, 3, 4):
        for r in target_results(table, settings, out_dir):
            for which, design in (("paper", r.published.design), ("ours", r.ours.design)):
                m = r.published.points
                red = evaluate(design, r.published.target, m, "reduced")
                exu = evaluate(design, r.published.target, m, "exudyn")
                c = compare(red.shape, exu.shape)
                ok = c["max_distance_percent"] <= TOLERANCE_PERCENT
                verdict = "agree" if ok else ("DISAGREE" if red.converged and exu.converged else
                                              f"failed: {exu.message if red.converged else red.message}")
                rows.append((f"{r.published.label} ({which})", design.winding_mm, c["max_distance_percent"],
                             c["tip_distance_percent"], c["tension_reduced_N"], c["tension_exudyn_N"],
                             _solve_ms(red), _solve_ms(exu), verdict))
                labels.append(f"{r.published.label} ({which})")
                md.append(c["max_distance_percent"])
                td.append(c["tip_distance_percent"])
    tab = Table("model_agreement", "Reduced model vs Exudyn model",
                ("design", "w (mm)", "max centreline distance (% of L)", "tip distance (% of L)",
                 "tension reduced (N)", "tension Exudyn (N)", "reduced solve (ms)", "Exudyn solve (ms)", "verdict"),
                tuple(rows), ("s", ".4g", ".4f", ".4f", ".4g", ".4g", ".1f", ".1f", "s"),
                note=f"Tolerance {TOLERANCE_PERCENT:g} % of L. Same rod (EI, EA), no gravity.")
    fig = plot_agreement(labels, md, td, TOLERANCE_PERCENT, title="Reduced vs Exudyn model")
    figure = write_figure(fig, out_dir, "model_agreement",
                         "Largest centreline distance and tip distance between the reduced and the Exudyn model, "
                         "per design, in % of L (log scale), with the 0.1 % tolerance.")
    finite = [v for v in md if v == v]
    agree = sum(1 for v in finite if v <= TOLERANCE_PERCENT)
    notes = (f"{agree} of {len(rows)} designs agree within {TOLERANCE_PERCENT:g} % of L; largest distance "
             f"{max(finite) if finite else float('nan'):.4f} % of L.",)
    out = StudyOutput("model_agreement", "Model agreement: reduced vs Exudyn", (tab,), (figure,), notes,
                      time.perf_counter() - t0, {"max_distance_percent": max(finite) if finite else None,
                                                 "agree": agree, "designs": len(rows)})
    return write_output(out, out_dir)
