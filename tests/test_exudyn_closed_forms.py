"""Exudyn's ANCF rod alone against closed forms, and mesh convergence of the robot model."""

from __future__ import annotations

import math

import numpy as np
import pytest

from cr_design.io import load_design
from cr_design.models.exudyn.build import hermite_points, make_mesh, solve_cantilever
from cr_design.models.exudyn.model import ExudynModel
from cr_design.shape_measures import centreline_distance
from tests.conftest import DESIGNS

L, EI, EA = 180.0, 326.7, 326.7


@pytest.mark.parametrize("turn", [0.5 * math.pi, math.pi, 1.5 * math.pi])
def test_pure_end_moment_bends_into_the_exact_arc(turn):
    """M = EI turn / L: the centreline is a circular arc of curvature turn / L (no axial force)."""
    kappa = turn / L
    s, xy, ok = solve_cantilever(L, EI, EA, 36, tip_moment_Nmm=EI * kappa, load_steps=8, per_element=4)
    assert ok
    exact = np.column_stack([np.sin(kappa * s) / kappa, (1 - np.cos(kappa * s)) / kappa])
    assert np.max(np.linalg.norm(xy - exact, axis=1)) < 1e-5 * L


@pytest.mark.parametrize("force", [1e-4, -2e-4])
def test_small_tip_load_matches_beam_theory(force):
    """y(s) = F s^2 (3L - s) / (6 EI); the load is small enough that the tip deflects ~1e-3 L."""
    s, xy, ok = solve_cantilever(L, EI, EA, 24, tip_force_N=(0.0, force), load_steps=1, per_element=3)
    assert ok
    linear = force * s**2 * (3 * L - s) / (6 * EI)
    tip = force * L**3 / (3 * EI)
    assert abs(tip) > 5e-4 * L  # not a trivially small deflection
    assert np.max(np.abs(xy[:, 1] - linear)) < 2e-3 * abs(tip)


def test_axial_tip_load_stretches_by_FL_over_EA():
    force = 2.0
    s, xy, ok = solve_cantilever(L, EI, EA, 12, tip_force_N=(force, 0.0), load_steps=1)
    assert ok
    np.testing.assert_allclose(xy[:, 0], s * (1 + force / EA), rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(xy[:, 1], 0.0, atol=1e-9)


def test_hermite_sampling_reproduces_a_cubic():
    """The cable's interpolation is exact for a cubic centreline y = c x^3 (x along the rod)."""
    s = np.linspace(0.0, 10.0, 4)
    c = 1e-3
    q = np.column_stack([s, c * s**3, np.ones_like(s), 3 * c * s**2])
    ss, pts = hermite_points(s, q, 5)
    np.testing.assert_allclose(pts[:, 1], c * ss**3, atol=1e-12)
    assert len(ss) == 3 * 5 + 1


@pytest.mark.parametrize("name", ["table3_two_half_circles", "table4_b0606"])
def test_mesh_is_consistent_with_the_design(name):
    d = load_design(DESIGNS / f"{name}.json")
    mesh = make_mesh(d, 5.0)
    np.testing.assert_allclose(mesh.s_mm[list(mesh.disc_nodes)], d.disc_positions_mm, atol=1e-9)
    np.testing.assert_allclose(mesh.s_mm[list(mesh.crossing_nodes)], d.crossing_positions_mm, atol=1e-9)
    assert np.all(np.diff(mesh.s_mm) <= 5.0 + 1e-9)


@pytest.mark.parametrize("name", ["table2_lemniscate", "table4_b03"])
def test_doubling_the_elements_changes_the_centreline_by_less_than_1e_2_percent(name):
    d = load_design(DESIGNS / f"{name}.json")
    a = ExudynModel(element_length_mm=5.0).solve(d)
    b = ExudynModel(element_length_mm=2.5).solve(d, initial=a)  # warm from the coarse mesh
    assert a.converged and b.converged, (a.message, b.message)
    assert b.info["elements"] == 2 * a.info["elements"]
    _, dist = centreline_distance(a, b)
    assert 100 * dist.max() / d.length_mm < 1e-2
    assert abs(a.tension_N - b.tension_N) < 1e-3 * a.tension_N


@pytest.mark.parametrize("disc_mass_g", [0.0, 0.3])
def test_own_weight_in_tonnes_and_mm_s2_matches_beam_theory(disc_mass_g):
    """A stiff rod under its weight (q = rho A g) and the disc weights (point loads W at s_i):
    tip deflection q L^4 / (8 EI) + sum W s_i^2 (3L - s_i) / (6 EI); checks the unit conversions."""
    from dataclasses import replace

    from cr_design.design import Design, Discs, Rod
    from cr_design.models.exudyn.build import GRAVITY_MM_S2, RobotSystem, static_settings

    d = Design(segments_mm=(60.0, 60.0, 60.0), rod=Rod(youngs_modulus_MPa=5000.0))
    d = replace(d, discs=Discs(mass_g=disc_mass_g))
    system = RobotSystem(d, make_mesh(d, 10.0), axial_stiffness_N=d.rod.axial_stiffness_N, rope_stiffness_N=(1.0, 1.0),
                         ropes=(False, False), gravity_mm_s2=(0.0, -GRAVITY_MM_S2))
    ok, _, msg = system.solve_static(static_settings(1e-10, 1e-8))
    assert ok, msg
    ei, length = d.rod.bending_stiffness_Nmm2, d.length_mm
    s = d.disc_positions_mm[1:]
    expected = d.rod.weight_per_length_N_mm * length**4 / (8 * ei) + np.sum(
        d.discs.weight_N * s**2 * (3 * length - s) / (6 * ei))
    tip = system.coordinates()[-1, 1]
    assert expected > 1e-3 * length
    assert -tip == pytest.approx(expected, rel=2e-3)
