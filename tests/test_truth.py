"""Truth mode: the synthetic prototype (hidden friction, rigid discs, tolerances, camera noise), the
emulator's camera, and calibration on its rendered photos."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from cr_design.cli import main
from cr_design.explog import read_records
from cr_design.hardware.camera import Camera
from cr_design.hardware.emulator import Emulator
from cr_design.hardware.synthetic_prototype import Prototype, TruthSettings, build_prototype
from cr_design.io import load_design
from cr_design.measure.photo import detect_markers
from cr_design.measure.points import to_clamp_frame
from cr_design.metrics import representative_arclengths
from tests.conftest import DESIGNS

CIRCLE = DESIGNS / "table2_circle.json"


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_build_stays_within_the_tolerances_and_is_seeded(seed):
    nominal = load_design(CIRCLE)
    built = build_prototype(nominal, TruthSettings(seed=seed))
    assert np.all(np.abs(np.subtract(built.segments_mm, nominal.segments_mm)) <= 0.3)
    assert abs(built.discs.radius_mm - nominal.discs.radius_mm) <= 0.2
    assert abs(built.rod.youngs_modulus_MPa / nominal.rod.youngs_modulus_MPa - 1) <= 0.1
    assert built.discs.rigid and 0.1 <= built.tendon.friction_coefficient <= 0.3
    assert built == build_prototype(nominal, TruthSettings(seed=seed))
    assert built.segments_mm != build_prototype(nominal, TruthSettings(seed=seed + 10)).segments_mm
    assert build_prototype(nominal, TruthSettings(friction_coefficient=0.05, seed=seed)).tendon.friction_coefficient == 0.05


def test_bad_truth_settings_name_the_field():
    with pytest.raises(ValueError, match="truth.segment_tolerance_mm"):
        TruthSettings(segment_tolerance_mm=-1)
    with pytest.raises(ValueError, match="tendon.friction_coefficient"):
        TruthSettings(friction_coefficient=2.0)


def test_prototype_has_hysteresis_and_its_photos_show_its_shape():
    proto = Prototype(load_design(CIRCLE), TruthSettings(friction_coefficient=0.25, seed=4))
    up = proto.move_to(25.0)
    tip_up = up.disc_angle_rad[-1]
    proto.move_to(40.0)
    down = proto.move_to(25.0)
    assert proto.direction == "release"
    # after a reversal the tendon sticks: releasing to the same winding leaves the rod more bent
    assert math.degrees(down.disc_angle_rad[-1] - tip_up) > 1.0
    s = representative_arclengths(proto.nominal.length_mm, 9)
    shots = []
    for _ in range(2):
        photo = proto.photograph(9)
        pix = detect_markers(photo.rgb, expected_points=9, scale_mm=photo.scale_mm)
        pts, _ = to_clamp_frame(pix, proto.nominal.length_mm)
        assert np.max(np.linalg.norm(pts - down.point_at(s), axis=1)) < 0.4  # camera noise, sub-mm
        shots.append(photo.rgb)
    assert shots[0].shape != shots[1].shape or np.any(shots[0] != shots[1])  # each shot has its own noise
    assert proto.move_to(0.0).disc_angle_rad[-1] == pytest.approx(0.0, abs=1e-9)  # the loop closes


@pytest.mark.hardware
def test_wind_measure_calibrate_on_the_emulated_prototype(tmp_path, capsys):
    """hw wind + hw measure --photo on the emulator in truth mode, then calibrate: mu_true recovered."""
    mu_true = 0.2
    proto = Prototype(load_design(CIRCLE), TruthSettings(friction_coefficient=mu_true, seed=3))
    camera = Camera(proto, tmp_path / "cam", points=9)
    log = tmp_path / "exp.jsonl"
    windings = [18.0, 28.0, 37.0, 29.0, 19.0]
    with Emulator(camera=camera) as emu:
        for k, w in enumerate(windings, start=1):
            assert main(["hw", "wind", str(CIRCLE), "--port", emu.port, "--reply-timeout", "1.0", "--winding", str(w),
                         "--log", str(log)]) == 0
            assert camera.wait(k, timeout_s=600.0), camera.errors  # a loaded machine: the first photo compiles the friction NLP
            assert main(["hw", "measure", str(CIRCLE), "--photo", str(tmp_path / "cam" / "latest.png"),
                         "--winding", str(w), "--expect-points", "9", "--log", str(log)]) == 0
    recs = read_records(log)
    assert [r["direction"] for r in recs if r["type"] == "measurement"] == ["wind"] * 3 + ["release"] * 2
    assert [p["direction"] for p in camera.photos] == ["wind"] * 3 + ["release"] * 2
    truth = json.loads((tmp_path / "cam" / "truth.json").read_text())
    assert truth["friction_coefficient"] == mu_true
    capsys.readouterr()
    out = tmp_path / "cal.json"
    assert main(["calibrate", str(log), "--out", str(out), "--rigid-discs", "yes", "--json", "-"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert abs(doc["friction_coefficient"] - mu_true) <= 0.02
    assert doc["rms_after_mm"] < 0.25 * doc["rms_before_mm"]


@pytest.mark.parametrize("argv, message", [
    (["--prototype", str(CIRCLE)], "--camera: required with --prototype"),
    (["--camera", "x"], "only with --prototype"),
    (["--prototype", str(CIRCLE), "--camera", "c", "--mu-true", "3"], "--mu-true: must be in 0..1"),
])
def test_emulate_truth_mode_bad_input(tmp_path, capsys, monkeypatch, argv, message):
    monkeypatch.chdir(tmp_path)
    assert main(["hw", "emulate", *argv]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1
