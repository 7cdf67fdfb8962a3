"""Every failed reduced-model solve says why: beyond reach, slack tendon or solver failure."""

from __future__ import annotations

from dataclasses import replace

import pytest

from cr_design.design import Design, Discs
from cr_design.models import ReducedConfig, ReducedModel
from cr_design.failures import FAILURE_KINDS, classify, failure_kind, failure_message, solver_reason


def test_a_single_solve_past_the_reach_says_so():
    """A two-segment design wound to 0.66 l0: two guide holes meet at w = 30 mm (found by the sweep)."""
    base = Design(segments_mm=(30.0, 5.0), crossings=(2,), discs=Discs(radius_mm=19.92))
    d = base.with_winding(0.664 * base.tendon_length_mm)
    sh = ReducedModel().solve(d)
    assert not sh.converged and failure_kind(sh) == "beyond reach"
    assert sh.message.startswith("beyond the reach of this design")
    assert 25.0 < sh.info["reach_winding_mm"] < d.winding_mm
    # without the branch check the same solve is only a solver failure
    plain = ReducedModel(ReducedConfig(reach_check=False)).solve(d)
    assert not plain.converged and failure_kind(plain) == "solver failure"
    assert plain.message.startswith("solver failure: ")
    # below the reach the design solves
    assert ReducedModel().solve(base.with_winding(0.9 * sh.info["reach_winding_mm"])).converged


@pytest.mark.parametrize("message,kind", [
    ("beyond the reach of this design: two guide holes meet", "beyond reach"),
    ("newton: negative tension", "slack"),
    ("ipopt: main tendon longer than l0 - w", "slack"),
    ("ipopt: Maximum_Iterations_Exceeded", "solver failure"),
    ("newton: singular Jacobian", "solver failure"),
    ("no solution", "solver failure"),
])
def test_classification_and_prefix(message, kind):
    assert classify(message) == kind and kind in FAILURE_KINDS
    prefixed = failure_message(message)
    assert failure_message(prefixed) == prefixed  # idempotent
    assert classify(prefixed) == kind
    assert classify(message, reach_hint=True) == "beyond reach"


def test_failure_kind_of_a_converged_shape_is_none():
    sh = ReducedModel().solve(Design(segments_mm=(50.0, 50.0), winding_mm=5.0))
    assert sh.converged and failure_kind(sh) is None
    assert failure_kind(replace(sh, converged=False, message="slack tendon: newton: negative tension")) == "slack"


def test_solver_reason_keeps_the_kind_first():
    assert solver_reason("ipopt", "negative tension") == "ipopt: negative tension"
    reach = "beyond the reach of this design: tendon piece 1 reversed (two guide holes have passed each other)"
    assert solver_reason("ipopt", reach) == reach + " (ipopt)"
    assert classify(solver_reason("newton", reach)) == "beyond reach"


def test_a_fold_under_gravity_is_solved_from_the_weightless_equilibrium():
    """Ten segments, one crossing, wound to 0.58 l0 under gravity: the branch from the straight rod
    ends at a fold near w = 60 mm (the rod snaps through), and IPOPT from the straight rod fails;
    started from the weightless equilibrium at w, the solve with the weight converges, on a valid
    tension-only equilibrium with the tendon's path at l0 - w."""
    base = Design(segments_mm=(25.0, 60.0, 15.0, 25.0, 60.0, 60.0, 10.0, 10.0, 5.0, 60.0), crossings=(6,),
                  discs=Discs(radius_mm=7.5))
    d = base.with_winding(0.5815 * base.tendon_length_mm)
    sh = ReducedModel(ReducedConfig(gravity=True, warm_start=False)).solve(d)
    assert sh.converged, sh.message
    assert sh.info["start"] == "weightless" and sh.info["first_try"].startswith("solver failure")
    assert sh.tension_N > 0.0
    assert sh.info["tendon_path_mm"] == pytest.approx(d.tendon_length_mm - d.winding_mm, abs=1e-6)


def test_the_cache_of_built_topologies_is_bounded(monkeypatch):
    """A process that solves designs of many topologies keeps only the last CACHE_SIZE built
    (the least recently used go first), so it does not grow without bound; evicted ones rebuild."""
    from cr_design.models.reduced import compiled

    monkeypatch.setattr(compiled, "CACHE_SIZE", 2)
    monkeypatch.setattr(compiled, "_CACHE", compiled.OrderedDict())
    model = ReducedModel(ReducedConfig(resolution_mm=10.0))
    designs = [Design(segments_mm=(40.0,) * n, winding_mm=5.0) for n in (1, 2, 3)]
    first = [model.solve(d) for d in designs]
    assert len(compiled._CACHE) == 2 and all(s.converged for s in first)
    again = model.solve(designs[0])  # evicted: built again, same answer
    assert again.converged and abs(again.tip_mm - first[0].tip_mm).max() < 1e-9
