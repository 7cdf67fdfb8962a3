"""Model calibration: the file, the helper that applies it, the least-squares fit and ``cr-design calibrate``."""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest

from cr_design.calibration import ModelCalibration, apply_calibration, commanded_design, load_calibration_files
from cr_design.calibration.fit import FitSettings, fit_calibration, observations_from_records, replay_path
from cr_design.cli import main
from cr_design.errors import InputError
from cr_design.explog import append_record, read_records
from cr_design.hardware.pulley import Calibration
from cr_design.io import design_to_dict, load_design
from cr_design.measure.points import PixelPoints, format_points_csv
from cr_design.measure.render import RenderSettings, render_shape
from cr_design.metrics import representative_arclengths
from cr_design.models import get_model, simulate
from tests.conftest import DESIGNS

CIRCLE = DESIGNS / "table2_circle.json"


def _record(design, points_mm, s_mm, direction="wind"):
    return {"type": "measurement", "design": design_to_dict(design), "winding_mm": design.winding_mm,
            "points_mm": points_mm, "s_mm": s_mm, "direction": direction}


# -- the file ---------------------------------------------------------------------------------
def test_file_round_trip_and_apply(tmp_path):
    cal = ModelCalibration(0.2, winding_offset_mm=1.5, winding_scale=0.95, youngs_modulus_MPa=30.0, rigid_discs=True,
                           ci95={"friction_coefficient": (0.18, 0.22)}, fitted=("friction_coefficient",))
    path = tmp_path / "cal.json"
    cal.save(path)
    back = ModelCalibration.load(path)
    assert back.to_dict() == cal.to_dict()
    assert json.loads(path.read_text())["friction_coefficient_ci95"] == [0.18, 0.22]
    d = apply_calibration(load_design(CIRCLE), back)
    assert d.tendon.friction_coefficient == 0.2 and d.discs.rigid and d.rod.youngs_modulus_MPa == 30.0
    assert d.winding_mm == 37.0  # the model's winding is kept
    cmd = commanded_design(d, back)
    assert back.effective_winding_mm(cmd.winding_mm) == pytest.approx(37.0)
    assert apply_calibration(d, None) is d


@pytest.mark.parametrize("patch, message", [
    ({"friction_coefficient": 1.5}, "friction_coefficient: must be <= 1"),
    ({"winding_scale": 0}, "winding_scale: must be > 0"),
    ({"friction_coefficient_ci95": [0.1]}, "two-element list"),
    ({"colour": "red"}, "colour: unknown field"),
    ({"kind": "banana"}, "kind must be 'pulley' or 'model_calibration'"),
    ({"schema_version": 7}, "schema_version must be 1"),
    ({"rigid_discs": "yes"}, "rigid_discs: expected true, false or null"),
])
def test_bad_file_is_one_line_exit_2(tmp_path, capsys, patch, message):
    obj = {**ModelCalibration(0.1).to_dict(), **patch}
    path = tmp_path / "cal.json"
    path.write_text(json.dumps(obj))
    assert main(["simulate", str(CIRCLE), "--calibration", str(path)]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1


def test_pulley_and_model_files_are_told_apart(tmp_path):
    pulley, model = tmp_path / "pulley.json", tmp_path / "model.json"
    Calibration(6.0).save(pulley)
    ModelCalibration(0.1).save(model)
    p, m = load_calibration_files([str(pulley), str(model)])
    assert p.pulley_radius_mm == 6.0 and m.friction_coefficient == 0.1
    with pytest.raises(InputError, match="is a pulley calibration"):
        load_calibration_files(str(pulley), pulley=False)
    with pytest.raises(InputError, match="two model calibration files"):
        load_calibration_files([str(model), str(model)])


def test_simulate_with_calibration_solves_with_its_friction(tmp_path, capsys):
    path = tmp_path / "cal.json"
    ModelCalibration(0.2).save(path)
    out = tmp_path / "shape.json"
    assert main(["simulate", str(CIRCLE), "--calibration", str(path), "--json", str(out)]) == 0
    t = np.array(json.loads(out.read_text())["segment_tensions_N"])
    # wind branch: every guide lowers the tension toward the tip (capstan, exp(-mu phi) each)
    assert np.all(np.diff(t) < 0) and t[-1] < 0.9 * t[0]


def test_build_with_a_model_calibration_lists_the_commanded_windings(tmp_path, capsys):
    path = tmp_path / "cal.json"
    ModelCalibration(0.0, winding_offset_mm=2.0, winding_scale=0.9).save(path)
    assert main(["build", str(CIRCLE), "--out", str(tmp_path / "b"), "--calibration", str(path)]) == 0
    out = capsys.readouterr().out
    assert f"w = {(37 - 2.0) / 0.9:.3f} mm" in out


# -- the fit ----------------------------------------------------------------------------------
def test_replay_path_passes_every_winding_in_small_steps():
    path, idx = replay_path([10.0, 25.0, 15.0], 2.0)
    assert path[0] == 0 and list(path[idx]) == [10.0, 25.0, 15.0]
    assert np.max(np.abs(np.diff(path))) <= 2.0 + 1e-12


def test_fit_recovers_winding_offset_and_scale_of_a_frictionless_robot():
    design = load_design(CIRCLE)
    rng = np.random.default_rng(3)
    s = representative_arclengths(design.length_mm, 9)
    records = []
    for w in (20.0, 30.0, 40.0):
        pts = simulate(design.with_winding(1.5 + 0.95 * w)).point_at(s) + rng.normal(0.0, 0.1, (9, 2))
        records.append(_record(design.with_winding(w), pts, s))
    res = fit_calibration(observations_from_records(records), FitSettings(("winding_offset_mm", "winding_scale")))
    c = res.calibration
    assert c.winding_offset_mm == pytest.approx(1.5, abs=0.15) and c.winding_scale == pytest.approx(0.95, abs=0.005)
    lo, hi = c.ci95["winding_scale"]
    assert lo < 0.95 < hi and hi - lo < 0.02
    assert res.rms_after_mm < 0.2 < res.rms_before_mm


def _clicked_csv(shape, points: int, seed: int) -> str:
    """Points clicked on a rendered photo of ``shape``: the true marker centres plus 1 px of noise."""
    photo = render_shape(shape, points, RenderSettings(px_per_mm=3.0, rotation_deg=2.0, seed=seed))
    rng = np.random.default_rng(seed)
    t = photo.markers

    def click(a):
        return np.round(np.asarray(a) + rng.normal(0.0, 1.0, np.shape(a)), 1)

    return format_points_csv(PixelPoints(click(t.base_px), click(t.axis_px), click(t.scale_px), click(t.points_px),
                                         t.scale_mm))


def test_calibrate_recovers_mu_from_clicked_point_csvs(tmp_path, capsys):
    """A robot with friction (mu = 0.2) wound up and released; M = 9 points clicked on each photo."""
    design = load_design(CIRCLE)
    robot = replace(design, tendon=replace(design.tendon, friction_coefficient=0.2))
    windings = [18.0, 28.0, 37.0, 30.0, 20.0]
    path, idx = replay_path(windings, 1.0)
    shapes = get_model("reduced").sweep(robot, path, direction="wind")
    log = tmp_path / "exp.jsonl"
    for k, (w, i) in enumerate(zip(windings, idx)):
        csv = tmp_path / f"p{k}.csv"
        csv.write_text(_clicked_csv(shapes[i], 9, seed=k))
        direction = "wind" if k < 3 else "release"
        assert main(["hw", "measure", str(CIRCLE), "--points", str(csv), "--winding", str(w), "--direction", direction,
                     "--log", str(log)]) == 0
    assert [r["direction"] for r in read_records(log)] == ["wind"] * 3 + ["release"] * 2
    capsys.readouterr()
    out = tmp_path / "cal.json"
    assert main(["calibrate", str(log), "--out", str(out), "--json", "-"]) == 0
    cap = capsys.readouterr()
    doc = json.loads(cap.out)
    mu, ci = doc["friction_coefficient"], doc["friction_coefficient_ci95"]
    assert abs(mu - 0.2) <= 0.02
    assert len(ci) == 2 and ci[0] < mu < ci[1]
    assert doc["rms_after_mm"] < 0.5 * doc["rms_before_mm"]
    assert "mu     = " in cap.err and "95 % interval" in cap.err and "RMS point residual" in cap.err
    assert ModelCalibration.load(out).friction_coefficient == mu


# -- bad input --------------------------------------------------------------------------------
def _log_with(tmp_path, records):
    log = tmp_path / "exp.jsonl"
    for r in records:
        append_record(log, r)
    return log


def _straight_record(w: float = 0.0):
    design = load_design(CIRCLE).with_winding(w)
    s = representative_arclengths(design.length_mm, 6)
    return _record(design, simulate(design).point_at(s), s)


@pytest.mark.parametrize("records, argv, message", [
    ([{"type": "motion", "commanded_winding_mm": 3}], [], "no measurement records"),
    ("one", ["--fit", "offset,scale"], "1 measurement record(s) for 2 parameters"),
    ("one", ["--fit", "E"], "E is not identifiable without gravity"),
    ("one", ["--fit", "mu,foo"], "--fit: unknown parameter 'foo'"),
    ("two-straight", [], "cannot identify mu"),
    ("two-same", ["--fit", "offset,scale"], "offset and scale need measurements at two or more windings"),
])
def test_calibrate_bad_input_is_one_line_exit_2_and_writes_nothing(tmp_path, capsys, records, argv, message):
    if records == "one":
        records = [_straight_record(20.0)]
    elif records == "two-straight":
        records = [_straight_record(0.0), _straight_record(0.0)]
    elif records == "two-same":
        records = [_straight_record(20.0), _straight_record(20.0)]
    log = _log_with(tmp_path, records)
    out = tmp_path / "cal.json"
    assert main(["calibrate", str(log), "--out", str(out), *argv]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1
    assert not out.exists()


def test_calibrate_keeps_an_existing_file_without_force(tmp_path, capsys):
    log = _log_with(tmp_path, [_straight_record(20.0)])
    out = tmp_path / "cal.json"
    out.write_text("keep")
    assert main(["calibrate", str(log), "--out", str(out)]) == 2
    assert "exists; pass --force" in capsys.readouterr().err and out.read_text() == "keep"


def test_measure_direction_defaults_to_the_logs_last_motion(tmp_path, capsys):
    log = tmp_path / "exp.jsonl"
    csv = tmp_path / "p.csv"
    csv.write_text(_clicked_csv(simulate(load_design(CIRCLE)), 6, seed=1))
    base = ["hw", "measure", str(CIRCLE), "--points", str(csv), "--log", str(log)]
    assert main(base) == 0  # an empty log: wind
    append_record(log, {"type": "motion", "direction": "release"})
    append_record(log, {"type": "motion", "direction": None})  # did not move
    assert main(base) == 0
    assert main([*base, "--direction", "wind"]) == 0
    recs = [r for r in read_records(log) if r["type"] == "measurement"]
    assert [(r["direction"], r["direction_source"]) for r in recs] == [("wind", "default"), ("release", "log"),
                                                                      ("wind", "option")]
    with pytest.raises(SystemExit) as exc:
        main([*base, "--direction", "sideways"])
    assert exc.value.code == 2 and "--direction: invalid choice" in capsys.readouterr().err


def test_fit_recovers_E_where_gravity_makes_it_identifiable():
    """Under its weight the shape depends on E: a robot with E = 20 MPa (nominal 26) in a vertical plane."""
    design = load_design(CIRCLE)
    robot = replace(design, rod=replace(design.rod, youngs_modulus_MPa=20.0))
    model = get_model("reduced", gravity=True)
    s = representative_arclengths(design.length_mm, 9)
    records = [_record(design.with_winding(w), model.solve(robot.with_winding(w)).point_at(s), s) for w in (10.0, 25.0)]
    res = fit_calibration(observations_from_records(records),
                          FitSettings(("youngs_modulus_MPa",), gravity=True, history="branch"))
    assert res.calibration.youngs_modulus_MPa == pytest.approx(20.0, rel=0.01)
    assert res.rms_after_mm < 0.05 < res.rms_before_mm


def test_optimize_with_calibration_optimizes_under_its_friction(tmp_path, capsys):
    cal = tmp_path / "cal.json"
    ModelCalibration(0.15).save(cal)
    out = tmp_path / "run"
    small = ["--generations", "2", "--population", "4", "--workers", "1", "--no-progress", "--d-grid", "10:50:10",
             "--w-grid", "20:60:2"]
    assert main(["optimize", "--target", "circle", "--calibration", str(cal), "--out", str(out)] + small) == 0
    assert load_design(out / "design.json").tendon.friction_coefficient == 0.15
    assert json.loads((out / "report.json").read_text())["problem"]["friction_coefficient"] == 0.15
    assert main(["optimize", "--target", "circle", "--calibration", str(cal), "--friction", "0.1",
                 "--out", str(tmp_path / "r2")] + small) == 2
    assert "either --friction or --calibration" in capsys.readouterr().err


@pytest.mark.hardware
def test_hw_wind_commands_the_winding_through_the_calibration(tmp_path, capsys):
    from cr_design.hardware.emulator import Emulator

    model_cal, pulley = tmp_path / "model.json", tmp_path / "pulley.json"
    ModelCalibration(0.1, winding_offset_mm=2.0, winding_scale=0.9).save(model_cal)
    Calibration(6.0).save(pulley)
    log = tmp_path / "exp.jsonl"
    with Emulator() as emu:
        assert main(["hw", "wind", str(CIRCLE), "--port", emu.port, "--reply-timeout", "0.3", "--calibration",
                     str(model_cal), "--calibration", str(pulley), "--log", str(log)]) == 0
    (rec,) = read_records(log)
    assert rec["commanded_winding_mm"] == pytest.approx((37.0 - 2.0) / 0.9)
    assert rec["calibration"]["pulley_radius_mm"] == 6.0 and rec["direction"] == "wind"
    assert rec["design"]["tendon"]["friction_coefficient"] == 0.1 and rec["design"]["winding_mm"] == 37
    assert "the calibrated model's winding is 37 mm" in capsys.readouterr().out


def test_calibrate_names_a_bad_fit_list_before_an_existing_output(tmp_path, capsys):
    """A wrong --fit is the error to fix first, even where --out exists (which stays as it was)."""
    log = _log_with(tmp_path, [_straight_record(20.0)])
    out = tmp_path / "cal.json"
    out.write_text("keep")
    assert main(["calibrate", str(log), "--out", str(out), "--fit", "mu,bogus"]) == 2
    err = capsys.readouterr().err
    assert "--fit" in err and "bogus" in err and "exists" not in err and err.count("\n") == 1
    assert out.read_text() == "keep"
