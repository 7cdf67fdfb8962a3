"""The Exudyn ANCF model against the reduced model: published designs, random designs, invariants.

The reduced model runs at 1.25 mm stations here (fixed, whatever its default): at 2.5 mm its own
discretization error reaches about 0.11 % of L on some published designs, which would blur a
0.1 % agreement test; test_reduced_converges_to_exudyn shows that it converges to the Exudyn shape
at second order.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from cr_design.design import Design, Rod
from cr_design.io import load_design
from cr_design.models.exudyn.model import ExudynModel
from cr_design.verify import compare_shapes
from tests.conftest import DESIGNS, PUBLISHED

RESOLUTION = 1.25
AGREE_PERCENT = 0.1


def exudyn(**kw) -> ExudynModel:
    return ExudynModel(reduced_resolution_mm=RESOLUTION, **kw)


def check_agreement(design: Design, gravity: bool) -> None:
    model = exudyn(gravity=gravity)
    reduced = model.reduced_shape(design)
    assert reduced.converged, reduced.message
    shape = model.solve(design, initial=reduced)
    assert shape.converged, shape.message
    assert shape.model == "exudyn" and shape.info["start"] == "reduced"
    c = compare_shapes(reduced, shape, AGREE_PERCENT)
    assert c.max_distance_percent <= AGREE_PERCENT, c.verdict
    main, anta = (0, 1) if design.winding_mm > 0 else (1, 0)
    tensions = (shape.tension_N, shape.antagonist_tension_N)
    ref_tensions = (reduced.tension_N, reduced.antagonist_tension_N)
    assert tensions[main] > 0
    assert abs(tensions[main] - ref_tensions[main]) <= 5e-3 * ref_tensions[main]
    # the wound tendon is taut at its length l0 - |w|; the fed one is slack, shorter than l0 + |w|
    l0, w = design.tendon_length_mm, abs(design.winding_mm)
    paths = (shape.info["tendon_path_mm"], shape.info["antagonist_path_mm"])
    assert paths[main] == pytest.approx(l0 - w, abs=1e-6 * design.length_mm)
    assert tensions[anta] == 0.0 and paths[anta] < l0 + w
    assert shape.disc_xy_mm.shape == (design.n_segments + 1, 2)
    np.testing.assert_allclose(shape.point_at(design.disc_positions_mm), shape.disc_xy_mm, atol=1e-9)


@pytest.mark.parametrize("gravity", [False, True], ids=["no-gravity", "gravity"])
@pytest.mark.parametrize("name", PUBLISHED)
def test_published_designs_agree_within_0_1_percent(name, gravity):
    check_agreement(load_design(DESIGNS / f"{name}.json"), gravity)


def random_design(seed: int) -> tuple[Design, bool]:
    """A random design on a published topology (so the reduced NLPs are shared), random w sign,
    R and gravity."""
    rng = np.random.default_rng(seed)
    n, crossings, length = [(6, (), 180), (6, (4,), 180), (6, (2,), 180), (5, (2, 4), 150)][seed % 4]
    units = length // 5
    cuts = np.sort(rng.choice(np.arange(2, units - 1, 2), size=n - 1, replace=False))
    segs = np.diff(np.concatenate([[0], cuts, [units]])) * 5.0
    if np.any(segs < 10):  # redraw deterministically until every segment is >= 10 mm
        return random_design(seed + 1000)
    radius = float(rng.uniform(8.0, 12.0))
    w = float(rng.uniform(0.08, 0.25) * length) * (-1.0 if rng.random() < 0.4 else 1.0)
    design = Design(segments_mm=tuple(segs), crossings=crossings, winding_mm=w)
    design = replace(design, discs=replace(design.discs, radius_mm=radius))
    return design, bool(rng.random() < 0.5)


@pytest.mark.parametrize("seed", range(6))
def test_random_designs_agree_within_0_1_percent(seed):
    design, gravity = random_design(seed)
    check_agreement(design, gravity)


@pytest.mark.parametrize("name", ["table4_b0606", "table3_sine"])
def test_reduced_converges_to_exudyn(name):
    """Halving the reduced model's stations cuts its distance to Exudyn about 4x (second order):
    Exudyn is the converged limit."""
    d = load_design(DESIGNS / f"{name}.json")
    shape = ExudynModel().solve(d)
    dist = {}
    for res in (2.5, 1.25):
        reduced = ExudynModel(reduced_resolution_mm=res).reduced_shape(d)
        dist[res] = compare_shapes(reduced, shape).max_distance_percent
    assert dist[1.25] < dist[2.5] / 3.0, dist


@pytest.mark.parametrize("name", ["table2_lemniscate", "table3_hf"])
def test_mirrored_design_gives_the_mirrored_shape(name):
    d = load_design(DESIGNS / f"{name}.json")
    a = exudyn().solve(d)
    b = exudyn().solve(d.mirrored())
    assert a.converged and b.converged, (a.message, b.message)
    np.testing.assert_allclose(b.x_mm, a.x_mm, atol=1e-6)
    np.testing.assert_allclose(b.y_mm, -a.y_mm, atol=1e-6)
    assert b.antagonist_tension_N == pytest.approx(a.tension_N, rel=1e-6) and b.tension_N == 0.0


def test_shape_does_not_depend_on_E_without_gravity_and_tension_scales_with_E():
    d = load_design(DESIGNS / "table3_two_half_circles.json")
    stiff = replace(d, rod=Rod(youngs_modulus_MPa=3 * d.rod.youngs_modulus_MPa))
    a, b = exudyn().solve(d), exudyn().solve(stiff)
    assert a.converged and b.converged
    np.testing.assert_allclose(b.xy_mm, a.xy_mm, atol=1e-6)
    assert b.tension_N == pytest.approx(3 * a.tension_N, rel=1e-6)


def test_gravity_sags_the_rod_and_depends_on_E():
    d = load_design(DESIGNS / "table2_clothoid.json")
    off, on = exudyn().solve(d), exudyn(gravity=True).solve(d)
    soft = exudyn(gravity=True).solve(replace(d, rod=Rod(youngs_modulus_MPa=13.0)))
    assert off.converged and on.converged and soft.converged
    sag, sag_soft = off.tip_mm[1] - on.tip_mm[1], off.tip_mm[1] - soft.tip_mm[1]
    assert sag > 0.5 and sag_soft > 1.5 * sag  # gravity pulls toward -y, more on a softer rod


def test_spring_tendon_agrees_with_the_reduced_spring_model():
    d = load_design(DESIGNS / "table2_circle.json")
    model = exudyn(tendon="spring", tendon_stiffness_N_mm=20.0)
    reduced = model.reduced_shape(d)
    shape = model.solve(d, initial=reduced)
    assert reduced.converged and shape.converged, (reduced.message, shape.message)
    assert compare_shapes(reduced, shape).max_distance_percent <= AGREE_PERCENT
    # the spring stretches by T / k beyond l0 - w
    stretch = shape.info["tendon_path_mm"] - (d.tendon_length_mm - d.winding_mm)
    assert stretch == pytest.approx(shape.tension_N / 20.0, rel=1e-6)
