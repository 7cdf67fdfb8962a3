"""``cr-design optimize --friction MU [--direction D]``: the fitness on the friction solve, design.json
carries tendon.friction_coefficient, and ``simulate`` recomputes the reported E; bad input."""

from __future__ import annotations

import json

import pytest

from cr_design.cli import main
from cr_design.io import load_design
from cr_design.optimize import study_problem
from cr_design.optimize.problem import problem_from_dict

SMALL = ["--generations", "2", "--population", "4", "--workers", "1", "--no-progress", "--d-grid", "10:50:10"]


@pytest.mark.parametrize("direction", ["wind", "release"])
def test_friction_run_writes_a_design_that_simulate_agrees_with(tmp_path, capsys, direction):
    out = tmp_path / "run"
    assert main(["optimize", "--target", "circle", "--study", "plain", "--friction", "0.2", "--direction", direction,
                 "--w-grid", "20:60:2", "--out", str(out)] + SMALL) == 0
    rep = json.loads((out / "report.json").read_text())
    d = load_design(out / "design.json")
    assert d.tendon.friction_coefficient == 0.2
    assert rep["problem"]["friction_coefficient"] == 0.2 and rep["problem"]["direction"] == direction
    shape_json = tmp_path / "shape.json"
    capsys.readouterr()
    assert main(["simulate", str(out / "design.json"), "--target", "circle", "--direction", direction,
                 "--json", str(shape_json)]) == 0
    assert json.loads(shape_json.read_text())["E_percent"] == pytest.approx(rep["E_percent"], rel=1e-6)
    # the same design without friction scores differently: the fitness saw the friction equilibrium
    obj = json.loads((out / "design.json").read_text())
    obj.pop("tendon")
    (tmp_path / "free.json").write_text(json.dumps(obj))
    assert main(["simulate", str(tmp_path / "free.json"), "--target", "circle", "--json", str(shape_json)]) == 0
    assert json.loads(shape_json.read_text())["E_percent"] != pytest.approx(rep["E_percent"], rel=1e-3)


def test_problem_round_trip_keeps_friction():
    p = study_problem("plain", "circle", friction_coefficient=0.3, direction="release")
    q = problem_from_dict(json.loads(json.dumps(p.to_dict())))
    assert (q.friction_coefficient, q.direction) == (0.3, "release")
    assert q.base_design([1] * 6).tendon.friction_coefficient == 0.3
    assert "friction_coefficient" not in study_problem("plain", "circle").to_dict()  # old checkpoints unchanged


@pytest.mark.parametrize("args, message", [
    (["--friction", "1.5"], "--friction: must be in 0..1, got 1.5"),
    (["--friction", "-0.1"], "--friction"),
    (["--friction", "0.2", "--direction", "up"], "--direction: expected one of wind, release, got 'up'"),
])
def test_bad_friction_input_is_one_line_and_exit_2(tmp_path, capsys, args, message):
    out = tmp_path / "run"
    try:
        code = main(["optimize", "--target", "circle", "--out", str(out)] + args + SMALL)
    except SystemExit as exc:
        code = exc.code
    assert code == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1 and "Traceback" not in err
    assert not out.exists()
