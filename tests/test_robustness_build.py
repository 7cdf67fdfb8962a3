"""The build sheet's "Tolerances that matter" (issue 24 item 4): absent without an uncertainty, the
ranking from the total Sobol indices, and a bisected tolerance that really is the loosest that keeps
P95 within 1.5 x the nominal E on its fixed sample. Cost: about 3-6 s (a few hundred robots at
resolution 2.5 mm), the sheet without uncertainty well under 1 s.
"""

from __future__ import annotations

import json
from dataclasses import replace

import pytest

import cr_design as cr
from cr_design.buildsheet.tolerances import BISECTION_SAMPLES, BISECTION_STEPS, LIMIT_FACTOR, tolerance_advice
from cr_design.cli import main
from cr_design.models import get_model
from cr_design.robustness import Tolerances, Uncertainty
from cr_design.robustness.run import robustness
from tests.conftest import DESIGNS


@pytest.fixture
def optimum(tmp_path):
    """The certified frictionless optimum of the plain circle with rigid 3 mm discs (E 0.30 %)."""
    obj = json.loads((DESIGNS / "table2_circle.json").read_text())
    obj.update(segments_mm=[35, 10, 35, 35, 30, 35], winding_mm=34.0)
    obj["discs"]["rigid"] = True
    path = tmp_path / "optimum.json"
    path.write_text(json.dumps(obj))
    return path


def test_sheet_without_uncertainty_has_no_tolerance_section(tmp_path, capsys):
    assert main(["build", str(DESIGNS / "table2_circle.json"), "--out", str(tmp_path / "b")]) == 0
    assert "Tolerances that matter" not in (tmp_path / "b" / "build_sheet.md").read_text()
    assert "tolerances:" not in capsys.readouterr().out


def test_bisected_tolerance_is_the_loosest_that_keeps_p95(optimum):
    design = cr.load_design(optimum)
    target = cr.make_target("circle", design.length_mm)
    unc = Uncertainty(tolerances=Tolerances(segment_mm=0.05, radius_mm=0.2))
    model = get_model("reduced", resolution_mm=2.5)
    advice = tolerance_advice(design, target, unc, model=model)
    assert [s.name for s in advice.ranking] == ["R", "d"] and advice.parameter == "R"
    assert advice.p95_percent > advice.limit_percent == pytest.approx(LIMIT_FACTOR * advice.nominal_E_percent)
    assert 0.0 < advice.needed < 0.2

    def p95(r_mm: float) -> float:
        u = replace(unc, tolerances=replace(unc.tolerances, radius_mm=r_mm))
        return robustness(design, target, u, BISECTION_SAMPLES, model=model, sensitivity_samples=0).statistics.p95

    step = 0.2 / 2**BISECTION_STEPS
    assert p95(advice.needed) <= advice.limit_percent < p95(advice.needed + step)


def test_build_writes_the_section(optimum, tmp_path, capsys):
    out = tmp_path / "b"
    assert main(["build", str(optimum), "--out", str(out), "--target", "circle", "--tolerance", "d=0.05,R=0.2"]) == 0
    sheet = (out / "build_sheet.md").read_text()
    assert "## Tolerances that matter" in sheet and "| R |" in sheet and "hold it to +-" in sheet
    assert "most important R" in capsys.readouterr().out


def test_build_tolerances_need_a_target(optimum, tmp_path, capsys):
    assert main(["build", str(optimum), "--out", str(tmp_path / "b"), "--tolerance", "R=0.2"]) == 2
    err = capsys.readouterr().err
    assert "--target" in err and err.count("\n") == 1
