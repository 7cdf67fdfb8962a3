"""`cr-design reproduce --quick` end to end: every study once (module fixture), then its outputs.

The quick run costs most of this file's time; every check below reads its outputs.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from cr_design.cli import main
from cr_design.studies import DEFAULT_STUDIES, ON_REQUEST

TARGETS = ("circle", "clothoid", "lemniscate", "two-half-circles", "sine", "hf",
           "inchworm b=0.912", "inchworm b=0.606", "inchworm b=0.3")
TABLE_TARGETS = {2: TARGETS[:3], 3: TARGETS[3:6], 4: TARGETS[6:]}
E_COLUMNS = ("E reduced (%)", "E Exudyn (%)", "paper design E reduced (%)", "paper design E Exudyn (%)")
FIGURES = ("fig7", "fig8", "fig9", "fig10", "fig11", "fig12", "model_agreement", "convergence", "gait_poses",
           "shape_family", "fig_two_crossings", "paper_setup_profile", "paper_setup_errors")


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory):
    """One `cr-design reproduce --quick` into a fresh folder (two processes: gait and sim_to_real in
    the second); returns (exit code, folder)."""
    out = tmp_path_factory.mktemp("reproduce") / "out"
    code = main(["reproduce", "--quick", "--out", str(out), "--workers", "2"])
    return code, out


def _table(out: Path, key: str) -> dict:
    return json.loads((out / "tables" / f"{key}.json").read_text())


def test_quick_run_succeeds_with_every_study(quick_run):
    code, out = quick_run
    meta = json.loads((out / "reproduce.json").read_text())
    assert meta["failed"] == [], meta["studies"]
    assert code == 0
    assert set(DEFAULT_STUDIES) <= set(meta["studies"])
    assert not set(ON_REQUEST) & set(meta["studies"])  # run only with --only
    assert meta["quick"] is True


@pytest.mark.parametrize("table", [2, 3, 4])
def test_table_has_one_row_per_target_with_finite_errors(quick_run, table):
    _, out = quick_run
    t = _table(out, f"table{table}")
    assert [r[0] for r in t["rows"]] == list(TABLE_TARGETS[table])
    col = {c: i for i, c in enumerate(t["columns"])}
    for row in t["rows"]:
        for name in E_COLUMNS:
            v = row[col[name]]
            assert isinstance(v, float) and math.isfinite(v) and 0.0 <= v < 100.0, (row[0], name, v)
        assert math.isfinite(row[col["paper bound (%)"]])
        d = row[col["d_1..d_N (mm)"]]
        assert sum(d) == pytest.approx(180.0 if table < 4 else 150.0, abs=1e-9)
        assert all(v % 5 == 0 for v in d)  # on the 5 mm grid


@pytest.mark.parametrize("table", [2, 3, 4])
def test_both_models_score_the_same_design_alike(quick_run, table):
    """Reduced and Exudyn E of one design differ by far less than E itself (models agree)."""
    _, out = quick_run
    t = _table(out, f"table{table}")
    col = {c: i for i, c in enumerate(t["columns"])}
    for row in t["rows"]:
        assert abs(row[col["E reduced (%)"]] - row[col["E Exudyn (%)"]]) < 0.5, row[0]
        assert abs(row[col["paper design E reduced (%)"]] - row[col["paper design E Exudyn (%)"]]) < 0.5, row[0]


def test_reported_E_recomputes_from_saved_design(quick_run):
    """The E in Table 2 is what `simulate` + the error measure give for designs/<key>.json."""
    from cr_design.io import load_design
    from cr_design.studies.scoring import error_against
    from cr_design.models import simulate

    _, out = quick_run
    t = _table(out, "table2")
    col = {c: i for i, c in enumerate(t["columns"])}
    design = load_design(out / "designs" / "table2_circle.json")
    e, _ = error_against(simulate(design), "circle", 6)
    assert e == pytest.approx(t["rows"][0][col["E reduced (%)"]], rel=1e-6, abs=1e-6)


def test_summary_lists_all_nine_targets(quick_run):
    _, out = quick_run
    rows = _table(out, "summary")["rows"]
    assert [r[0] for r in rows] == list(TARGETS)
    for r in rows:
        assert all(isinstance(v, float) and math.isfinite(v) for v in r[2:6] + r[7:9]), r  # r[6]: at the optimum


def test_summary_shows_the_grid_optimum_and_the_gap(quick_run):
    """Each target's certified grid optimum and our E's gap to it, as in its table; no GA E is below it."""
    _, out = quick_run
    t = _table(out, "summary")
    col = {c: i for i, c in enumerate(t["columns"])}
    for r in t["rows"]:
        ours, opt, gap = r[col["ours, reduced (%)"]], r[col["grid optimum, reduced (%)"]], r[col["gap to the optimum (% of it)"]]
        assert ours >= opt * (1 - 1e-6) and gap == pytest.approx(100 * (ours - opt) / opt, rel=1e-9, abs=1e-9)


def test_summary_says_whether_each_target_is_at_the_grid_optimum(quick_run):
    """'at the grid optimum' is 'yes' where the gap is rounding only, else 'no, N % above'; quick mode's
    GA and polish (seed 0) reach the certified optimum of all nine published problems (pinned: at
    the polish's old cap of 2x the GA's solves, 0 of 9 without the polish and 4 of 9 with it)."""
    _, out = quick_run
    t = _table(out, "summary")
    col = {c: i for i, c in enumerate(t["columns"])}
    for r in t["rows"]:
        gap = r[col["gap to the optimum (% of it)"]]
        assert r[col["at the grid optimum"]] == ("yes" if gap < 1e-3 else f"no, {gap:.1f} % above"), r[0]
    assert [r[0] for r in t["rows"] if r[col["at the grid optimum"]] != "yes"] == []


def test_at_optimum_words():
    from cr_design.reproduce import at_optimum

    assert (at_optimum(None), at_optimum(0.0), at_optimum(-1e-9), at_optimum(42.123)) == (
        "-", "yes", "yes", "no, 42.1 % above")


def test_summary_has_the_constant_curvature_baseline(quick_run):
    """The best single arc: exact for the half circle, worse than the paper's design on the S-curves."""
    _, out = quick_run
    t = _table(out, "summary")
    col = {c: i for i, c in enumerate(t["columns"])}
    arc = {r[0]: r[col["constant curvature (%)"]] for r in t["rows"]}
    assert arc["circle"] < 1e-4
    assert all(arc[k] > 5.0 for k in ("two-half-circles", "sine", "inchworm b=0.606"))


def test_paper_setup_table_has_the_nine_published_designs(quick_run):
    """tables/paper_setup.csv: one row per published design; the inferred setup fits them better overall,
    and its file is written and loads."""
    import csv

    from cr_design.io import load_setup

    _, out = quick_run
    with open(out / "tables" / "paper_setup.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert [r["design"] for r in rows] == [
        "table2_circle", "table2_clothoid", "table2_lemniscate", "table3_two_half_circles", "table3_sine",
        "table3_hf", "table4_b0912", "table4_b0606", "table4_b03"]
    e_def = [float(r["E defaults, paper w (%)"]) for r in rows]
    e_inf = [float(r["E inferred, paper w (%)"]) for r in rows]
    e_best = [float(r["E inferred, best w (%)"]) for r in rows]
    assert all(math.isfinite(v) for v in e_def + e_inf + e_best)
    assert sum(v * v for v in e_inf) < 0.5 * sum(v * v for v in e_def)
    assert all(b <= i + 1e-3 for b, i in zip(e_best, e_inf))  # the paper's winding is on the grid (to 1e-3 mm)
    setup = load_setup(out / "setups" / "paper_inferred.json")
    assert float(rows[0]["R (mm)"]) == pytest.approx(setup.radius_mm)
    ours = _table(out, "paper_setup_ours")["rows"]
    assert len(ours) == 9 and all(math.isfinite(r[4]) for r in ours)


@pytest.mark.parametrize("key", FIGURES)
@pytest.mark.parametrize("ext", ["png", "pdf"])
def test_figure_files_exist_and_are_not_empty(quick_run, key, ext):
    _, out = quick_run
    f = out / "figures" / f"{key}.{ext}"
    assert f.is_file() and f.stat().st_size > 2000, f
    head = f.read_bytes()[:8]
    assert head.startswith(b"\x89PNG") if ext == "png" else head.startswith(b"%PDF")


def test_pdf_is_vector(quick_run):
    """The shape figure's PDF draws paths, not one embedded raster image."""
    _, out = quick_run
    pdf = (out / "figures" / "fig7.pdf").read_bytes()
    assert b"/Subtype /Image" not in pdf


def test_gait_animation_has_frames(quick_run):
    from PIL import Image

    _, out = quick_run
    gif = out / "figures" / "gait.gif"
    with Image.open(gif) as im:
        assert im.format == "GIF" and im.n_frames >= 10


def test_two_crossing_designs_place_two_crossings(quick_run):
    """The beyond-the-paper study: a row per penetration (i) target, two distinct crossings, finite E,
    and the design file that `simulate` reproduces."""
    from cr_design.io import load_design
    from cr_design.models import simulate
    from cr_design.studies.scoring import error_against

    _, out = quick_run
    t = _table(out, "two_crossings")
    col = {c: i for i, c in enumerate(t["columns"])}
    assert [r[0] for r in t["rows"]] == [*TABLE_TARGETS[3], "hf:waves=1"]
    assert [r[col["inflections"]] for r in t["rows"]] == [1, 1, 1, 2]
    for r in t["rows"]:
        j = r[col["j"]]
        assert len(j) == 2 and 1 <= j[0] < j[1] <= 6, r
        assert all(math.isfinite(r[col[c]]) for c in ("E reduced (%)", "E Exudyn (%)"))
        assert abs(r[col["E reduced (%)"]] - r[col["E Exudyn (%)"]]) < 0.5, r[0]
    assert all(math.isfinite(r[col["one crossing: E reduced (%)"]]) for r in t["rows"][:3])
    assert t["rows"][3][col["one crossing: E reduced (%)"]] is None  # not one of the paper's targets
    design = load_design(out / "designs" / "table3_hf_two_crossings.json")
    assert len(design.crossings) == 2
    e, _ = error_against(simulate(design), "hf", 9)
    assert e == pytest.approx(t["rows"][2][col["E reduced (%)"]], rel=1e-6, abs=1e-6)


def test_gait_table_has_three_poses(quick_run):
    _, out = quick_run
    t = _table(out, "gait")
    assert [r[1] for r in t["rows"]] == ["inchworm:b=0.912", "inchworm:b=0.606", "inchworm:b=0.3"]
    windings = [r[2] for r in t["rows"]]
    assert windings == sorted(windings)  # a monotone gait: the winding grows pose by pose
    for r in t["rows"]:
        assert all(math.isfinite(v) for v in r[3:9]), r


def test_model_agreement_rows_for_every_design(quick_run):
    _, out = quick_run
    t = _table(out, "model_agreement")
    assert len(t["rows"]) == 18
    for r in t["rows"]:
        assert math.isfinite(r[2]) and r[2] < 1.0, r  # centreline distance, % of L


def test_report_embeds_tables_and_figures(quick_run):
    _, out = quick_run
    md = (out / "report.md").read_text()
    page = (out / "report.html").read_text()
    for target in TARGETS:
        assert f"| {target} |" in md
        assert f"<td>{target}</td>" in page
    for key in FIGURES:
        assert f"(figures/{key}.png)" in md and f"figures/{key}.pdf" in md
    assert page.count("data:image/png;base64,") >= len(FIGURES)
    assert "data:image/gif;base64," in page


def test_existing_report_is_not_overwritten_without_force(quick_run, capsys):
    _, out = quick_run
    before = (out / "report.md").read_bytes()
    code = main(["reproduce", "--quick", "--out", str(out), "--only", "table2"])
    assert code == 2
    err = capsys.readouterr().err
    assert err.startswith("cr-design: error: --out:") and "--force" in err and len(err.strip().splitlines()) == 1
    assert (out / "report.md").read_bytes() == before


def test_thin_study_script_reuses_the_run_results(quick_run):
    """studies/table2.py main(out_dir, quick=True) on the run's folder reads its cached designs."""
    import importlib.util

    _, out = quick_run
    before = _table(out, "table2")["rows"]
    path = Path(__file__).resolve().parents[1] / "studies" / "table2.py"
    spec = importlib.util.spec_from_file_location("study_table2", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    result = module.main(out, quick=True)
    assert result.name == "table2"
    assert _table(out, "table2")["rows"] == before
