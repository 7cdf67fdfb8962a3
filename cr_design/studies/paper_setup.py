"""Study ``paper_setup``: the paper's unstated setup inferred from its nine published designs.

The paper does not state the guide offset R nor its targets' constants. This study fits one R
shared by all designs and each family's free parameters so that the nine published designs at
the paper's windings fit their targets best (`cr_design.studies.setup_fit`), writes the
result as a setup file (``setups/paper_inferred.json``, shipped as
``data/setups/paper_inferred.json``), reruns our optimizer under it, and tests, for the designs
that stay far above the paper's bound, the likeliest differences between the paper's model and
ours (an elastic tendon, the paper's one spring per segment with natural length (1 - w/L) d_n,
gravity in the bending plane). The disc thickness is not a parameter of our models.
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np

from cr_design import io
from cr_design.setups import Setup
from cr_design.studies.common import StudyOutput, Table, write_figure, write_output
from cr_design.studies.paper_data import STUDY_W_MAX_MM, published
from cr_design.studies.presets import Purpose, Settings
from cr_design.studies.records import best_run, optimized_runs
from cr_design.studies.scoring import evaluate
from cr_design.studies.setup_fit import FREE, fit_setup, profile_radius, published_cases
from cr_design.studies.tables import paper_winding_mm

COLUMNS = ("design", "target (inferred)", "R (mm)", "inferred parameters", "paper w, paper's convention (mm)",
           "E defaults, paper w (%)", "E inferred, paper w (%)", "E inferred, best w (%)",
           "best w, paper's convention (mm)", "paper bound (%)")
FORMATS = ("s", "s", ".4g", "s", "g", ".2f", ".2f", ".2f", "g", "g")
OURS_COLUMNS = ("target (inferred)", "j", "w (mm)", "d_1..d_N (mm)", "E ours (%)", "E paper's design, paper w (%)",
                "E paper's design, best w (%)", "paper bound (%)")
OURS_FORMATS = ("s", "g", ".4g", "g", ".2f", ".2f", ".2f", "g")
VARIANT_COLUMNS = ("design", "model variant", "E, paper w (%)", "E, best w (%)", "paper bound (%)", "closes the gap")
VARIANT_FORMATS = ("s", "s", ".2f", ".2f", "g", "s")
#: A design is "far above" its bound when E > FAR * bound under the inferred setup.
FAR = 1.5


def _shipped_setup() -> Setup | None:
    path = io.data_path("setups", "paper_inferred.json")
    return io.load_setup(path) if path.is_file() else None


def best_winding(design, spec: str, points: int, study: str, window_mm: float | None = None,
                 **config) -> tuple[float, float]:
    """(E %, w in the paper's convention) at the best winding of the study's grid (1 mm steps).

    ``window_mm``: search only the grid within this distance of the design's own winding (the
    quick run); ``config``: [`ReducedConfig`][cr_design.models.ReducedConfig] fields.
    """
    from cr_design.metrics import target_error
    from cr_design.models import ReducedConfig, ReducedModel
    from cr_design.targets import make_target

    L, l0 = design.length_mm, design.tendon_length_mm
    w_paper = np.arange(1.0, STUDY_W_MAX_MM[study] + 1.0)
    if window_mm is not None:
        w_paper = w_paper[np.abs(w_paper - design.winding_mm * L / l0) <= window_mm]
    target = make_target(spec, L)
    best = (math.nan, math.nan)
    for w, shape in zip(w_paper, ReducedModel(ReducedConfig(**config)).sweep(design, w_paper * l0 / L)):
        err = target_error(shape, target, points)
        if err is not None and not err.E_percent >= best[0]:
            best = (err.E_percent, float(w))
    return best


def _params_text(setup: Setup, family: str) -> str:
    unc = dict(setup.uncertainty)
    mine = setup.params(family)
    return ", ".join(f"{k} = {v:.4g} +- {unc.get(f'{family}.{k}', math.nan):.2g}" for k, v in mine.items()) or "-"


def _variants(pub, setup: Setup, window_mm: float | None) -> list[tuple[str, float, float]]:
    """(variant, E at the paper's winding, E at the best winding) of one design under ``setup``."""
    from cr_design.metrics import target_error
    from cr_design.models import simulate
    from cr_design.targets import make_target

    d, spec, m = setup.apply(pub.design), setup.target_spec(pub.target), pub.points
    L, w_paper = d.length_mm, paper_winding_mm(d)
    target = make_target(spec, L)
    n = d.n_segments
    cases = (
        ("ours: inextensible tendon, path l0 - w L / l0", d, {}),
        ("elastic tendon, k = 20 N/mm", d, {"tendon": "spring", "tendon_stiffness_N_mm": 20.0}),
        ("paper's tendon: a 20 N/mm spring per segment, natural length (1 - w/L) d_n",
         d.with_winding(w_paper + d.tendon_length_mm - L), {"tendon": "spring", "tendon_stiffness_N_mm": 20.0 / n}),
        ("gravity in the bending plane (-y)", d, {"gravity": True}),
    )
    out = []
    for name, design, cfg in cases:
        err = target_error(simulate(design, **cfg), target, m)
        e_best, _ = best_winding(d, spec, m, pub.study, window_mm, **cfg)
        out.append((name, err.E_percent if err is not None else math.nan, e_best))
    return out


def _figures(fit, profile, labels, series, bounds, out_dir):
    from cr_design.plotting.report import plot_error_bars
    from cr_design.plotting.setup import plot_radius_profile

    fig = plot_radius_profile([p[0] for p in profile], [p[1] for p in profile], fit.setup.radius_mm,
                              dict(fit.setup.uncertainty).get("radius_mm", math.nan))
    f1 = write_figure(fig, out_dir, "paper_setup_profile",
                     "Profile of the fit objective sum_i E_i^2 over the guide offset R (every family's parameters "
                     "refitted at each R); the inferred R with its one-sigma interval (Jacobian).")
    fig = plot_error_bars(labels, series, bounds, title="The paper's designs under the defaults and the inferred setup")
    f2 = write_figure(fig, out_dir, "paper_setup_errors",
                     "E of the paper's nine designs: at the paper's windings under our defaults (R = 10 mm, library "
                     "targets) and under the inferred setup, at their best winding under the inferred setup, and our "
                     "optimized design under the inferred setup; black lines: the paper's bounds.")
    return f1, f2


def run(out_dir: str | Path, quick: bool = False, workers: int | None = None, setup: Setup | None = None) -> StudyOutput:
    """Infer the setup, tabulate the nine designs under it, rerun the optimizer, test model variants.

    ``setup`` is ignored: this study infers its own (the full run starts from the defaults, the
    quick run from the shipped file with a few evaluations).
    """
    t0 = time.perf_counter()
    settings = Settings(quick=quick, workers=workers)
    pubs = published()
    cases = published_cases(pubs)
    start = _shipped_setup() if quick else None
    fit = fit_setup(cases, start=start, max_nfev=1 if quick else None)
    inferred = fit.setup
    io.save_setup(Path(out_dir) / "setups" / "paper_inferred.json", inferred)
    r = inferred.radius_mm
    sig_r = dict(inferred.uncertainty)["radius_mm"]
    radii = () if quick else np.linspace(max(r - 2.0, 4.5), r + 2.0, 13)  # quick: the fit point only
    radii = [v for v in radii if abs(v - r) > 1e-6]
    profile = sorted([(r, fit.objective, fit.E_percent), *profile_radius(cases, fit, radii)])
    window = 8.0 if quick else None

    rows, ours_rows, variant_rows, data = [], [], [], {}
    series = {"defaults, paper w": [], "inferred, paper w": [], "inferred, best w": [], "ours, inferred": []}
    for pub, e_fit in zip(pubs, fit.E_percent):
        spec, design, m = inferred.target_spec(pub.target), inferred.apply(pub.design), pub.points
        e_def = evaluate(pub.design, pub.target, m, "reduced").E_percent
        e_inf = evaluate(design, spec, m, "reduced").E_percent
        e_best, w_best = best_winding(design, spec, m, pub.study, window)
        fam = pub.target.partition(":")[0]
        rows.append((pub.key, spec, r, _params_text(inferred, fam), round(paper_winding_mm(design), 6),
                     e_def, e_inf, e_best, w_best, pub.sim_bound_E_percent))
        runs = optimized_runs(f"{pub.key}_inferred", spec, pub.study, settings, out_dir, seeds=(settings.seed,),
                              purpose=Purpose.SETUP, radius_mm=r)
        ours = best_run(runs, out_dir, f"{pub.key}_inferred")
        e_ours = evaluate(ours.design, spec, m, "reduced").E_percent
        d = ours.design
        ours_rows.append((spec, list(d.crossings), d.winding_mm, list(d.segments_mm), e_ours, e_inf, e_best,
                          pub.sim_bound_E_percent))
        for name, value in zip(series, (e_def, e_inf, e_best, e_ours)):
            series[name].append(value)
        bound = pub.sim_bound_E_percent
        if bound is not None and e_inf > FAR * bound:
            for name, e_w, e_b in _variants(pub, inferred, window):
                variant_rows.append((pub.key, name, e_w, e_b, bound, "yes" if e_w <= bound else "no"))
        data[pub.key] = {"target": spec, "E_defaults_percent": e_def, "E_inferred_percent": e_inf,
                         "E_inferred_best_w_percent": e_best, "best_w_paper_mm": w_best, "E_ours_inferred_percent": e_ours,
                         "bound_percent": bound}
    labels = [p.label for p in pubs]
    figures = _figures(fit, profile, labels, series, [p.sim_bound_E_percent for p in pubs], out_dir)
    tables = (
        Table("paper_setup", "The paper's nine designs under our defaults and under the inferred setup",
              COLUMNS, tuple(rows), FORMATS,
              note="w in the paper's convention (natural lengths scaled by 1 - w/L); a crossing design's winding in "
                   "tendon length follows l0(R). Best w: the study's grid (1 mm steps). Parameters +- one sigma "
                   "(Jacobian)."),
        Table("paper_setup_ours", "Our optimized designs under the inferred setup, next to the paper's",
              OURS_COLUMNS, tuple(ours_rows), OURS_FORMATS,
              note=f"The paper's study settings with R = {r:.4g} mm and the inferred targets; one optimizer seed "
                   f"({settings.seed})."),
        Table("paper_setup_variants", f"Model variants for the designs more than {FAR:g} x above their bound",
              VARIANT_COLUMNS, tuple(variant_rows), VARIANT_FORMATS,
              note="Under the inferred setup. A frictionless tendon of any length law reaches the same one-parameter "
                   "family of shapes, so E at the best winding is a floor for every tendon variant; only a change of "
                   "the shape family (gravity, the discs, the rod) can lower it. Disc thickness is not modelled."),
    )
    closed = sorted({row[0] for row in variant_rows if row[5] == "yes"})
    far = sorted({row[0] for row in variant_rows})
    notes = (
        f"Inferred setup: {inferred.describe()} (R = {r:.3f} +- {sig_r:.2g} mm); defaults: {Setup().describe()} "
        "with the library's target constants (NOTES.md).",
        f"Fit: scipy.optimize.least_squares over the nine designs' representative points (sum of squares = sum_i "
        f"E_i^2), {fit.evaluations} model solves, objective {fit.objective:.4g} %^2; {fit.message}"
        + (" Quick run: the shipped data/setups/paper_inferred.json evaluated once (no iterations), best w within "
           "8 mm of the paper's, a few GA generations with w as a gene." if quick else ""),
        (f"Far above their bound under the inferred setup: {', '.join(far)}; closed by a tested variant at the "
         f"paper's winding: {', '.join(closed) or 'none'}." if far else "No design stays far above its bound."),
    )
    data["setup"] = inferred.to_dict()
    data["profile"] = [{"radius_mm": p[0], "objective": p[1]} for p in profile]
    out = StudyOutput("paper_setup", "The paper's setup, inferred from its nine designs", tables, figures, notes,
                      time.perf_counter() - t0, data)
    return write_output(out, out_dir)
