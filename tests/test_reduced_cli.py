"""``cr-design simulate``: JSON, sweeps, poses, plots and bad inputs."""

from __future__ import annotations

import json

import numpy as np
import pytest

from cr_design.cli import main
from cr_design.cli.simulate import sweep_values
from tests.conftest import DESIGNS, PUBLISHED

KEYS = {"model", "converged", "winding_mm", "tension_N", "s_mm", "x_mm", "y_mm", "iterations", "solve_ms"}


@pytest.mark.parametrize("name", PUBLISHED)
def test_every_published_design_simulates(name, tmp_path, capsys):
    out = tmp_path / "shape.json"
    assert main(["simulate", str(DESIGNS / f"{name}.json"), "--json", str(out)]) == 0
    obj = json.loads(out.read_text())
    assert KEYS <= set(obj) and obj["model"] == "reduced" and obj["converged"] is True
    design = json.loads((DESIGNS / f"{name}.json").read_text())
    assert obj["winding_mm"] == pytest.approx(design["winding_mm"])
    assert len(obj["s_mm"]) == len(obj["x_mm"]) == len(obj["y_mm"]) > 100
    assert obj["s_mm"][-1] == pytest.approx(sum(design["segments_mm"]))
    text = capsys.readouterr().out
    assert "converged   yes" in text and "tension" in text


def test_json_to_stdout_is_only_json(capsys):
    assert main(["simulate", str(DESIGNS / "table2_circle.json"), "--winding", "20", "--resolution", "2.5",
                 "--json", "-"]) == 0
    obj = json.loads(capsys.readouterr().out)
    assert obj["winding_mm"] == 20.0 and obj["tension_N"] > 0


@pytest.mark.parametrize(("spec", "expected"), [("0:20:5", [0, 5, 10, 15, 20]), ("0:10:3", [0, 3, 6, 9, 10]),
                                                 ("10:-5:5", [10, 5, 0, -5])])
def test_sweep_includes_start_and_stop(spec, expected, tmp_path):
    out = tmp_path / "sweep.json"
    assert main(["simulate", str(DESIGNS / "table3_sine.json"), "--sweep", spec, "--resolution", "2.5",
                 "--json", str(out)]) == 0
    shapes = json.loads(out.read_text())["shapes"]
    assert [s["winding_mm"] for s in shapes] == expected
    assert all(s["converged"] for s in shapes)
    assert np.allclose(sweep_values(*map(float, spec.split(":"))), expected)


def test_plots_one_shape_and_a_family(tmp_path):
    one, family = tmp_path / "one.png", tmp_path / "family.png"
    assert main(["simulate", str(DESIGNS / "table3_hf.json"), "--resolution", "2.5", "--plot", str(one)]) == 0
    assert main(["simulate", str(DESIGNS / "table3_hf.json"), "--resolution", "2.5", "--sweep", "0:16:4",
                 "--plot", str(family)]) == 0
    for p in (one, family):
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize(("spec", "low", "high"), [("hf", 0.0, 3.0), ("hf:waves=1", 10.0, 100.0)])
def test_paper_hf_design_follows_the_half_wave(spec, low, high, tmp_path):
    """The paper's one-crossing h_f design (Table 3, j = 2) reaches the default h_f (one reversal)
    to <= 3 % at its best winding; a full wave (two reversals) is out of reach of one crossing."""
    out = tmp_path / "sweep.json"
    assert main(["simulate", str(DESIGNS / "table3_hf.json"), "--sweep", "1:75:1", "--target", spec,
                 "--points", "9", "--json", str(out)]) == 0
    best = min(e["E_percent"] for e in json.loads(out.read_text())["errors"])
    assert low < best <= high


def test_pose_selects_the_winding(write_json, tmp_path):
    path = write_json({"schema_version": 1, "segments_mm": [35, 15, 45, 35, 20], "crossings": [2, 4],
                       "poses": [{"target": "inchworm:b=0.912", "winding_mm": 24},
                                 {"target": "inchworm:b=0.606", "winding_mm": 55}]})
    out = tmp_path / "pose.json"
    assert main(["simulate", str(path), "--pose", "2", "--resolution", "2.5", "--json", str(out)]) == 0
    assert json.loads(out.read_text())["winding_mm"] == 55


def test_target_score_of_the_straight_rod_is_the_closed_form(tmp_path, capsys):
    """w = 0 leaves the rod straight, (s, 0); the half circle of length L has radius L/pi: E by hand."""
    out = tmp_path / "e.json"
    assert main(["simulate", str(DESIGNS / "table2_circle.json"), "--winding", "0", "--target", "circle",
                 "--points", "6", "--json", str(out)]) == 0
    L = 180.0
    r = L / np.pi
    s = np.arange(1, 7) * L / 7
    z = np.sum((s - r * np.sin(s / r)) ** 2 + (r * (1 - np.cos(s / r))) ** 2)
    obj = json.loads(out.read_text())
    assert obj["target"] == "circle" and obj["points"] == 6
    assert obj["z_mm2"] == pytest.approx(z, rel=1e-6)
    assert obj["E_percent"] == pytest.approx(100 * np.sqrt(z / (6 * L**2)), rel=1e-6)
    assert f"E = {obj['E_percent']:.3f} %" in capsys.readouterr().out


def test_target_score_over_a_sweep_finds_the_best_winding(write_json, tmp_path, capsys):
    """A pose's target is the default; over a sweep the best E sits at the pose's winding, and M matters."""
    path = write_json({"schema_version": 1, "segments_mm": [35, 40, 15, 35, 40, 15], "winding_mm": 34,
                       "poses": [{"target": "circle", "winding_mm": 34}]})
    out = tmp_path / "sweep.json"
    assert main(["simulate", str(path), "--pose", "1", "--json", str(out), "--resolution", "2.5"]) == 0
    e_pose = json.loads(out.read_text())["E_percent"]
    assert e_pose < 0.5
    assert main(["simulate", str(path), "--sweep", "30:38:2", "--target", "circle", "--json", str(out),
                 "--resolution", "2.5"]) == 0
    es = [e["E_percent"] for e in json.loads(out.read_text())["errors"]]
    assert np.argmin(es) == 2 and es[2] == pytest.approx(e_pose) and es[0] > 5 * es[2]
    assert "best        w = 34 mm" in capsys.readouterr().out
    assert main(["simulate", str(path), "--pose", "1", "--points", "9", "--json", str(out), "--resolution", "2.5"]) == 0
    assert json.loads(out.read_text())["E_percent"] != pytest.approx(e_pose)


@pytest.mark.parametrize(("args", "message"), [
    (["--target", "circl"], "unknown family"), (["--target", "circle", "--points", "0"], "--points"),
    (["--sweep", "0:10"], "START:STOP:STEP"), (["--sweep", "0:10:0"], "STEP must be > 0"),
    (["--sweep", "a:b:c"], "three numbers"), (["--winding", "1000"], "--winding"),
    (["--winding", "nan"], "--winding"), (["--model", "beam"], "allowed: reduced, exudyn"),
    (["--resolution", "-1"], "--resolution"), (["--pose", "1"], "no poses"), (["--sweep", "0:500:100"], "--sweep"),
    (["--winding", "5", "--sweep", "0:5:1"], "not allowed with"),
])
def test_bad_input_is_one_line_and_exit_2(args, message, capsys):
    with pytest.raises(SystemExit) as exc:
        code = main(["simulate", str(DESIGNS / "table2_circle.json"), *args])
        raise SystemExit(code)
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("cr-design: error:") and message in err and "\n" not in err


def test_json_into_a_folder_is_refused_and_writes_nothing(tmp_path, capsys):
    assert main(["simulate", str(DESIGNS / "table2_circle.json"), "--json", str(tmp_path)]) == 2
    assert "--json" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


def test_missing_design_file(tmp_path, capsys):
    assert main(["simulate", str(tmp_path / "nope.json")]) == 2
    assert "no such file" in capsys.readouterr().err
