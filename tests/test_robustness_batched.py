"""The robustness analysis on the batched solver (`cr_design.robustness.evaluation.evaluate`):
the same E, best winding and outcome per robot as the single-design reduced model, and robots the
batch does not cover (rigid discs today) still solved, on the single-design model.

Costs (this machine, 2 cores shared): a few seconds each once Numba's cache holds the kernels
(about a minute each to compile them into a fresh cache).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

import cr_design as cr
from cr_design.models import get_model
from cr_design.robustness import FrictionRange, Tolerances, Uncertainty, scenarios
from cr_design.robustness.evaluation import evaluate
from tests.conftest import DESIGNS

CIRCLE = DESIGNS / "table2_circle.json"


def _robots(friction: FrictionRange | None, n: int, rigid: bool = False):
    design = cr.load_design(CIRCLE)
    if rigid:
        design = replace(design, discs=replace(design.discs, rigid=True))
    u = Uncertainty(friction, Tolerances(segment_mm=0.3, radius_mm=0.2, modulus_fraction=0.1))
    base = scenarios.nominal(design, u)
    return base, scenarios.robots(base, u, scenarios.draw(base, u, n, seed=3))


class _SingleForbidden:
    """A reduced model whose single-design solves raise: proves that every robot went to the batch."""

    def __init__(self):
        self._model = get_model("reduced")
        self.name, self.config, self.capabilities = self._model.name, self._model.config, self._model.capabilities

    def solve(self, *a, **k):
        raise AssertionError("a robot went to the single-design model")

    sweep = solve


@pytest.mark.parametrize("friction", [None, FrictionRange(0.1, 0.3)], ids=["frictionless", "mu 0.1-0.3"])
@pytest.mark.parametrize("retune", [False, True], ids=["own winding", "re-wound"])
def test_batched_agrees_with_the_single_design_model(friction, retune):
    """8 robots as built (d +-0.3, R +-0.2 mm, E +-10 %): E to 1e-6 %, the same best winding and kinds."""
    base, robots = _robots(friction, 8)
    target = cr.make_target("circle", base.length_mm)
    ws = [base.winding_mm + 0.5 * np.arange(-8, 9) for _ in robots] if retune else None
    a = evaluate(robots, target, 6, _SingleForbidden(), ws)
    b = evaluate(robots, target, 6, get_model("reduced"), ws, batched=False)
    assert a.kinds == b.kinds and all(k == "ok" for k in a.kinds)
    np.testing.assert_allclose(a.E_percent, b.E_percent, rtol=0, atol=1e-6)
    np.testing.assert_array_equal(a.best_index, b.best_index)
    np.testing.assert_allclose(a.winding_mm, b.winding_mm, rtol=0, atol=1e-12)


def test_a_row_through_zero_goes_to_the_single_design_model():
    """A re-winding row that crosses w = 0 is not one slip branch: those robots are solved one by one
    (the batch refuses the row), the others in the batch, and E agrees with the single-design path."""
    base, robots = _robots(None, 4)
    target = cr.make_target("circle", base.length_mm)
    ws = [np.array([-1.0, 1.0, 2.0])] + [base.winding_mm + np.arange(-2, 3) for _ in robots[1:]]
    a = evaluate(robots, target, 6, get_model("reduced"), ws)
    b = evaluate(robots, target, 6, get_model("reduced"), ws, batched=False)
    np.testing.assert_allclose(a.E_percent, b.E_percent, rtol=0, atol=1e-6)
    with pytest.raises(AssertionError, match="single-design"):
        evaluate(robots, target, 6, _SingleForbidden(), ws)


def test_rigid_discs_are_solved_where_the_batch_does_not_take_them():
    """Rigid 3 mm discs with friction: whichever path takes them, E equals the single-design model's."""
    base, robots = _robots(FrictionRange(0.19, 0.21), 2, rigid=True)
    target = cr.make_target("circle", base.length_mm)
    a = evaluate(robots, target, 6, get_model("reduced"))
    b = evaluate(robots, target, 6, get_model("reduced"), batched=False)
    assert all(k == "ok" for k in a.kinds)
    np.testing.assert_allclose(a.E_percent, b.E_percent, rtol=0, atol=1e-6)
