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
from cr_design.hardware.synthetic_prototype import STRUCTURAL, Prototype, TruthSettings, build_prototype, structure
from cr_design.io import load_design
from cr_design.measure.photo import detect_markers
from cr_design.measure.points import to_clamp_frame
from cr_design.metrics import representative_arclengths
from cr_design.shape_measures import centreline_distance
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


@pytest.mark.parametrize("seed", [0, 5])
def test_structural_differences_are_seeded_and_within_their_magnitudes(seed):
    """Same seed, same truth; another seed, another truth; each difference within its documented
    magnitude; the tolerances and mu_true of a seed are the same with them on or off."""
    nominal = load_design(CIRCLE)
    on, off = TruthSettings(seed=seed, **STRUCTURAL), TruthSettings(seed=seed)
    truth = structure(nominal, on)
    assert truth == structure(nominal, TruthSettings(seed=seed, **STRUCTURAL))
    other = structure(nominal, TruthSettings(seed=seed + 1, **STRUCTURAL))
    assert truth["hole_friction_factors"] != other["hole_friction_factors"]
    assert truth["tendon_stiffness_N_mm"] != other["tendon_stiffness_N_mm"]
    assert truth["disc_clearance_mm"] != other["disc_clearance_mm"]
    factors = np.array(list(truth["hole_friction_factors"].values()))
    assert list(truth["hole_friction_factors"]) == [f"disc {k}" for k in range(1, 6)]
    assert np.all(np.abs(factors - 1) <= 0.3) and np.ptp(factors) > 0.05
    assert abs(truth["tendon_stiffness_N_mm"] / 1.0 - 1) <= 0.25
    c = np.array(truth["disc_clearance_mm"])
    assert c.shape == (6,) and np.all((0 <= c) & (c <= 0.1))
    built, plain = build_prototype(nominal, on), build_prototype(nominal, off)
    assert built.tendon == plain.tendon and built.rod == plain.rod
    # each disc's hole (its station) sits R sin(c_n / t) nearer the base; R grows by mean(c_n) / 2
    stations = np.cumsum(built.segments_mm) - np.cumsum(plain.segments_mm)
    np.testing.assert_allclose(stations, -plain.discs.radius_mm * np.sin(np.arctan(c / 3.0)), atol=1e-12)
    assert built.discs.radius_mm - plain.discs.radius_mm == pytest.approx(np.mean(c) / 2, abs=1e-12)


@pytest.mark.parametrize("difference", [{"guide_friction_spread": 0.3},
                                        {"tendon_stiffness_N_mm": 1.0, "tendon_stiffness_tolerance": 0.25},
                                        {"disc_clearance_mm": 0.1}])
def test_each_structural_difference_moves_the_prototype(difference):
    nominal = load_design(CIRCLE)
    shape = Prototype(nominal, TruthSettings(friction_coefficient=0.2, seed=3, **difference)).move_to(37.0)
    again = Prototype(nominal, TruthSettings(friction_coefficient=0.2, seed=3, **difference)).move_to(37.0)
    plain = Prototype(nominal, TruthSettings(friction_coefficient=0.2, seed=3)).move_to(37.0)
    assert shape.converged and again.converged and plain.converged
    assert np.array_equal(shape.xy_mm, again.xy_mm)
    assert float(np.max(centreline_distance(shape, plain)[1])) > 0.15  # mm, at the 180 mm circle wound 37 mm


def test_bad_truth_settings_name_the_field():
    with pytest.raises(ValueError, match="truth.segment_tolerance_mm"):
        TruthSettings(segment_tolerance_mm=-1)
    with pytest.raises(ValueError, match="tendon.friction_coefficient"):
        TruthSettings(friction_coefficient=2.0)
    with pytest.raises(ValueError, match="truth.guide_friction_spread: must be < 1"):
        TruthSettings(guide_friction_spread=1.0)
    with pytest.raises(ValueError, match="truth.tendon_stiffness_N_mm: must be a finite number > 0"):
        TruthSettings(tendon_stiffness_N_mm=0.0)
    with pytest.raises(ValueError, match="truth.disc_clearance_mm: must be a finite number >= 0"):
        TruthSettings(disc_clearance_mm=-0.1)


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
