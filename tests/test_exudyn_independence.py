"""The Exudyn check is independent and can disagree.

``start="straight"`` ramps from the straight rod and calls the reduced model not once (not even
with friction); its equilibria agree with the reduced model's to 0.1 % of L on a representative
four of the eighteen published cases (no crossing to two, gravity off and on;
``benchmarks/bench_exudyn.py`` measures all eighteen). The model never rejects its own converged
equilibrium for its distance to the reduced shape: ``verify`` does, with the verdict
``disagree`` (exit code 1) naming the distance and the limit.
"""

from __future__ import annotations

import json
from dataclasses import replace

import pytest

from cr_design.cli import main
from cr_design.design import Tendon
from cr_design.io import load_design
from cr_design.models import ReducedConfig, ReducedModel
from cr_design.models.exudyn.model import ExudynModel
from cr_design.verify import compare_shapes, verify
from tests.conftest import DESIGNS


def _no_reduced_model(monkeypatch) -> None:
    def refuse(*args, **kwargs):
        raise AssertionError("the reduced model was called")

    monkeypatch.setattr(ReducedModel, "solve", refuse)


@pytest.mark.parametrize("friction", [0.0, 0.2])
def test_a_straight_start_takes_nothing_from_the_reduced_model(monkeypatch, friction):
    d = load_design(DESIGNS / "table3_hf.json")
    d = replace(d, tendon=Tendon(friction))
    _no_reduced_model(monkeypatch)
    shape = ExudynModel(start="straight").solve(d)
    assert shape.converged, shape.message
    assert shape.info["start"] == "straight" and shape.info["reference"] == "none"
    assert "reference_ms" not in shape.info and "frictionless_start_ms" not in shape.info
    assert shape.tension_N > 0.0


@pytest.mark.parametrize("name, gravity", [("table2_circle", False), ("table3_sine", True),
                                           ("table4_b0912", True), ("table4_b03", False)])
def test_straight_starts_agree_with_the_reduced_model(name, gravity):
    d = load_design(DESIGNS / f"{name}.json")
    reduced = ReducedModel(ReducedConfig(gravity=gravity)).solve(d)
    straight = ExudynModel(gravity=gravity, start="straight").solve(d)
    assert reduced.converged and straight.converged, straight.message
    assert straight.info["load_steps"] > 2  # it really ramped (a warm start takes two)
    assert compare_shapes(reduced, straight).max_distance_percent <= 0.1


def _wrong_reduced_model(monkeypatch) -> None:
    """A reduced model that answers with its shape at a third of the winding."""
    solve = ReducedModel.solve

    def wrong(self, design, *args, **kwargs):
        shape = solve(self, design.with_winding(design.winding_mm / 3), *args, **kwargs)
        return replace(shape, design=design)

    monkeypatch.setattr(ReducedModel, "solve", wrong)


def test_verify_says_disagree_when_the_models_do(monkeypatch):
    d = load_design(DESIGNS / "table2_clothoid.json")
    assert verify(d, start="straight").agree  # the real models agree
    _wrong_reduced_model(monkeypatch)
    for start in ("straight", "reduced"):  # the warm start from a wrong shape still finds Exudyn's own equilibrium
        c = verify(d, start=start)
        assert c.reference.converged and c.other.converged, c.other.message
        assert not c.agree and c.max_distance_percent > 5.0
        assert c.verdict.startswith(f"disagree: largest centreline distance {c.max_distance_percent:.4f} % of L")
        assert "the limit 0.5 %" in c.verdict and "potential energy" in c.verdict
        assert c.info["start"] == start


def test_verify_cli_exit_1_on_disagree_with_a_straight_start(monkeypatch, capsys):
    _wrong_reduced_model(monkeypatch)
    code = main(["verify", str(DESIGNS / "table2_clothoid.json"), "--start", "straight"])
    out = capsys.readouterr().out
    assert code == 1
    assert "verdict       disagree: largest centreline distance" in out and "the limit 0.5 %" in out
    assert "exudyn        converged" in out


def test_simulate_cli_start_straight(capsys):
    code = main(["simulate", str(DESIGNS / "table2_clothoid.json"), "--model", "exudyn", "--start", "straight",
                 "--json", "-"])
    doc = json.loads(capsys.readouterr().out)
    assert code == 0 and doc["converged"] is True
    assert doc["info"]["start"] == "straight" and doc["info"]["reference"] == "none"


@pytest.mark.parametrize("argv, field", [
    (["--model", "exudyn", "--start", "bent"], "--start"),
    (["--start", "straight"], "--start"),  # the reduced model has no start
])
def test_simulate_cli_bad_start(argv, field, capsys):
    code = main(["simulate", str(DESIGNS / "table2_clothoid.json"), *argv])
    err = capsys.readouterr().err
    assert code == 2 and field in err and len(err.strip().splitlines()) == 1


def test_verify_cli_bad_start(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["verify", str(DESIGNS / "table2_clothoid.json"), "--start", "bent"])
    assert exc.value.code == 2 and "--start" in capsys.readouterr().err
