"""Exudyn's friction against the reduced model's (each solves its own), and ``verify --direction``.

The reduced model runs at 1.25 mm stations (as in test_exudyn_agreement). The default run takes
three published designs (no crossing, one, two), each mu and direction twice; ``benchmarks/bench_exudyn.py --friction`` prints
all nine at mu = 0.1 and 0.3, both directions.
"""

from __future__ import annotations

import inspect
import json
from dataclasses import replace

import numpy as np
import pytest

from cr_design.cli import main
from cr_design.design import Tendon
from cr_design.io import load_design, save_design
from cr_design.models import ReducedModel
from cr_design.models.exudyn.model import ExudynModel
from cr_design.verify import compare_shapes
from tests.conftest import DESIGNS

AGREE_PERCENT = 0.1
PIECE_PERCENT = 1.0
HAS_FRICTION = "direction" in inspect.signature(ReducedModel.solve).parameters
needs_reduced_friction = pytest.mark.skipif(not HAS_FRICTION, reason="the reduced model has no friction yet")


@needs_reduced_friction
@pytest.mark.parametrize("name,mu,direction", [
    ("table2_circle", 0.3, "wind"), ("table2_circle", 0.3, "release"),
    ("table3_two_half_circles", 0.1, "wind"), ("table3_two_half_circles", 0.3, "release"),
    ("table4_b03", 0.1, "release"), ("table4_b03", 0.3, "wind")])
def test_published_designs_agree_with_friction(name, mu, direction):
    design = replace(load_design(DESIGNS / f"{name}.json"), tendon=Tendon(friction_coefficient=mu))
    model = ExudynModel(reduced_resolution_mm=1.25)
    reduced = model.reduced_shape(design, direction)
    assert reduced.converged and reduced.segment_tensions_N is not None, reduced.message
    shape = model.solve(design, initial=reduced, direction=direction)
    assert shape.converged, shape.message
    assert "distance_to_reference_percent" in shape.info  # checked against the friction shape
    c = compare_shapes(reduced, shape, AGREE_PERCENT)
    assert c.max_distance_percent <= AGREE_PERCENT, c.verdict
    assert c.piece_tension_difference_percent <= PIECE_PERCENT
    np.testing.assert_allclose(shape.piece_tensions_N, reduced.piece_tensions_N, rtol=PIECE_PERCENT / 100)


@needs_reduced_friction
def test_verify_cli_direction_compares_piece_tensions(tmp_path, capsys):
    design = replace(load_design(DESIGNS / "table2_clothoid.json"), tendon=Tendon(friction_coefficient=0.2))
    path, out = tmp_path / "d.json", tmp_path / "c.json"
    save_design(path, design)
    assert main(["verify", str(path), "--direction", "release", "--json", str(out)]) == 0
    doc = json.loads(out.read_text())
    assert doc["direction"] == "release" and doc["friction_coefficient"] == 0.2
    assert len(doc["piece_tension_difference_N"]) == design.n_tendon_pieces
    assert doc["piece_tension_difference_percent"] < PIECE_PERCENT
    t_red, t_exu = (np.array(doc[k]["segment_tensions_N"]) for k in ("reduced", "exudyn"))
    assert np.all(np.diff(t_exu) > 0) and np.allclose(t_exu, t_red, rtol=PIECE_PERCENT / 100)
    assert "piece tensions" in capsys.readouterr().out


def test_verify_cli_bad_direction_is_one_line_exit_2(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["verify", str(DESIGNS / "table2_clothoid.json"), "--direction", "up"])
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--direction" in err[0] and "wind" in err[0] and "release" in err[0]
