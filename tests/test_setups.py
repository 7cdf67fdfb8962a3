"""Setups (R and target parameters): specs, designs, files, the command line and the shipped file."""

from __future__ import annotations

import json
import math

import pytest

from cr_design import io
from cr_design.cli import main
from cr_design.design import tendon_path_straight_mm
from cr_design.errors import InputError
from cr_design.setups import DEFAULT, Setup, setup_from_dict
from tests.conftest import DESIGNS

SETUP = Setup.create("test", 11.0, {"circle": {"turn_deg": 200.0}, "hf": {"c1": 0.2, "waves": 0.6}})


@pytest.mark.parametrize(("spec", "expected"), [
    ("circle", "circle:turn_deg=200"),
    ("circle:turn_deg=150", "circle:turn_deg=150"),           # a parameter in the spec wins
    ("hf:c2=0.4", "hf:c2=0.4,c1=0.2,waves=0.6"),
    ("lemniscate", "lemniscate"),                             # a family the setup leaves alone
    ("inchworm:b=0.3", "inchworm:b=0.3"),
    ("csv:points.csv", "csv:points.csv"),
])
def test_target_spec_fills_in_what_the_spec_leaves_out(spec, expected):
    assert SETUP.target_spec(spec) == expected
    assert DEFAULT.target_spec(spec) == spec


def test_apply_plain_design_keeps_the_winding():
    d = io.load_design(DESIGNS / "table2_circle.json")
    moved = SETUP.apply(d)
    assert moved.discs.radius_mm == 11.0 and moved.winding_mm == d.winding_mm
    assert moved.segments_mm == d.segments_mm and moved.discs.thickness_mm == d.discs.thickness_mm


@pytest.mark.parametrize("name", ["table3_hf", "table4_b03"])
def test_apply_crossing_design_keeps_the_paper_winding(name):
    """The paper's winding is w L / l0; l0 grows with R where the tendon crosses the rod (closed form)."""
    d = io.load_design(DESIGNS / f"{name}.json")
    paper_w = d.winding_mm * d.length_mm / d.tendon_length_mm
    moved = SETUP.apply(d)
    l0 = tendon_path_straight_mm(d.segments_mm, d.crossings, 11.0)
    assert moved.tendon_length_mm == pytest.approx(l0)
    assert moved.winding_mm * moved.length_mm / l0 == pytest.approx(paper_w, rel=1e-12)
    assert moved.winding_mm > d.winding_mm  # a longer crossing path at a larger R


def test_file_round_trip(tmp_path):
    s = Setup.create("x", 9.5, {"sine": {"ratio": 0.15}}, {"radius_mm": 0.2, "sine.ratio": 0.01}, "a note")
    io.save_setup(tmp_path / "s.json", s)
    back = io.load_setup(tmp_path / "s.json")
    assert back == s and hash(back) == hash(s)
    assert setup_from_dict(s.to_dict()) == s


@pytest.mark.parametrize(("obj", "message"), [
    ({"schema_version": 1}, "radius_mm is required"),
    ({"schema_version": 2, "radius_mm": 10}, "schema_version must be 1"),
    ({"schema_version": 1, "radius_mm": -1}, "radius_mm: must be > 0"),
    ({"schema_version": 1, "radius_mm": "ten"}, "radius_mm: expected a finite number"),
    ({"schema_version": 1, "radius_mm": 10, "colour": 1}, "unknown field 'colour'"),
    ({"schema_version": 1, "radius_mm": 10, "targets": {"spiral": {}}}, "unknown family 'spiral'"),
    ({"schema_version": 1, "radius_mm": 10, "targets": {"circle": {"radius": 3}}}, "targets.circle: unknown parameter"),
    ({"schema_version": 1, "radius_mm": 10, "targets": {"hf": {"waves": 9}}}, r"targets.hf.waves: must be in \[0.05, 2\]"),
    ({"schema_version": 1, "radius_mm": 10, "targets": {"circle": 180}}, "targets.circle: expected an object"),
    ({"schema_version": 1, "radius_mm": 10, "uncertainty": {"radius_mm": -1}}, "uncertainty.radius_mm: must be >= 0"),
    ([1, 2], "expected a JSON object"),
])
def test_bad_setup_names_the_field(obj, message):
    with pytest.raises(InputError, match=message):
        setup_from_dict(obj)


@pytest.fixture
def bad_setup(tmp_path):
    p = tmp_path / "bad.json"
    p.write_text(json.dumps({"schema_version": 1, "radius_mm": 0}))
    return p


@pytest.mark.parametrize("argv", [
    ["simulate", str(DESIGNS / "table2_circle.json"), "--setup", "{bad}"],
    ["optimize", "--target", "circle", "--setup", "{bad}", "--out", "{tmp}/run"],
    ["reproduce", "--quick", "--only", "table2", "--setup", "{bad}", "--out", "{tmp}/rep"],
    ["simulate", str(DESIGNS / "table2_circle.json"), "--setup", "{tmp}/missing.json"],
])
def test_cli_bad_setup_is_one_line_exit_2(argv, bad_setup, tmp_path, capsys):
    argv = [a.replace("{bad}", str(bad_setup)).replace("{tmp}", str(tmp_path)) for a in argv]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "--setup" in err, err
    assert not (tmp_path / "run").exists() and not (tmp_path / "rep").exists()  # nothing written


def test_shipped_setup_loads_and_fits_better_than_the_defaults():
    """data/setups/paper_inferred.json: the paper's circle and sine designs at the paper's windings fit
    their inferred targets better than the library targets at R = 10 mm (the study's finding)."""
    from cr_design.studies.paper_data import published
    from cr_design.studies.scoring import evaluate

    shipped = io.load_setup(io.data_path("setups", "paper_inferred.json"))
    assert shipped.name == "paper_inferred" and 5.0 < shipped.radius_mm < 15.0
    assert {"radius_mm", "circle.turn_deg", "hf.waves"} <= set(dict(shipped.uncertainty))
    default = {p.key: p for p in published()}
    for p in published(shipped):
        if p.key in ("table2_circle", "table3_sine"):
            e_inf = evaluate(p.design, p.target, p.points).E_percent
            e_def = evaluate(default[p.key].design, default[p.key].target, p.points).E_percent
            assert e_inf < 0.7 * e_def, (p.key, e_inf, e_def)


def test_simulate_with_setup_scores_the_moved_design(tmp_path):
    """`simulate --setup` = the design under Setup.apply scored against Setup.target_spec."""
    from cr_design.models import simulate
    from cr_design.studies.scoring import error_against

    path = tmp_path / "s.json"
    io.save_setup(path, SETUP)
    out = tmp_path / "e.json"
    assert main(["simulate", str(DESIGNS / "table3_hf.json"), "--setup", str(path), "--target", "hf",
                 "--points", "9", "--json", str(out)]) == 0
    doc = json.loads(out.read_text())
    design = SETUP.apply(io.load_design(DESIGNS / "table3_hf.json"))
    e, _ = error_against(simulate(design), "hf:c1=0.2,waves=0.6", 9)
    assert doc["target"] == "hf:c1=0.2,waves=0.6" and doc["winding_mm"] == pytest.approx(design.winding_mm)
    assert doc["E_percent"] == pytest.approx(e, rel=1e-6) and math.isfinite(e)


def test_reproduce_under_a_setup(tmp_path):
    """`reproduce --setup`: the paper's designs get the setup's R and targets, our designs are optimized
    with that R, and the run records the setup."""
    from cr_design.studies.paper_data import published
    from cr_design.studies.scoring import evaluate

    path = tmp_path / "s.json"
    setup = Setup.create("t", 11.0, {"circle": {"turn_deg": 170.0}})
    io.save_setup(path, setup)
    out = tmp_path / "rep"
    assert main(["reproduce", "--quick", "--only", "table2", "--setup", str(path), "--out", str(out),
                 "--workers", "1"]) == 0
    t = json.loads((out / "tables" / "table2.json").read_text())
    col = {c: i for i, c in enumerate(t["columns"])}
    circle = next(p for p in published(setup) if p.key == "table2_circle")
    assert circle.target == "circle:turn_deg=170" and circle.design.discs.radius_mm == 11.0
    assert t["rows"][0][col["paper design E reduced (%)"]] == pytest.approx(
        evaluate(circle.design, circle.target, 6).E_percent, rel=1e-9)
    assert io.load_design(out / "designs" / "table2_circle.json").discs.radius_mm == 11.0
    assert json.loads((out / "reproduce.json").read_text())["setup"]["radius_mm"] == 11.0
