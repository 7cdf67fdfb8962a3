"""Several tendons on the command line and in verify: simulate --pose K with a winding per motor, per-tendon results."""

from __future__ import annotations

import json

import numpy as np
import pytest

from cr_design.cli import main
from cr_design.io import design_from_dict
from cr_design.verify import verify

DESIGN = {
    "schema_version": 1, "segments_mm": [40, 50, 10, 35, 20, 25],
    "tendons": [{"offset_mm": 10.0, "crossings": [2], "motor": 0},
                {"offset_mm": -10.0, "end_disc": 4, "friction_coefficient": 0.1, "motor": 1}],
    "windings_mm": [12.0, 3.0],
    "poses": [{"target": "circle", "windings_mm": [12.0, 0.0]}, {"target": "sine", "windings_mm": [6.0, 5.0]}],
}


@pytest.fixture()
def design_file(tmp_path):
    path = tmp_path / "d.json"
    path.write_text(json.dumps(DESIGN))
    return path


def test_simulate_pose_winds_each_motor(design_file, tmp_path, capsys):
    out = tmp_path / "s.json"
    assert main(["simulate", str(design_file), "--pose", "2", "--resolution", "2.5", "--json", str(out)]) == 0
    doc = json.loads(out.read_text())
    assert doc["windings_mm"] == [6.0, 5.0] and len(doc["tendon_tensions_N"]) == 2
    assert all(t > 0 for t in doc["tendon_tensions_N"]) and len(doc["tendon_piece_tensions_N"][1]) == 4
    text = capsys.readouterr().out
    assert "winding     6 5 mm (one per motor)" in text and "tendon 1" in text and "ends at disc 4" in text
    # pose 1 leaves motor 1 unwound: its tendon is slack
    assert main(["simulate", str(design_file), "--pose", "1", "--resolution", "2.5", "--json", str(out)]) == 0
    assert json.loads(out.read_text())["tendon_tensions_N"][1] == 0.0


def test_simulate_refuses_a_single_winding_for_two_motors(design_file, capsys):
    assert main(["simulate", str(design_file), "--winding", "3"]) == 2
    assert "this design has 2 motors" in capsys.readouterr().err


def test_verify_compares_per_tendon():
    d = design_from_dict(DESIGN).at_pose(2)
    c = verify(d, start="straight", reduced_options={"resolution_mm": 2.5})
    assert c.agree, c.verdict
    assert c.tendon_tension_difference_N is not None and len(c.tendon_tension_difference_N) == 2
    assert np.max(np.abs(c.tendon_tension_difference_N)) / np.max(c.reference.tensions_N) < 5e-3
    assert c.piece_tension_difference_percent < 0.5 and "tension per tendon" in c.verdict
