"""Beyond the paper: the penetration (i) targets with a second crossing.

With a frictionless tendon the rod bends toward the side the tendon runs on, so its curvature
changes sign only in a crossing segment. The paper's penetration (i) study allows one crossing;
its targets reverse curvature once. This study runs the same optimization with two free crossings
(``--crossings free:2``) for the three targets and for one more, h_f over a full wavelength
(``hf:waves=1``, two inflections: a curve no one-crossing design can follow), and shows each
two-crossing design next to our one-crossing design (Table 3) and the paper's bound.
"""

from __future__ import annotations

import time
from pathlib import Path

from cr_design.setups import Setup
from cr_design.studies.common import StudyOutput, Table, write_figure, write_output
from cr_design.studies.paper_data import published_for_table
from cr_design.studies.presets import Purpose, Settings
from cr_design.studies.records import best_run, optimized_runs
from cr_design.studies.scoring import evaluate
from cr_design.studies.tables import paper_winding_mm, target_results

COLUMNS = (
    "target", "inflections", "seed", "j", "w (mm)", "w, paper's convention (mm)", "d_1..d_N (mm)",
    "E reduced (%)", "E Exudyn (%)", "one crossing: j", "one crossing: E reduced (%)", "paper bound (%)",
)
FORMATS = ("s", "d", "d", "g", ".4g", ".4g", "g", ".2f", ".2f", "g", ".2f", "g")

#: The extra target of this study: h_f over one full wavelength (two inflections).
FULL_WAVE = ("table3_hf_full_wave", "hf:waves=1")


def run(out_dir: str | Path, quick: bool = False, workers: int | None = None,
        setup: Setup | None = None) -> StudyOutput:
    """Optimize the penetration (i) targets with two free crossings; table and shape figure."""
    from cr_design.plotting.report import ShapePanel, plot_shape_panels
    from cr_design.studies.figures import design_text, fmt_E
    from cr_design.targets import make_target

    t0 = time.perf_counter()
    settings = Settings(quick=quick, workers=workers, setup=setup)
    one = {r.published.key: r for r in target_results(3, settings, out_dir)}
    rows, panels, data, walls = [], [], {}, []
    pubs = published_for_table(3, settings.setup)
    cases = [(p.key, p.target, p.label, p.sim_bound_E_percent) for p in pubs]
    full = settings.setup.target_spec(FULL_WAVE[1]) if settings.setup is not None else FULL_WAVE[1]
    cases.append((FULL_WAVE[0], full, full, None))
    study, m = pubs[0].study, pubs[0].points
    for name, spec, label, bound in cases:
        key = f"{name}_two_crossings"
        runs = optimized_runs(key, spec, study, settings, out_dir, purpose=Purpose.CROSSINGS, crossings="free",
                              free_crossings=2)
        ours = best_run(runs, out_dir, key)
        walls.append(sum(x.wall_s for x in runs))
        red, exu = evaluate(ours.design, spec, m, "reduced"), evaluate(ours.design, spec, m, "exudyn")
        single = one.get(name)
        d = ours.design
        target = make_target(spec, d.length_mm)
        n_infl = len(target.inflection_arclengths())
        rows.append((label, n_infl, ours.seed, list(d.crossings), d.winding_mm, paper_winding_mm(d),
                     list(d.segments_mm), red.E_percent, exu.E_percent,
                     list(single.ours.design.crossings) if single else None,
                     single.ours_reduced.E_percent if single else None, bound))
        panels.append(ShapePanel(
            f"{label}: two crossings", target, red.shape, exu.shape, m,
            f"E {fmt_E(red.E_percent)} (Exudyn {fmt_E(exu.E_percent)})\n{design_text(d)}"))
        data[name] = {"target": spec, "E_reduced_percent": red.E_percent, "E_exudyn_percent": exu.E_percent,
                      "one_crossing_E_reduced_percent": single.ours_reduced.E_percent if single else None,
                      "crossings": list(d.crossings), "E_per_seed_percent": [x.E_percent for x in runs]}
    table = Table(
        "two_crossings", "Penetration (i) targets with two free crossings (beyond the paper)", COLUMNS,
        tuple(rows), FORMATS,
        note="Same study as Table 3 (L = 180 mm, N = 6, M = 9, d 5..50/5, w 1..75/1) but two crossing segments "
             "placed by the optimizer; 'one crossing' is our Table 3 design. hf:waves=1 (h_f over a full "
             "wavelength, two inflections) is not one of the paper's targets. The search has exactly two crossings, so "
             "it does not contain the one-crossing designs: a target with one inflection can come out worse.")
    fig = plot_shape_panels(panels, ncols=len(panels), title="Penetration (i) targets with two crossings")
    figure = write_figure(fig, out_dir, "fig_two_crossings",
                         "Penetration (i) targets optimized with two free crossings. Target dashed with its "
                         "representative points, reduced model with discs and tendon to scale, Exudyn dashed red; "
                         "diamonds mark inflection points.")
    notes = (f"Optimizer wall time per target {', '.join(f'{w:.0f} s' for w in walls)}; seeds "
             f"{', '.join(str(s) for s in settings.seeds)}.",
             "The rod bends toward the side its tendon runs on, so the curvature changes sign only inside a "
             "crossing segment: a target with two inflections (hf:waves=1) needs two crossings.")
    out = StudyOutput("two_crossings", "Beyond the paper: a second crossing", (table,), (figure,), notes,
                      time.perf_counter() - t0, data)
    return write_output(out, out_dir)
