"""Every failed reduced-model solve says why: beyond reach, slack tendon or solver failure."""

from __future__ import annotations

from dataclasses import replace

import pytest

from cr_design.design import Design, Discs
from cr_design.models import ReducedConfig, ReducedModel
from cr_design.models.outcome import FAILURE_KINDS, classify, failure_kind, failure_message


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
