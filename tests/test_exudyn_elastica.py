"""The Exudyn model started from the straight rod against an independent reference equilibrium:
the continuous elastica of :mod:`cr_design.models.reference.elastica` (scipy solve_ivp + root), itself solved
cold by continuation in w from the straight rod. Neither side uses the reduced model. Three designs
with no crossing, one and two: ``simulate --model exudyn --start straight`` within 0.15 % of L
(``benchmarks/exudyn_reference.py`` measures fifteen, published and random)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from cr_design.cli import main
from cr_design.design import Design, Discs
from cr_design.io import load_design, save_design
from cr_design.models.reference import elastica
from tests.conftest import DESIGNS

CASES = {
    "table2_clothoid": load_design(DESIGNS / "table2_clothoid.json"),
    "table3_hf": load_design(DESIGNS / "table3_hf.json"),
    "two_crossings": Design(segments_mm=(25.0, 40.0, 30.0, 20.0), crossings=(2, 3), discs=Discs(radius_mm=9.0),
                            winding_mm=12.0),
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_simulate_exudyn_straight_matches_the_elastica(name, tmp_path, capsys):
    design = CASES[name]
    path, out = tmp_path / "d.json", tmp_path / "shape.json"
    save_design(path, design)
    assert main(["simulate", str(path), "--model", "exudyn", "--start", "straight", "--json", str(out)]) == 0
    capsys.readouterr()
    doc = json.loads(out.read_text())
    assert doc["info"]["start"] == "straight"
    s, xy = np.asarray(doc["s_mm"]), np.column_stack([doc["x_mm"], doc["y_mm"]])
    ref = elastica.solve(design, s_eval_mm=s, steps=2)
    assert ref.converged, ref.message
    np.testing.assert_allclose(ref.s_mm, s)
    assert np.hypot(*(ref.xy_mm - xy).T).max() <= 0.0015 * design.length_mm
    assert doc["tension_N"] == pytest.approx(ref.piece_tensions_N[0], rel=1e-3)
    assert np.hypot(*xy[-1]) < 0.99 * design.length_mm  # really bent: the check is not of a straight rod
