"""Several tendons in the reduced model: closed forms and the legacy single tendon."""

from __future__ import annotations

import math

import numpy as np
import pytest

from cr_design.design import Design, TendonRoute
from cr_design.models.reduced import ReducedConfig, ReducedModel

SEGS = (40.0, 50.0, 10.0, 35.0, 20.0, 25.0)
CFG = ReducedConfig(resolution_mm=2.5)


@pytest.fixture(scope="module")
def legacy():
    return ReducedModel(CFG).solve(Design(SEGS, (2,), 16.342))


def test_two_tendons_on_one_route_and_motor_are_one_of_the_summed_tension(legacy):
    two = Design(SEGS, tendons=(TendonRoute(10.0, (2,)), TendonRoute(10.0, (2,))), winding_mm=16.342)
    s = ReducedModel(CFG).solve(two)
    assert s.converged, s.message
    assert np.abs(s.xy_mm - legacy.xy_mm).max() < 1e-8
    assert s.tensions_N.sum() == pytest.approx(legacy.tension_N, rel=1e-9)
    assert s.tensions_N[0] == pytest.approx(s.tensions_N[1], rel=1e-9)  # shared evenly


def test_one_entry_list_is_the_legacy_design_exactly(legacy):
    one = Design(SEGS, tendons=(TendonRoute(10.0, (2,), 6, None, 0),), winding_mm=16.342)
    s = ReducedModel(CFG).solve(one)
    assert np.array_equal(s.xy_mm, legacy.xy_mm) and s.tension_N == legacy.tension_N
    assert s.tensions_N.tolist() == [legacy.tension_N] and s.design == one


def test_a_tendon_on_the_other_side_bends_the_mirror_image(legacy):
    mirror = Design(SEGS, tendons=(TendonRoute(-10.0, (2,)),), winding_mm=16.342)
    s = ReducedModel(CFG).solve(mirror)
    assert s.converged, s.message
    assert np.abs(s.x_mm - legacy.x_mm).max() < 1e-8 and np.abs(s.y_mm + legacy.y_mm).max() < 1e-8
    assert s.tension_N == pytest.approx(legacy.tension_N, rel=1e-9)


@pytest.mark.parametrize("end", [2, 4])
def test_a_tendon_ending_at_disc_k_leaves_the_rod_above_k_straight(end):
    d = Design(SEGS, tendons=(TendonRoute(10.0, (), end), TendonRoute(-10.0, (), end, None, 1)), windings_mm=(6.0, 2.0))
    s = ReducedModel(CFG).solve(d)
    assert s.converged, s.message
    theta = np.asarray(s.info["theta_rad"])
    above = s.s_mm >= d.disc_positions_mm[end]
    assert np.ptp(theta[above]) < 1e-10 and abs(theta[above][0]) > 0.05  # bent below, straight above
    # the tendons' paths: each at its target (both taut)
    assert np.allclose(s.info["tendons_path_mm"], s.info["tendons_target_path_mm"], atol=1e-7)
    assert np.all(s.tensions_N > 0)


def test_an_unwound_motor_leaves_its_tendon_slack_and_changes_nothing():
    one = Design(SEGS, tendons=(TendonRoute(10.0, (3,), 5),), winding_mm=9.0)
    two = Design(SEGS, tendons=(TendonRoute(10.0, (3,), 5), TendonRoute(-10.0, (), 6, None, 1)), windings_mm=(9.0, -4.0))
    a, b = ReducedModel(CFG).solve(one), ReducedModel(CFG).solve(two)
    assert a.converged and b.converged
    assert b.tensions_N[1] == 0.0 and b.info["taut"] == [True, False]
    assert np.abs(a.xy_mm - b.xy_mm).max() < 1e-8 and b.tensions_N[0] == pytest.approx(a.tension_N, rel=1e-8)


def test_capstan_friction_per_tendon_on_its_own_pieces():
    d = Design(SEGS, tendons=(TendonRoute(10.0, (2,), None, 0.2), TendonRoute(-10.0, (4,), 5, 0.05, 1)),
               windings_mm=(10.0, 4.0))
    s = ReducedModel(CFG).solve(d, direction="wind")
    assert s.converged, s.message
    for verts, tens, mu in zip(s.tendon_vertices_mm, s.tendon_piece_tensions_N, (0.2, 0.05)):
        u = np.diff(verts, axis=0)
        turn = np.abs(np.arctan2(u[:-1, 0] * u[1:, 1] - u[:-1, 1] * u[1:, 0], np.sum(u[:-1] * u[1:], axis=1)))
        assert np.allclose(tens[1:] / tens[:-1], np.exp(-mu * turn), rtol=1e-8)
    released = ReducedModel(CFG).solve(d, direction="release")
    assert np.all(np.diff(released.tendon_piece_tensions_N[0]) > 0)  # releasing: the tension rises toward the tip
    assert math.isclose(s.tension_N, s.tensions_N[0]) and len(s.piece_tensions_N) == 7
