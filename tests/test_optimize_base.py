"""``optimize --base-design FILE --gravity``: the optimized robot is the one that will be built
(its rod, discs and tendon) and is designed under its weight; the reported E is what
``simulate --gravity`` gives for the saved design."""

from __future__ import annotations

import json

import pytest

from cr_design.cli import main
from cr_design.design import Discs, Rod
from cr_design.io import load_design
from cr_design.optimize import study_problem
from cr_design.optimize.problem import problem_from_dict

SMALL = ["--generations", "2", "--population", "6", "--workers", "1", "--no-progress"]
#: A soft rod with heavy discs: gravity changes its shape by millimetres.
BASE = {"schema_version": 1, "segments_mm": [90, 90], "winding_mm": 0,
        "rod": {"diameter_mm": 4.0, "youngs_modulus_MPa": 8.0, "density_g_cm3": 1.3},
        "discs": {"radius_mm": 9.0, "thickness_mm": 4.0, "mass_g": 2.0}}


def _scored_E(tmp_path, design_path, spec, gravity: bool) -> float:
    out = tmp_path / f"scored{int(gravity)}.json"
    argv = ["simulate", str(design_path), "--target", spec, "--points", "6", "--json", str(out)]
    assert main(argv + (["--gravity"] if gravity else [])) == 0
    return json.loads(out.read_text())["E_percent"]


def test_base_design_and_gravity_shape_the_optimized_design(tmp_path, write_json, capsys):
    base = write_json(BASE, "base.json")
    out = tmp_path / "run"
    assert main(["optimize", "--target", "circle", "--study", "plain", "--seed", "2", "--base-design", str(base),
                 "--gravity", "--out", str(out)] + SMALL) == 0
    d = load_design(out / "design.json")
    assert d.rod == Rod(4.0, 8.0, 1.3) and d.discs == Discs(9.0, 4.0, 2.0)
    assert d.length_mm == 180.0 and d.n_segments == 6  # the study's segments, not the base's
    rep = json.loads((out / "report.json").read_text())
    assert rep["problem"]["gravity"] is True and rep["problem"]["discs"]["mass_g"] == 2.0
    with_g = _scored_E(tmp_path, out / "design.json", "circle", gravity=True)
    assert with_g == pytest.approx(rep["E_percent"], rel=1e-6, abs=1e-9)
    assert abs(_scored_E(tmp_path, out / "design.json", "circle", gravity=False) - with_g) > 0.05  # gravity mattered


def test_radius_overrides_the_base_design(tmp_path, write_json):
    base = write_json(BASE, "base.json")
    out = tmp_path / "run"
    assert main(["optimize", "--target", "circle", "--study", "plain", "--base-design", str(base), "--radius", "11",
                 "--out", str(out)] + SMALL) == 0
    d = load_design(out / "design.json")
    assert d.discs == Discs(11.0, 4.0, 2.0) and d.rod.youngs_modulus_MPa == 8.0


@pytest.mark.parametrize("gravity", [False, True])
def test_problem_round_trip_keeps_the_hardware(gravity):
    p = study_problem("penetration-2", "inchworm:b=0.606", rod=Rod(youngs_modulus_MPa=5.0),
                      disc_template=Discs(mass_g=1.5, thickness_mm=4.0, rigid=True), radius_mm=12.0, gravity=gravity)
    q = problem_from_dict(json.loads(json.dumps(p.to_dict())))
    assert q == p and q.discs == Discs(12.0, 4.0, 1.5, rigid=True) and q.model_options == ({"gravity": True} if gravity else {})


def test_bad_base_design_is_one_line(tmp_path, write_json, capsys):
    bad = write_json({"schema_version": 1, "segments_mm": [90, 90], "rod": {"youngs_modulus_MPa": -1}}, "bad.json")
    code = main(["optimize", "--target", "circle", "--base-design", str(bad), "--out", str(tmp_path / "r")] + SMALL)
    err = capsys.readouterr().err
    assert code == 2 and "youngs_modulus_MPa" in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "r").exists()
