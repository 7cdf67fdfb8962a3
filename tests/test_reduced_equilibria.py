"""Reduced model: which equilibrium it returns under gravity, and the reach of a design in sweeps.

Under gravity a long, heavy rod with large guide offsets has several stable equilibria at the same
winding; the model returns the one on the branch that the robot follows when it settles under its
weight at w = 0 and is then wound (the design below is the Exudyn engineer's report: the old fast
path ended on a higher-energy branch). Past the reach of a design (two guide holes meet) a sweep
fails at once with the reach in the message, and windings below it still converge.
"""

from __future__ import annotations

import numpy as np
import pytest

from cr_design.design import Design, Discs
from cr_design.io import data_path, load_design
from cr_design.models import ReducedConfig, ReducedModel, get_model
from cr_design.failures import failure_kind
from cr_design.shape_measures import potential_energy_Nmm
from cr_design.verify import compare_shapes

HEAVY = Design(segments_mm=(25.0, 30.0, 55.0, 25.0, 20.0, 20.0, 50.0), discs=Discs(radius_mm=13.06),
               winding_mm=23.46)
#: IPOPT and Exudyn (a reported heavy design): tip (173.7, 81.8) mm, about 4.3 N mm.
HEAVY_TIP_MM = (173.69, 81.80)


def _pieces(vertices: np.ndarray) -> np.ndarray:
    return np.linalg.norm(np.diff(vertices, axis=0), axis=1)


@pytest.fixture(scope="module")
def heavy_ipopt():
    sh = ReducedModel(ReducedConfig(gravity=True, solver="ipopt")).solve(HEAVY)
    assert sh.converged, sh.message
    return sh


@pytest.mark.parametrize("solver", ["auto", "newton"])
def test_cold_fast_path_under_gravity_finds_the_settled_and_wound_branch(solver, heavy_ipopt):
    sh = ReducedModel(ReducedConfig(gravity=True, solver=solver)).solve(HEAVY)
    assert sh.converged and sh.info["solver"] == "newton", sh.message
    assert np.abs(sh.xy_mm - heavy_ipopt.xy_mm).max() < 1e-6  # mm
    assert sh.tension_N == pytest.approx(heavy_ipopt.tension_N, rel=1e-7)
    assert sh.tip_mm == pytest.approx(HEAVY_TIP_MM, abs=0.01)
    assert potential_energy_Nmm(sh, -90.0) == pytest.approx(4.29, abs=0.01)


def test_sweep_from_straight_under_gravity_ends_on_the_same_equilibrium(heavy_ipopt):
    ws = np.linspace(0.0, HEAVY.winding_mm, 12)
    shapes = ReducedModel(ReducedConfig(gravity=True)).sweep(HEAVY, ws)
    assert all(s.converged for s in shapes)
    assert np.abs(shapes[-1].xy_mm - heavy_ipopt.xy_mm).max() < 1e-6
    # w = 0: the rod hangs under its weight, held by the (taut) tendon, below the clamp's axis
    assert shapes[0].tip_mm[1] < -50.0 and shapes[0].tension_N > 0.0
    tips_y = [s.tip_mm[1] for s in shapes]
    assert tips_y == sorted(tips_y)  # winding lifts it monotonically on this branch


def test_answer_under_gravity_does_not_depend_on_what_was_solved_before(heavy_ipopt):
    model = ReducedModel(ReducedConfig(gravity=True))
    other = Design(segments_mm=(20.0, 35.0, 50.0, 30.0, 20.0, 20.0, 50.0), discs=Discs(radius_mm=13.06),
                   winding_mm=40.0)
    assert model.solve(other).converged
    sh = model.solve(HEAVY)  # same topology, another design: no warm start from it under loads
    assert sh.converged and np.abs(sh.xy_mm - heavy_ipopt.xy_mm).max() < 1e-6


def test_exudyn_agrees_with_the_reduced_model_under_gravity():
    red = ReducedModel(ReducedConfig(gravity=True)).solve(HEAVY)
    ex = get_model("exudyn", gravity=True).solve(HEAVY)
    assert red.converged and ex.converged, (red.message, ex.message)
    assert compare_shapes(ex, red).max_distance_percent < 0.1  # % of L


def _design(name: str) -> Design:
    return load_design(data_path("designs", f"{name}.json"))


@pytest.mark.parametrize("name", ["table2_clothoid", "table4_b0912"])
def test_sweep_past_the_reach_fails_at_once_and_says_where_the_reach_is(name):
    d = _design(name)
    cfg = ReducedConfig(resolution_mm=2.5)
    ws = np.arange(0.0, 126.0)
    shapes = ReducedModel(cfg).sweep(d, ws)
    ok = [s.converged for s in shapes]
    first = ok.index(False)
    assert all(ok[:first]) and not any(ok[first:]) and 90 < first < 120
    beyond = shapes[first:]
    assert all(s.message.startswith("beyond the reach of this design") for s in beyond)
    reach = beyond[0].info["reach_winding_mm"]
    assert ws[first - 1] < reach <= ws[first]
    assert beyond[0].info["min_path_mm"] == pytest.approx(d.tendon_length_mm - reach, abs=1e-9)
    assert f"{d.tendon_length_mm - reach:.2f} mm" in beyond[0].message
    # The last converged shape has its shortest tendon piece nearly closed ...
    assert _pieces(shapes[first - 1].tendon_xy_mm).min() < 0.1 * d.discs.radius_mm
    # ... and, solved on its own, just inside the reach converges, just outside it does not.
    inside = ReducedModel(cfg).solve(d.with_winding(reach - 0.1))
    assert inside.converged, inside.message
    assert _pieces(inside.tendon_xy_mm).min() < 0.1  # mm
    outside = ReducedModel(cfg).solve(d.with_winding(reach + 0.3))
    assert not outside.converged


def test_windings_below_the_reach_still_converge_after_it_and_the_antagonist_has_one_too():
    d = _design("table2_clothoid")  # plain: the antagonist is the mirror image, same reach
    ws = [100.0, 110.0, 112.0, 113.0, 118.0, 125.0, 105.0, 0.0, -100.0, -110.0, -112.0, -113.0, -120.0]
    shapes = ReducedModel(ReducedConfig(resolution_mm=2.5)).sweep(d, ws)
    ok = dict(zip(ws, (s.converged for s in shapes)))
    assert all(ok[w] for w in (100.0, 110.0, 112.0, 105.0, 0.0, -100.0, -110.0, -112.0))
    assert not any(ok[w] for w in (113.0, 118.0, 125.0, -113.0, -120.0))
    by_w = dict(zip(ws, shapes))
    assert "tendon path cannot shorten past l0 - w" in by_w[118.0].message
    assert "antagonist's path cannot shorten past l0 + w" in by_w[-120.0].message
    assert by_w[-113.0].info["reach_winding_mm"] == pytest.approx(-by_w[113.0].info["reach_winding_mm"], abs=0.05)
    mirrored = ReducedModel(ReducedConfig(resolution_mm=2.5)).solve(d.with_winding(-110.0))
    assert np.abs(mirrored.xy_mm - by_w[-110.0].xy_mm).max() < 1e-6


@pytest.mark.parametrize("solver", ["auto", "newton", "ipopt"])
def test_a_crossed_state_past_the_pinch_is_not_an_answer(solver):
    """b0912 at 103 mm: Newton can converge to a state whose guide holes have passed each other."""
    sh = ReducedModel(ReducedConfig(resolution_mm=2.5, solver=solver)).solve(_design("table4_b0912").with_winding(103.0))
    assert not sh.converged and sh.message != "ok"
    if solver != "ipopt":  # Newton lands on the crossed state: a reach, told first in the message, not a solver failure
        assert failure_kind(sh) == "beyond reach" and sh.message.startswith("beyond the reach of this design"), sh.message
