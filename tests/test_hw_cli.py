"""``cr-design hw ...`` end to end: the real CLI, the real driver, pyserial, the emulator's pty."""

from __future__ import annotations

import json
import math
import os
import re
import signal
import subprocess
import sys
import time

import pytest

from cr_design.cli import main
from cr_design.explog import read_records
from cr_design.hardware.controller import TOL
from cr_design.hardware.emulator import Emulator, FaultConfig
from cr_design.hardware.pulley import Calibration
from cr_design.io import design_to_dict, load_design
from tests.conftest import DESIGNS

pytestmark = pytest.mark.hardware

CIRCLE = DESIGNS / "table2_circle.json"
FAST = ["--reply-timeout", "0.3"]  # generous: the test machine may be loaded


@pytest.fixture
def emu():
    with Emulator() as e:
        yield e


def _wind(port, *extra, design=CIRCLE):
    return main(["hw", "wind", str(design), "--port", port, *FAST, *extra])


def test_wind_reaches_the_design_winding_and_logs_it(emu, tmp_path, capsys):
    log = tmp_path / "exp.jsonl"
    assert _wind(emu.port, "--log", str(log)) == 0
    assert re.match(r"wound to w = 3[67]\.\d{3} mm \(commanded 37 mm", capsys.readouterr().out)
    (rec,) = read_records(log)
    cal = Calibration()
    assert rec["type"] == "motion" and rec["status"] == "ok" and rec["command"] == "wind"
    assert rec["design"] == design_to_dict(load_design(CIRCLE)) and rec["design_file"] == str(CIRCLE)
    assert rec["commanded_winding_mm"] == 37 and rec["commanded_counts"] == cal.mm_to_counts(37.0)
    assert abs(rec["encoder_counts"] - rec["commanded_counts"]) <= TOL
    assert rec["reached_winding_mm"] == pytest.approx(37.0, abs=(TOL + 0.5) / cal.counts_per_mm)
    assert abs(emu.motor.counts - rec["encoder_counts"]) <= 1
    assert rec["time"].endswith("+00:00")


def test_wind_with_calibration_pose_and_winding(emu, tmp_path, capsys):
    design = tmp_path / "poses.json"
    obj = design_to_dict(load_design(DESIGNS / "table4_b0606.json"))
    obj["poses"] = [{"target": "inchworm:b=0.912", "winding_mm": 4.0}, {"target": "inchworm:b=0.606", "winding_mm": 8.0}]
    design.write_text(json.dumps(obj))
    cal_file = tmp_path / "cal.json"
    assert main(["hw", "calibrate", "--out", str(cal_file), "--pulley-radius", "4", "--direction", "-1"]) == 0
    log = tmp_path / "exp.jsonl"
    assert _wind(emu.port, "--pose", "2", "--calibration", str(cal_file), "--log", str(log), design=design) == 0
    assert _wind(emu.port, "--winding", "-3.5", "--calibration", str(cal_file), "--log", str(log), design=design) == 0
    r1, r2 = read_records(log)
    cal = Calibration.load(cal_file)
    assert cal == Calibration(4.0, 12 * 248.98, -1)
    assert r1["pose"] == 2 and r1["commanded_winding_mm"] == 8.0 and r1["design"]["winding_mm"] == 8.0
    assert r1["commanded_counts"] == cal.mm_to_counts(8.0) < 0  # direction -1: negative counts wind
    assert r2["commanded_winding_mm"] == -3.5 and r2["commanded_counts"] > 0
    assert abs(emu.motor.counts - cal.mm_to_counts(-3.5)) <= TOL + 1


@pytest.mark.parametrize("args,match", [
    (["--winding", "180"], "l0 = 180.000"),
    (["--winding", "-200"], "l0"),
    (["--winding", "30", "--max-winding", "20"], "--max-winding"),
    (["--winding", "-1", "--min-winding", "0"], "--min-winding"),
    (["--pose", "1"], "no poses"),
    (["--pose", "1", "--winding", "3"], "--pose"),
    (["--calibration", "/nonexistent/cal.json"], "calibration: no such file"),
])
def test_wind_beyond_the_limits_is_refused_before_anything_moves(emu, tmp_path, capsys, args, match):
    log = tmp_path / "exp.jsonl"
    log.write_text('{"type":"motion","status":"ok"}\n')
    assert _wind(emu.port, "--log", str(log), *args) == 2
    err = capsys.readouterr().err.strip()
    assert match in err and "\n" not in err and "Traceback" not in err
    assert emu.requests == [] and emu.motor.counts == 0  # the port was never even opened
    assert log.read_text() == '{"type":"motion","status":"ok"}\n'


def test_wind_bad_option_value(emu, capsys):
    with pytest.raises(SystemExit) as exc:
        _wind(emu.port, "--winding", "nan")
    assert exc.value.code == 2 and "--winding must be finite" in capsys.readouterr().err
    assert emu.requests == []


@pytest.mark.parametrize("fault,status", [
    (FaultConfig("stall", stall_after_counts=300), "stall"),
    (FaultConfig("disconnect", disconnect_after_ms=150), "disconnect"),
    (FaultConfig("silent"), None),
    (FaultConfig("garbage"), None),
])
def test_faults_exit_nonzero_and_keep_the_log(tmp_path, capsys, fault, status):
    log = tmp_path / "exp.jsonl"
    with Emulator() as good:
        assert _wind(good.port, "--winding", "3", "--log", str(log)) == 0
    capsys.readouterr()
    with Emulator(fault) as bad:
        assert _wind(bad.port, "--log", str(log)) == 1
        if status == "stall":  # the motor is braked and stays where it jammed
            assert bad.logic.pwm == 0 and bad.motor.speed == 0.0
    err = capsys.readouterr().err.strip()
    assert err.startswith("cr-design: error: ") and "\n" not in err
    recs = read_records(log)
    assert recs[0]["status"] == "ok" and recs[0]["commanded_winding_mm"] == 3
    if status is None:  # no answer / no parse: nothing moved, nothing more logged
        assert len(recs) == 1 and ("did not answer" in err or "does not parse" in err)
    else:
        assert len(recs) == 2 and recs[1]["status"] == status
        assert 0 < recs[1]["encoder_counts"] < recs[1]["commanded_counts"]


def test_no_such_port(capsys):
    assert main(["hw", "status", "--port", "/dev/cr-design-no-such-port"]) == 1
    err = capsys.readouterr().err
    assert "cannot open port" in err and "No such file" in err and err.count("\n") == 1


def test_calibrate_home_status_stop(emu, tmp_path, capsys):
    cal_file, log = tmp_path / "cal.json", tmp_path / "exp.jsonl"
    # the pulley turns half a revolution; the user measured 15.7 mm of tendon wound in
    assert main(["hw", "calibrate", "--port", emu.port, *FAST, "--out", str(cal_file), "--turns", "0.5",
                 "--measured", "15.7", "--log", str(log)]) == 0
    cal = Calibration.load(cal_file)
    turned = read_records(log)[0]["encoder_counts"] / cal.counts_per_output_rev
    assert cal.pulley_radius_mm == pytest.approx(15.7 / (2 * math.pi * turned), rel=1e-9)
    assert cal.pulley_radius_mm == pytest.approx(5.0, abs=0.02) and cal.direction == 1
    assert abs(emu.motor.counts) <= TOL + 1  # it returned to the start
    assert [r["command"] for r in read_records(log)] == ["calibrate", "calibrate-return"]
    assert _wind(emu.port, "--winding", "4", "--calibration", str(cal_file)) == 0
    assert main(["hw", "status", "--port", emu.port, *FAST, "--calibration", str(cal_file)]) == 0
    out = capsys.readouterr().out
    assert "CRCTL" in out and "IDLE" in out and "mm winding" in out
    assert main(["hw", "home", "--port", emu.port, *FAST, "--log", str(log)]) == 0
    assert abs(emu.motor.counts) <= TOL + 1 and read_records(log)[-1]["command"] == "home"
    assert _wind(emu.port, "--winding", "2") == 0
    assert main(["hw", "home", "--port", emu.port, *FAST, "--zero"]) == 0
    assert main(["hw", "stop", "--port", emu.port, *FAST]) == 0
    assert "stopped at 0 counts" in capsys.readouterr().out


@pytest.mark.parametrize("args,match", [(["--turns", "6", "--measured", "3"], "--turns"),
                                        (["--measured", "0"], "--measured"), ([], "--port"),
                                        (["--turns", "0.2"], "not a terminal")])
def test_calibrate_bad_input(emu, tmp_path, capsys, args, match):
    port = ["--port", emu.port] if args else []
    assert main(["hw", "calibrate", *port, "--out", str(tmp_path / "c.json"), *args]) == 2
    assert match in capsys.readouterr().err and emu.requests == [] and not (tmp_path / "c.json").exists()


def _restore_sigint() -> None:
    """In the child: Ctrl-C as in a terminal, also where this suite runs with SIGINT ignored (a
    background job of a shell, which a child would inherit, so that the CLI never sees the signal)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _cli(*args, **kw):
    return subprocess.Popen([sys.executable, "-m", "cr_design", *args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, preexec_fn=_restore_sigint, **kw)


def test_emulate_command_prints_its_port_and_stops_on_sigterm(capsys):
    emu = _cli("hw", "emulate", "--fault", "none")
    try:
        port = emu.stdout.readline().strip()  # the first line of output, flushed
        assert port.startswith("/dev/pts/") and os.path.exists(port)
        assert main(["hw", "status", "--port", port]) == 0
        assert "CRCTL" in capsys.readouterr().out
    finally:
        emu.send_signal(signal.SIGTERM)
        emu.wait(timeout=10)
    assert emu.returncode == 0


def test_ctrl_c_mid_wind_stops_the_motor_and_logs_it(emu, tmp_path):
    log = tmp_path / "exp.jsonl"
    wind = _cli("hw", "wind", str(CIRCLE), "--port", emu.port, "--winding", "150", "--log", str(log))
    deadline = time.monotonic() + 30
    while abs(emu.motor.counts) < 500 and time.monotonic() < deadline and wind.poll() is None:
        time.sleep(0.02)
    wind.send_signal(signal.SIGINT)
    _, err = wind.communicate(timeout=20)
    assert wind.returncode == 130, err
    assert err.strip().splitlines()[-1] == "cr-design: interrupted"
    (rec,) = read_records(log)
    assert rec["status"] == "interrupted" and 500 <= rec["encoder_counts"] < rec["commanded_counts"]
    assert emu.logic.state.name == "IDLE" and emu.logic.pwm == 0 and emu.motor.speed == 0.0
    # the controller samples the encoder every 1 ms: at full speed (6 counts/ms) it may lag a tick
    assert abs(emu.motor.counts - rec["encoder_counts"]) <= 7
    assert [r.split()[1][:4] for r in emu.requests[-3:]] == [b"STOP", b"STAT", b"STOP"]  # and again on exit


def test_calibrate_asks_for_the_length_and_returns_the_pulley(emu, tmp_path, monkeypatch, capsys):
    answers = iter(["abc", "0", "-9.42"])  # two refused answers, then 9.42 mm paid out
    monkeypatch.setattr("sys.stdin.isatty", lambda: True, raising=False)
    monkeypatch.setattr("builtins.input", lambda prompt: next(answers))
    out = tmp_path / "c.json"
    assert main(["hw", "calibrate", "--port", emu.port, *FAST, "--out", str(out), "--turns", "0.3"]) == 0
    cal = Calibration.load(out)
    assert cal.direction == -1 and cal.pulley_radius_mm == pytest.approx(5.0, abs=0.03)
    assert abs(emu.motor.counts) <= TOL + 1
    assert capsys.readouterr().err.count("expected a non-zero number") == 2


def test_pulley_procedure_returns_the_pulley_when_the_answer_is_refused(emu, tmp_path):
    """calibrate_pulley turns, asks, and turns back in every case: a refused length still brings
    the pulley home and both motions are logged."""
    from cr_design.errors import InputError
    from cr_design.hardware.driver import Controller
    from cr_design.hardware.procedures import calibrate_pulley

    log, asked = tmp_path / "exp.jsonl", []

    def measure(turned: float, counts: int) -> float:
        asked.append((turned, counts))
        return 0.0  # refused: not a length

    with Controller(emu.port, timeout_s=0.3) as ctl:
        with pytest.raises(InputError, match="--measured"):
            calibrate_pulley(ctl, 0.25, measure, log=log)
        assert abs(emu.motor.counts) <= TOL + 1  # back at the start
        cal = calibrate_pulley(ctl, 0.25, lambda turned, counts: 2 * math.pi * 5.0 * turned)
    (turned, counts), = asked
    assert turned == pytest.approx(0.25, abs=(TOL + 1) / cal.counts_per_output_rev)
    assert counts == pytest.approx(0.25 * cal.counts_per_output_rev, abs=TOL + 1)
    assert [r["command"] for r in read_records(log)] == ["calibrate", "calibrate-return"]
    assert cal.pulley_radius_mm == pytest.approx(5.0, rel=1e-12) and cal.direction == 1
