"""Calibration with several motors: each motor's winding through the fitted map, records of one robot
grouped whatever its windings, and the direction a measurement takes from a multi-motor motion."""

from __future__ import annotations

import numpy as np
import pytest

from cr_design.api import simulate
from cr_design.calibration import ModelCalibration, apply_calibration
from cr_design.calibration.fit import CalibrationResiduals, FitSettings, fit_calibration, observations_from_records
from cr_design.cli.hw_measure import measure_direction
from cr_design.explog import append_record
from cr_design.io import design_from_dict, design_to_dict
from cr_design.metrics import representative_arclengths

TWO = {
    "schema_version": 1, "segments_mm": [30.0] * 6,
    "tendons": [{"offset_mm": 10.0, "crossings": [3], "motor": 0, "friction_coefficient": 0.3},
                {"offset_mm": -10.0, "end_disc": 4, "motor": 1}],
    "windings_mm": [20.0, 5.0],
}


def _record(design, pts, s) -> dict:
    return {"type": "measurement", "design": design_to_dict(design), "points_mm": pts.tolist(), "s_mm": s.tolist(),
            "direction": "wind"}


def test_the_map_and_the_friction_apply_to_every_motor_and_tendon():
    d = design_from_dict(TWO)
    cal = ModelCalibration(0.1, winding_offset_mm=1.0, winding_scale=0.5)
    obs = observations_from_records([_record(d, np.zeros((3, 2)), np.array([30.0, 60.0, 90.0]))])
    res = CalibrationResiduals(obs, FitSettings(("winding_offset_mm",)))
    solved = res.design(obs[0], cal)
    assert solved.windings_mm == (11.0, 3.5)
    assert [r.friction_coefficient for r in solved.routes] == [0.1, 0.1]  # the calibration's mu, also over t0's own
    assert apply_calibration(d, None) is d


def test_records_of_one_two_motor_robot_are_one_group():
    d = design_from_dict(TWO)
    s = np.array([30.0, 60.0])
    records = [_record(d.with_windings(ws), np.zeros((2, 2)), s) for ws in ((20.0, 5.0), (10.0, 0.0))]
    other = design_from_dict({**TWO, "segments_mm": [31.0] + [30.0] * 5})
    records.append(_record(other, np.zeros((2, 2)), s))
    res = CalibrationResiduals(observations_from_records(records), FitSettings())
    assert res.groups == [[0, 1], [2]]


def test_fit_recovers_a_winding_offset_on_two_motors():
    d = design_from_dict({**TWO, "tendons": [{k: v for k, v in t.items() if k != "friction_coefficient"}
                                             for t in TWO["tendons"]]})
    rng = np.random.default_rng(5)
    s = representative_arclengths(d.length_mm, 9)
    records = []
    for ws in ((20.0, 5.0), (30.0, 12.0), (12.0, 20.0)):
        true = d.with_windings(tuple(1.5 + w for w in ws))
        pts = simulate(true, resolution_mm=5.0).point_at(s) + rng.normal(0.0, 0.05, (9, 2))
        records.append(_record(d.with_windings(ws), pts, s))
    res = fit_calibration(observations_from_records(records), FitSettings(("winding_offset_mm",), resolution_mm=5.0))
    assert res.calibration.winding_offset_mm == pytest.approx(1.5, abs=0.1)
    assert res.rms_after_mm < 0.1 < res.rms_before_mm
    assert res.calibration.fit["windings_mm"] == [[12.0, 20.0], [20.0, 5.0], [30.0, 12.0]]


def test_a_measurement_takes_the_way_all_moving_motors_slid(tmp_path):
    log = tmp_path / "exp.jsonl"
    append_record(log, {"type": "motion", "direction": "release"})
    append_record(log, {"type": "motion", "motors": [{"motor": 0, "direction": "wind"}, {"motor": 1, "direction": None}]})
    assert measure_direction(None, str(log)) == ("wind", "log")
    append_record(log, {"type": "motion", "motors": [{"motor": 0, "direction": "release"}, {"motor": 1, "direction": "wind"}]})
    assert measure_direction(None, str(log)) == ("wind", "log")  # disagreeing motors: not this one
    append_record(log, {"type": "motion", "motors": [{"motor": 0, "direction": "release"},
                                                     {"motor": 1, "direction": "release"}]})
    assert measure_direction(None, str(log)) == ("release", "log")
