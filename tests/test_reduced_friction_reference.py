"""The reduced model with friction against an independent friction equilibrium: the continuous
elastica of :mod:`cr_design.models.reference.elastica` (scipy solve_ivp + root), mu = 0.2, both directions,
four designs with 0-2 crossings and R 8.5-10 mm: centreline within 0.15 % of L, piece tensions
within 2 %."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from cr_design.design import Design, Discs, Tendon
from cr_design.io import data_path, load_design
from cr_design.models import ReducedModel
from cr_design.models.reference import elastica


def _design(name: str, radius_mm: float, mu: float = 0.2) -> Design:
    d = load_design(data_path("designs", f"{name}.json"))
    return replace(d, discs=replace(d.discs, radius_mm=radius_mm), tendon=Tendon(mu))


CASES = [("table2_circle", 10.0), ("table2_clothoid", 8.5), ("table3_hf", 9.0), ("table4_b0606", 9.5)]


@pytest.mark.parametrize("direction", ["wind", "release"])
@pytest.mark.parametrize("name, radius", CASES)
def test_reduced_matches_the_elastica_with_friction(name, radius, direction):
    d = _design(name, radius)
    sh = ReducedModel().solve(d, direction=direction)
    assert sh.converged, sh.message
    ref = elastica.solve(d, direction=direction, start=elastica.start_from_shape(sh), s_eval_mm=sh.s_mm)
    assert ref.converged, ref.message
    np.testing.assert_allclose(ref.s_mm, sh.s_mm)
    dist = np.hypot(ref.xy_mm[:, 0] - sh.x_mm, ref.xy_mm[:, 1] - sh.y_mm).max()
    assert dist <= 0.0015 * d.length_mm
    np.testing.assert_allclose(sh.segment_tensions_N, ref.piece_tensions_N, rtol=0.02)
    # friction matters at this scale: the branch is far from the frictionless equilibrium
    free = ReducedModel().solve(replace(d, tendon=Tendon()))
    assert np.hypot(free.x_mm - sh.x_mm, free.y_mm - sh.y_mm).max() > 5 * max(dist, 0.001 * d.length_mm)


def test_release_at_mu_zero_has_equal_piece_tensions_in_both_models():
    d = _design("table3_hf", 10.0, mu=0.0)
    sh = ReducedModel().solve(d, direction="release")
    ref = elastica.solve(d, direction="release", start=elastica.start_from_shape(sh), s_eval_mm=sh.s_mm)
    assert ref.converged, ref.message
    np.testing.assert_allclose(ref.piece_tensions_N, ref.piece_tensions_N[0], rtol=1e-12)
    np.testing.assert_allclose(sh.piece_tensions_N, sh.tension_N, rtol=1e-12)
    assert ref.piece_tensions_N[0] == pytest.approx(sh.tension_N, rel=0.02)


def test_the_reference_needs_no_start():
    # continuation in w from the straight rod lands on the same root as the start from the reduced model
    d = Design(segments_mm=(60.0, 60.0, 60.0), winding_mm=8.0, tendon=Tendon(0.3))
    cold = elastica.solve(d, direction="wind", steps=2)
    sh = ReducedModel().solve(d, direction="wind")
    warm = elastica.solve(d, direction="wind", start=elastica.start_from_shape(sh))
    assert cold.converged and warm.converged, (cold.message, warm.message)
    np.testing.assert_allclose(cold.xy_mm, warm.xy_mm, atol=1e-7)
    np.testing.assert_allclose(cold.piece_tensions_N, warm.piece_tensions_N, rtol=1e-7)
    # capstan ratio at each guide, on the reference's own geometry
    dv = np.diff(cold.tendon_xy_mm, axis=0)
    turns = np.abs(np.diff(np.arctan2(dv[:, 1], dv[:, 0])))
    t = cold.piece_tensions_N
    np.testing.assert_allclose(t[1:] / t[:-1], np.exp(-0.3 * turns), rtol=1e-6)
