"""The Exudyn model with friction against the independent friction equilibrium (the continuous
elastica of :mod:`cr_design.models.reference.elastica`, scipy solve_ivp + root): mu = 0.2, both directions,
four designs with 0-2 crossings and R 8.5-10 mm: centreline within 0.2 % of L, piece tensions
within 2 % (issue 15's "Done when"); mu = 0 in release gives equal piece tensions."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from cr_design.design import Design, Tendon
from cr_design.io import data_path, load_design
from cr_design.models.exudyn.model import ExudynModel

elastica = pytest.importorskip("cr_design.models.reference.elastica")

CASES = [("table2_circle", 10.0), ("table2_clothoid", 8.5), ("table3_hf", 9.0), ("table4_b0606", 9.5)]


def _design(name: str, radius_mm: float, mu: float = 0.2) -> Design:
    d = load_design(data_path("designs", f"{name}.json"))
    return replace(d, discs=replace(d.discs, radius_mm=radius_mm), tendon=Tendon(mu))


@pytest.mark.parametrize("direction", ["wind", "release"])
@pytest.mark.parametrize("name, radius", CASES)
def test_exudyn_matches_the_elastica_with_friction(name, radius, direction):
    d = _design(name, radius)
    model = ExudynModel()
    reduced = model.reduced_shape(d, direction)
    shape = model.solve(d, initial=reduced, direction=direction)
    assert shape.converged, shape.message
    ref = elastica.solve(d, direction=direction, start=elastica.start_from_shape(reduced), s_eval_mm=shape.s_mm)
    assert ref.converged, ref.message
    dist = float(np.hypot(ref.xy_mm[:, 0] - shape.x_mm, ref.xy_mm[:, 1] - shape.y_mm).max())
    assert dist <= 0.002 * d.length_mm
    np.testing.assert_allclose(shape.segment_tensions_N, ref.piece_tensions_N, rtol=0.02)


def test_release_at_mu_zero_has_equal_piece_tensions():
    d = _design("table3_hf", 10.0, mu=0.0)
    shape = ExudynModel().solve(d, direction="release")
    assert shape.converged, shape.message
    np.testing.assert_array_equal(shape.piece_tensions_N, np.full(d.n_tendon_pieces, shape.tension_N))
