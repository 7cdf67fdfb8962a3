"""``cr-design simulate`` with friction: --direction, segment_tensions_N, the reversing sweep syntax,
the hysteresis plot, bad input."""

from __future__ import annotations

import json

import numpy as np
import pytest

from cr_design.cli import main
from cr_design.cli.simulate import parse_sweeps, sweeps_values
from tests.conftest import DESIGNS


@pytest.fixture
def friction_design(tmp_path):
    obj = json.loads((DESIGNS / "table2_circle.json").read_text())
    obj["tendon"] = {"friction_coefficient": 0.2}
    path = tmp_path / "circle_mu.json"
    path.write_text(json.dumps(obj))
    return path


@pytest.mark.parametrize("direction, rising", [("wind", False), ("release", True)])
def test_direction_orders_the_piece_tensions(friction_design, tmp_path, capsys, direction, rising):
    out = tmp_path / "shape.json"
    args = ["simulate", str(friction_design), "--resolution", "2.5", "--json", str(out)]
    assert main(args + (["--direction", direction] if direction != "wind" else [])) == 0
    obj = json.loads(out.read_text())
    t = np.array(obj["segment_tensions_N"])
    assert len(t) == 6 and obj["tension_N"] == pytest.approx(t[0])
    assert np.all(np.diff(t) > 0) if rising else np.all(np.diff(t) < 0)
    assert obj["info"]["direction"] == direction
    assert f"(mu = 0.2, {direction})" in capsys.readouterr().out


@pytest.mark.parametrize("spec, expected", [
    ("0:8:4,8:0:-4", [0, 4, 8, 4, 0]),
    ("0:8:4,8:0:4", [0, 4, 8, 4, 0]),
    ("0:6:3,6:3:3,3:6:3", [0, 3, 6, 3, 6]),
])
def test_reversing_sweep_syntax(spec, expected):
    np.testing.assert_allclose(sweeps_values(parse_sweeps(spec)), expected)


def test_reversing_sweep_is_a_loop_with_a_plot(friction_design, tmp_path):
    out, png = tmp_path / "loop.json", tmp_path / "loop.png"
    assert main(["simulate", str(friction_design), "--resolution", "2.5", "--sweep", "0:40:10,40:0:-8",
                 "--json", str(out), "--plot", str(png)]) == 0
    shapes = json.loads(out.read_text())["shapes"]
    assert [s["winding_mm"] for s in shapes] == [0, 10, 20, 30, 40, 32, 24, 16, 8, 0]
    assert [s["info"].get("direction") for s in shapes[1:5]] == ["wind"] * 4
    assert [s["info"].get("direction") for s in shapes[5:9]] == ["release"] * 4
    assert shapes[5]["info"]["stuck_guides"]  # right after the reversal the tendon sticks
    assert shapes[-1]["y_mm"] == [0.0] * len(shapes[-1]["y_mm"])  # back to the straight rod
    assert png.stat().st_size > 10000


@pytest.mark.parametrize("args, message", [
    (["--direction", "up"], "--direction: expected one of wind, release, got 'up'"),
    (["--sweep", "0:60:-2"], "a negative STEP needs STOP < START"),
    (["--sweep", "0:60:2,60:0"], "--sweep must be START:STOP:STEP"),
])
def test_bad_input_is_one_line_and_exit_2(friction_design, capsys, args, message):
    try:
        code = main(["simulate", str(friction_design), *args])
    except SystemExit as exc:  # argparse's own usage errors
        code = exc.code
    assert code == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1 and "Traceback" not in err


def test_exudyn_sweep_takes_each_steps_direction_and_says_it_has_no_stick(friction_design, tmp_path, capsys):
    out = tmp_path / "ex.json"
    assert main(["simulate", str(friction_design), "--model", "exudyn", "--sweep", "10:20:10,20:10:-10",
                 "--json", str(out)]) == 0
    shapes = json.loads(out.read_text())["shapes"]
    assert [s["info"].get("direction") for s in shapes] == ["wind", "wind", "release"]
    assert all(s["converged"] for s in shapes) and all("not modelled" in s["info"]["stick"] for s in shapes)
    t_wind, t_release = shapes[0]["segment_tensions_N"], shapes[2]["segment_tensions_N"]
    assert t_wind[-1] < t_wind[0] and t_release[-1] > t_release[0]  # the two slip laws at the same winding
    err = capsys.readouterr().err
    assert "does not model the tendon sticking after a reversal" in err and err.count("\n") == 1
