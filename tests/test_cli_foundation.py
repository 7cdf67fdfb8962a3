"""The foundation commands: --version, targets, target, check, and their bad inputs."""

from __future__ import annotations

import json
import re
import subprocess
import sys

import numpy as np
import pytest

from cr_design import __version__
from cr_design.cli import main
from cr_design.targets import make_target
from tests.conftest import DESIGNS

GOOD = {"schema_version": 1, "segments_mm": [50, 15, 20, 25, 30, 40], "winding_mm": 37}


def test_version(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["--version"])
    assert exc.value.code == 0
    assert __version__ in capsys.readouterr().out


def test_targets_lists_every_family(capsys):
    assert main(["targets"]) == 0
    out = capsys.readouterr().out
    for name in ["circle", "clothoid", "lemniscate", "two-half-circles", "sine", "hf", "inchworm", "csv", "curvature"]:
        assert name in out
    assert "b=0.606" in out and "ratio=0.2" in out and "turn_deg=120" in out


@pytest.mark.parametrize("spec", ["circle", "clothoid", "lemniscate", "two-half-circles", "sine", "hf", "inchworm:b=0.3"])
def test_target_json_samples(spec, tmp_path, capsys):
    out = tmp_path / "t.json"
    assert main(["target", spec, "--length", "180", "--samples", "36", "--json", str(out)]) == 0
    obj = json.loads(out.read_text())
    assert obj["target"] == spec and obj["length_mm"] == 180
    assert obj["s_mm"] == pytest.approx(np.linspace(0, 180, 37).tolist())
    ref = make_target(spec, 180).points(np.array(obj["s_mm"]))
    assert np.allclose(np.column_stack([obj["x_mm"], obj["y_mm"]]), ref, atol=1e-9)


def test_target_points_stdout_and_plot(tmp_path, capsys):
    png = tmp_path / "t.png"
    assert main(["target", "inchworm:b=0.606", "--length", "150", "--points", "6", "--json", "-", "--plot", str(png)]) == 0
    obj = json.loads(capsys.readouterr().out)
    assert obj["s_mm"] == pytest.approx([150 * m / 7 for m in range(1, 7)])
    assert png.stat().st_size > 1000


def test_check_prints_summary(capsys):
    assert main(["check", str(DESIGNS / "table3_two_half_circles.json")]) == 0
    out = capsys.readouterr().out
    assert "length L       180 mm" in out
    assert "j=4 at s=95 mm" in out
    assert "186.056" in out  # l0 = 180 - 30 + sqrt(30^2 + 20^2)


BAD_DESIGNS = [
    ("{not json", "not valid JSON"),
    ("[1, 2]", "expected a JSON object"),
    ({"schema_version": 1}, "segments_mm: required field missing"),
    ({**GOOD, "segmets_mm": [1]}, "segmets_mm: unknown field"),
    ({**GOOD, "segments_mm": "50,15"}, "segments_mm: expected a list"),
    ({**GOOD, "segments_mm": [50, -15]}, r"segments_mm\[1\]: must be > 0"),
    ({**GOOD, "segments_mm": [50, 0]}, r"segments_mm\[1\]: must be > 0"),
    ({**GOOD, "segments_mm": [50, "x"]}, r"segments_mm\[1\]: expected a number"),
    ({**GOOD, "crossings": [7]}, "crossings: index 7 outside 1..6"),
    ({**GOOD, "crossings": [0]}, "crossings: index 0 outside 1..6"),
    ({**GOOD, "winding_mm": 180}, "winding_mm: .* must be < the tendon path length"),
    ({**GOOD, "winding_mm": "37"}, "winding_mm: expected a number"),
    ({**GOOD, "rod": {"diameter_mm": -4}}, "rod.diameter_mm: must be > 0"),
    ({**GOOD, "rod": {"diameter": 4}}, "rod.diameter: unknown field"),
    ({**GOOD, "discs": {"radius_mm": "ten"}}, "discs.radius_mm: expected a number"),
    ({**GOOD, "discs": 3}, "discs: expected an object"),
    ({**GOOD, "schema_version": 9}, "schema_version"),
]


@pytest.mark.parametrize("content, match", BAD_DESIGNS)
def test_check_bad_design(content, match, write_json, capsys):
    p = write_json(content)
    assert main(["check", str(p)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0
    assert err.startswith(("cr-design: error: design.json: ", "cr-design: error: design: ")), err
    assert re.search(match, err), err


def test_check_missing_file(capsys):
    assert main(["check", "/nonexistent/d.json"]) == 2
    assert "no such file" in capsys.readouterr().err


@pytest.mark.parametrize(
    "argv, match",
    [
        (["target", "spiral", "--length", "180"], "unknown family"),
        (["target", "inchworm:c=1", "--length", "180"], "unknown parameter"),
        (["target", "circle", "--length", "-5"], "--length must be a finite number > 0"),
        (["target", "circle", "--length", "nan"], "--length must be a finite number > 0"),
        (["target", "circle", "--length", "180", "--points", "0"], "--points must be >= 1"),
        (["target", "circle"], "required: --length"),
        (["target", "circle", "--length", "180", "--bogus"], "error: target: unrecognized arguments: --bogus"),
        (["--bogus"], "cr-design: error: unrecognized arguments: --bogus"),
        (["simulate", str(DESIGNS / "table2_circle.json"), "--calibration", str(DESIGNS / "table2_circle.json")],
         "table2_circle.json is a design file; expected a model calibration"),
    ],
)
def test_target_bad_input(argv, match, capsys):
    code = None
    try:
        code = main(argv)
    except SystemExit as exc:
        code = exc.code
    assert code == 2
    err = capsys.readouterr().err.strip()
    assert match in err and err.count("\n") == 0


def test_bad_input_from_a_real_process_has_no_traceback(write_json):
    p = write_json({**GOOD, "crossings": [9]})
    r = subprocess.run([sys.executable, "-m", "cr_design", "check", str(p)], capture_output=True, text=True)
    assert r.returncode == 2
    assert "Traceback" not in r.stderr and r.stderr.strip().count("\n") == 0
    assert "crossings: index 9 outside 1..6" in r.stderr


def test_csv_with_one_point_is_a_clean_error(tmp_path, capsys):
    f = tmp_path / "one.csv"
    f.write_text("x,y\n3,4\n")
    assert main(["target", f"csv:{f}", "--length", "100"]) == 2
    assert "at least two distinct points" in capsys.readouterr().err


def test_a_bad_option_value_names_its_option_once(capsys):
    """argparse's 'argument --x:' prefix is dropped where the message names the option itself."""
    for argv in (["optimize", "--budget-s", "-5"], ["optimize", "--variant", "x"]):
        with pytest.raises(SystemExit) as exc:
            main(argv)
        assert exc.value.code == 2
    first, second = capsys.readouterr().err.splitlines()
    assert first == "cr-design: error: optimize: --budget-s must be a finite number > 0, got '-5'"
    assert "optimize: argument --variant: invalid choice: 'x'" in second  # argparse's own message keeps it
