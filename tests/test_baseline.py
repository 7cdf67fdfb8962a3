"""The constant-curvature baseline: closed forms and optimality."""

from __future__ import annotations

import math

import numpy as np
import pytest

from cr_design.baseline import arc_points, best_arc, baseline_error_percent
from cr_design.metrics import shape_error
from cr_design.targets import make_target

L = 180.0


@pytest.mark.parametrize("turn", [30.0, 180.0, 300.0])
def test_arc_points_lie_on_the_library_circle(turn):
    t = make_target(f"circle:turn_deg={turn}", L)
    s = np.linspace(0.0, L, 13)
    assert np.max(np.hypot(*(arc_points(math.radians(turn) / L, s) - t.points(s)).T)) < 1e-4


def test_straight_arc():
    s = np.array([0.0, 10.0, 50.0])
    assert np.allclose(arc_points(0.0, s), np.stack([s, 0 * s], axis=-1))


@pytest.mark.parametrize("turn", [45.0, 180.0, 270.0])
def test_a_circle_target_is_its_own_baseline(turn):
    fit = best_arc(make_target(f"circle:turn_deg={turn}", L), 6)
    assert fit.turn_deg == pytest.approx(turn, abs=0.01)
    assert fit.E_percent < 1e-4


@pytest.mark.parametrize(("spec", "m"), [("clothoid", 6), ("sine", 9), ("inchworm:b=0.606", 6)])
def test_best_arc_is_a_minimum(spec, m):
    target = make_target(spec, L)
    fit = best_arc(target, m)
    s, t_xy = target.representative_points(m)
    for k in np.linspace(-2 * math.pi / L, 2 * math.pi / L, 201):
        assert shape_error(arc_points(k, s), t_xy, L).E_percent >= fit.E_percent - 1e-9
    assert baseline_error_percent(spec, L, m) == pytest.approx(fit.E_percent)
    assert fit.E_percent > 1.0  # none of these is an arc
