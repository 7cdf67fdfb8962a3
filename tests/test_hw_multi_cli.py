"""``cr-design hw`` with a design of several motors: the real CLI, driver and emulator over a pty."""

from __future__ import annotations

import json
import math

import pytest

from cr_design.cli import main
from cr_design.explog import motion_motors, read_records
from cr_design.hardware.controller import TOL
from cr_design.hardware.emulator import Emulator
from cr_design.hardware.limits import motor_lengths_mm
from cr_design.hardware.pulley import Calibration
from cr_design.io import load_design
from tests.conftest import DESIGNS

pytestmark = pytest.mark.hardware

FAST = ["--reply-timeout", "0.3"]
TWO = {
    "schema_version": 1, "segments_mm": [30.0] * 6,
    "tendons": [{"offset_mm": 10.0, "crossings": [3], "motor": 0},
                {"offset_mm": -10.0, "end_disc": 4, "motor": 1}],
    "windings_mm": [20.0, 5.0],
    "poses": [{"target": "circle", "windings_mm": [37.0, 0.0]}, {"target": "sine", "windings_mm": [12.0, 9.5]}],
}


@pytest.fixture
def two(tmp_path):
    path = tmp_path / "two.json"
    path.write_text(json.dumps(TWO))
    return path


def _wind(port, design, *extra):
    return main(["hw", "wind", str(design), "--port", port, *FAST, *extra])


@pytest.mark.parametrize("pose,expected", [(None, (20.0, 5.0)), ("1", (37.0, 0.0)), ("2", (12.0, 9.5))])
def test_wind_drives_each_motor_to_its_pose_winding(two, tmp_path, capsys, pose, expected):
    log = tmp_path / "exp.jsonl"
    with Emulator(n_motors=2) as emu:
        assert _wind(emu.port, two, "--log", str(log), *(["--pose", pose] if pose else [])) == 0
        counts = [m.counts for m in emu.motors]
        lims = [(ch.lim_lo, ch.lim_hi) for ch in emu.logic.channels]
    edges = [math.ceil(l0 * Calibration().counts_per_mm) - 1 for l0 in motor_lengths_mm(load_design(two))]
    assert lims == [(-e, e) for e in edges] and edges[1] == math.ceil(120.0 * Calibration().counts_per_mm) - 1
    out = capsys.readouterr().out
    assert out.startswith("motor 0: wound to w = ") and "\nmotor 1: wound to w = " in out
    (rec,) = read_records(log)
    motors = motion_motors(rec)
    cal = Calibration()
    assert [m["commanded_winding_mm"] for m in motors] == list(expected)
    assert [m["commanded_counts"] for m in motors] == [cal.mm_to_counts(w) for w in expected]
    assert all(abs(c - m["commanded_counts"]) <= TOL + 1 for c, m in zip(counts, motors))
    assert rec["design"]["windings_mm"] == list(expected) and rec["pose"] == (int(pose) if pose else None)


def test_windings_and_per_motor_pulley_calibrations(two, tmp_path):
    cal1 = tmp_path / "pulley1.json"
    assert main(["hw", "calibrate", "--out", str(cal1), "--pulley-radius", "4", "--direction", "-1", "--motor", "1"]) == 0
    assert json.loads(cal1.read_text())["motor"] == 1
    log = tmp_path / "exp.jsonl"
    with Emulator(n_motors=2) as emu:
        assert _wind(emu.port, two, "--windings", "6,-3", "--calibration", str(cal1), "--log", str(log)) == 0
        counts = [m.counts for m in emu.motors]
    m0, m1 = motion_motors(read_records(log)[0])
    assert m0["commanded_counts"] == Calibration().mm_to_counts(6.0)
    assert m1["commanded_counts"] == Calibration(4.0, direction=-1).mm_to_counts(-3.0) > 0
    assert m1["calibration"]["pulley_radius_mm"] == 4.0 and abs(counts[1] - m1["commanded_counts"]) <= TOL + 1


def test_each_motor_has_its_own_limit(two):
    d = load_design(two)
    l0 = motor_lengths_mm(d)
    assert l0[1] == pytest.approx(120.0) and l0[0] > 180.0  # motor 1's tendon ends at disc 4 (120 mm)


@pytest.mark.parametrize("args,match", [
    (["--windings", "6,130"], r"^cr-design: error: --windings\[1\]: \|w\| must be < .* l0 = 120\.000"),
    (["--windings", "6"], r"--windings: this design has 2 motors, got 1"),
    (["--winding", "6"], r"--winding: this design has 2 motors; give --windings"),
    (["--windings", "6,5", "--max-winding", "5.5"], r"--windings\[0\]: 6 mm is beyond --max-winding"),
    (["--pose", "3"], r"--pose: must be in 1\.\.2"),
    (["--pose", "1", "--windings", "1,2"], r"--pose: give one of"),
    (["--windings", "1,,2"], r"--windings must be comma-separated"),
    (["--windings", "1,nan"], r"--windings must be finite"),
])
def test_bad_windings_are_refused_before_the_port_opens(two, capsys, args, match):
    try:
        code = _wind("/dev/cr-design-no-such-port", two, *args)
    except SystemExit as exc:  # an option's value: argparse's one-line usage error
        code = exc.code
    assert code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    import re

    assert re.search(match, err), err


def test_too_few_motors_on_the_controller_is_an_input_error(two, capsys):
    with Emulator(n_motors=1) as emu:
        assert _wind(emu.port, two) == 2
        assert emu.motor.counts == 0
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "the design needs 2 motors" in err and "drives 1" in err


def test_a_pulley_file_for_a_motor_the_design_lacks(two, tmp_path, capsys):
    cal = tmp_path / "p3.json"
    Calibration().save(cal, motor=3)
    assert _wind("/dev/cr-design-no-such-port", two, "--calibration", str(cal)) == 2
    assert "calibrates motor 3; the design has 2 motor(s)" in capsys.readouterr().err


def test_one_motor_designs_wind_as_before_on_a_two_motor_controller(tmp_path):
    log = tmp_path / "exp.jsonl"
    with Emulator(n_motors=2) as emu:
        assert _wind(emu.port, DESIGNS / "table2_circle.json", "--log", str(log)) == 0
        assert abs(emu.motors[0].counts - Calibration().mm_to_counts(37.0)) <= TOL + 1 and emu.motors[1].counts == 0
    (rec,) = read_records(log)
    assert "motors" not in rec and rec["commanded_winding_mm"] == 37.0


def test_status_home_and_calibrate_per_motor(two, tmp_path, capsys):
    log = tmp_path / "exp.jsonl"
    with Emulator(n_motors=2) as emu:
        assert _wind(emu.port, two, "--windings", "4,-2") == 0
        assert main(["hw", "status", "--port", emu.port, *FAST]) == 0
        out = capsys.readouterr().out
        assert "2 motors" in out and "motor 1\n" in out
        assert main(["hw", "home", "--port", emu.port, *FAST, "--motor", "1", "--log", str(log)]) == 0
        assert abs(emu.motors[1].counts) <= TOL + 1 and emu.motors[0].counts > 300
        assert main(["hw", "home", "--port", emu.port, *FAST, "--motor", "2"]) == 2
        assert main(["hw", "calibrate", "--port", emu.port, *FAST, "--out", str(tmp_path / "c.json"),
                     "--turns", "0.5", "--measured", "15.7", "--motor", "1", "--log", str(log)]) == 0
    recs = read_records(log)
    assert [r.get("motor") for r in recs] == [1, 1, 1] and recs[1]["command"] == "calibrate"
    assert json.loads((tmp_path / "c.json").read_text())["motor"] == 1


needs_avr = pytest.mark.skipif(__import__("shutil").which("avr-gcc") is None, reason="avr-gcc not installed")


@needs_avr
def test_hw_firmware_builds_for_the_design_s_motors(two, tmp_path, capsys):
    assert main(["hw", "firmware", str(two), "--out", str(tmp_path)]) == 0
    assert (tmp_path / "cr_controller_m2.elf").is_file() and "2 motor(s)" in capsys.readouterr().out
    three = tmp_path / "three.json"
    three.write_text(json.dumps({**TWO, "tendons": [*TWO["tendons"], {"offset_mm": 12.0, "motor": 2}],
                                 "windings_mm": [1.0, 2.0, 3.0], "poses": []}))
    assert main(["hw", "firmware", str(three), "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "has 3 motors; the ATmega328P board drives 1..2" in err
