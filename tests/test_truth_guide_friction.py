"""Capstan friction per guide point in the reduced model (the truth's per-hole friction): closed forms."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from cr_design.design import Design, Tendon
from cr_design.errors import InputError
from cr_design.io import load_design
from cr_design.models import ReducedConfig, ReducedModel
from cr_design.models.reduced.topology import guide_holes
from tests.conftest import DESIGNS

CIRCLE = DESIGNS / "table2_circle.json"


def _design(mu: float, rigid: bool, winding_mm: float = 30.0) -> Design:
    d = load_design(CIRCLE)
    return replace(d, tendon=Tendon(friction_coefficient=mu), discs=replace(d.discs, rigid=rigid)).with_winding(winding_mm)


def _pieces(shape) -> tuple[np.ndarray, np.ndarray]:
    """(tension of each straight run, base to tip, N; the turn at each guide point between two runs, rad)."""
    verts = np.asarray(shape.tendon_xy_mm)
    d = np.diff(verts, axis=0)
    tension = shape.info.get("run_tensions_N") or shape.segment_tensions_N
    return np.asarray(tension, dtype=float), np.abs(np.diff(np.unwrap(np.arctan2(d[:, 1], d[:, 0]))))


@pytest.mark.parametrize("rigid", [False, True])
def test_equal_per_guide_coefficients_are_the_one_coefficient_exactly(rigid):
    """mu = 0.4 with every factor 0.5 (0.4 x 0.5 = 0.2 exactly) is mu = 0.2 to the last bit, on a
    solve and on a sweep with a reversal (stuck guides, their bounds)."""
    n = len(guide_holes(6, (), rigid))
    half = ReducedModel(ReducedConfig(guide_friction_factors=(0.5,) * n))
    today, per_guide = _design(0.2, rigid), _design(0.4, rigid)
    a, b = ReducedModel().solve(today), half.solve(per_guide)
    assert a.converged and b.converged
    assert np.array_equal(a.xy_mm, b.xy_mm) and np.array_equal(a.segment_tensions_N, b.segment_tensions_N)
    path = [10.0, 25.0, 35.0, 30.0, 22.0]
    sa = ReducedModel().sweep(today.with_winding(0.0), path)
    sb = ReducedModel(ReducedConfig(guide_friction_factors=(0.5,) * n)).sweep(per_guide.with_winding(0.0), path)
    assert all(s.converged for s in sa + sb) and sa[-1].info["direction"] == "release"
    assert all(np.array_equal(x.xy_mm, y.xy_mm) for x, y in zip(sa, sb))


@pytest.mark.parametrize("rigid", [False, True])
@pytest.mark.parametrize("direction, sign", [("wind", -1.0), ("release", 1.0)])
def test_capstan_law_holds_at_each_guide_with_its_own_coefficient(rigid, direction, sign):
    """T_{g+1} = T_g exp(-/+ mu f_g phi_g) at each guide point with its own factor, so the tip piece
    carries T_1 exp(-/+ mu sum f_g phi_g) (the capstan equation over the whole routing)."""
    mu = 0.25
    n = len(guide_holes(6, (), rigid))
    f = np.linspace(0.7, 1.3, n)[::-1]
    shape = ReducedModel(ReducedConfig(guide_friction_factors=tuple(f))).solve(_design(mu, rigid), direction=direction)
    assert shape.converged
    tension, turns = _pieces(shape)
    assert len(tension) == n + 1 and len(turns) == n
    np.testing.assert_allclose(tension[1:] / tension[:-1], np.exp(sign * mu * f * turns), rtol=1e-9)
    assert tension[-1] == pytest.approx(tension[0] * np.exp(sign * mu * np.sum(f * turns)), rel=1e-9)
    uniform = ReducedModel().solve(_design(mu, rigid), direction=direction)
    assert np.max(np.abs(uniform.xy_mm - shape.xy_mm)) > 0.1  # the factors move the rod


def test_guide_holes_name_each_guide_point_in_path_order():
    assert guide_holes(3, (), False) == (("disc", 1), ("disc", 2))
    assert guide_holes(3, (2,), False) == (("disc", 1), ("crossing", 2), ("disc", 2))
    assert guide_holes(3, (2,), True) == (("disc", 1), ("disc", 1), ("crossing", 2), ("disc", 2), ("disc", 2))


def test_bad_guide_factors_name_the_field():
    with pytest.raises(InputError, match=r"guide_friction_factors\[1\]: must be >= 0"):
        ReducedConfig(guide_friction_factors=(1.0, -0.1))
    model = ReducedModel(ReducedConfig(guide_friction_factors=(1.0, 1.0)))
    with pytest.raises(InputError, match="guide_friction_factors: this design's tendon has 5 guide points"):
        model.solve(_design(0.2, False))
