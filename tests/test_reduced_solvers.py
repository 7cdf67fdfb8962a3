"""Reduced model: constraint and sign invariants, solver agreement, sweeps, warm starts, failures, config."""

from __future__ import annotations

import numpy as np
import pytest

from cr_design.design import Design, Rod
from cr_design.errors import InputError
from cr_design.io import data_path, load_design
from cr_design.models import ReducedConfig, ReducedModel, get_model, simulate
from cr_design.models.reduced.problem import Prepared as _Problem

from tests.conftest import PUBLISHED

RES = 2.5


def _design(name: str) -> Design:
    return load_design(data_path("designs", f"{name}.json"))


def _path(vertices: np.ndarray) -> float:
    return float(np.linalg.norm(np.diff(vertices, axis=0), axis=1).sum())


@pytest.mark.parametrize("name", PUBLISHED)
def test_published_designs_satisfy_the_constraints(name):
    d = _design(name)
    sh = ReducedModel(ReducedConfig(resolution_mm=RES)).solve(d)
    assert sh.converged, sh.message
    L, l0, w = d.length_mm, d.tendon_length_mm, d.winding_mm
    assert abs(_path(sh.tendon_xy_mm) - (l0 - w)) < 1e-6 * L  # the taut tendon's length is l0 - w
    assert sh.tension_N > 0
    assert _path(sh.antagonist_xy_mm) < l0 + w - 1e-3  # the fed tendon is slack ...
    assert sh.antagonist_tension_N == 0.0  # ... and carries nothing
    # Geometry of the read-out: holes at R on the disc normals, crossings on the centreline.
    sides = d.tendon_sides()
    holes = [v for i, v in enumerate(sh.tendon_xy_mm) if i not in _crossing_vertex_indices(d)]
    normals = np.column_stack([-np.sin(sh.disc_angle_rad), np.cos(sh.disc_angle_rad)])
    expected = sh.disc_xy_mm + d.discs.radius_mm * sides[:, None] * normals
    assert np.abs(np.array(holes) - expected).max() < 1e-9
    cross = [sh.tendon_xy_mm[i] for i in _crossing_vertex_indices(d)]
    if cross:
        assert np.abs(np.array(cross) - sh.point_at(d.crossing_positions_mm)).max() < 1e-9
    assert np.abs(sh.disc_xy_mm - sh.point_at(d.disc_positions_mm)).max() < 1e-9  # discs on stations
    assert len(sh.info["theta_rad"]) == len(sh.s_mm)


def _crossing_vertex_indices(d: Design) -> list[int]:
    out, i = [], 0
    for n in range(d.n_segments + 1):
        if n in d.crossings:
            out.append(i)
            i += 1
        i += 1
    return out


@pytest.mark.parametrize("name", ["table2_lemniscate", "table3_two_half_circles", "table4_b03"])
@pytest.mark.parametrize("options", [{}, {"tendon": "spring"}, {"gravity": True}, {"axial": False}])
def test_newton_fast_path_and_ipopt_give_the_same_equilibrium(name, options):
    d = _design(name)
    a = ReducedModel(ReducedConfig(resolution_mm=5.0, solver="newton", **options)).solve(d)
    b = ReducedModel(ReducedConfig(resolution_mm=5.0, solver="ipopt", **options)).solve(d)
    assert a.converged and b.converged, (a.message, b.message)
    assert a.info["solver"].startswith("newton") and b.info["solver"] == "ipopt"
    assert np.abs(a.xy_mm - b.xy_mm).max() < 1e-6
    assert a.tension_N == pytest.approx(b.tension_N, rel=1e-7)


def test_shooting_solution_solves_the_full_optimality_conditions():
    """Newton on the uncondensed KKT system (2K + 1 unknowns) does not move the shooting answer."""
    d = _design("table3_sine")
    model = ReducedModel(ReducedConfig(resolution_mm=5.0))
    sh = model.solve(d)
    prob = _Problem(d, model.config)
    state = model.remembered(prob.topology)
    z0 = np.concatenate([state.core, [state.lam_main]])
    z, ok, iters = prob.comp.kkt_newton(z0, prob.p)
    assert ok and iters <= 1
    assert np.abs(z - z0).max() < 1e-8 and sh.converged


@pytest.mark.parametrize("stiffness", [20.0, 2.0])
def test_spring_tendon_obeys_hookes_law(stiffness):
    d = _design("table2_circle")
    sh = ReducedModel(ReducedConfig(resolution_mm=RES, tendon="spring", tendon_stiffness_N_mm=stiffness)).solve(d)
    stiff = ReducedModel(ReducedConfig(resolution_mm=RES)).solve(d)
    assert sh.converged
    stretch = _path(sh.tendon_xy_mm) - (d.tendon_length_mm - d.winding_mm)
    assert sh.tension_N == pytest.approx(stiffness * stretch, rel=1e-6)
    assert 0 < sh.tension_N < stiff.tension_N  # a compliant tendon bends the rod less


def test_gravity_towards_the_tendon_side_slackens_it_and_loads_the_antagonist():
    """Weight along +y bends a soft rod toward +y by itself: the main tendon goes slack, the fed one taut."""
    d = Design(segments_mm=(30,) * 6, winding_mm=0.5, rod=Rod(youngs_modulus_MPa=2.0))
    sh = ReducedModel(ReducedConfig(resolution_mm=5.0, gravity=True, gravity_direction_deg=90.0)).solve(d)
    assert sh.converged, sh.message
    assert sh.tension_N == 0.0 and sh.antagonist_tension_N > 0.0
    assert _path(sh.tendon_xy_mm) < d.tendon_length_mm - d.winding_mm - 1e-3
    assert abs(_path(sh.antagonist_xy_mm) - (d.tendon_length_mm + d.winding_mm)) < 1e-6 * d.length_mm


def test_slack_rod_under_its_weight_is_a_linear_cantilever():
    """Both tendons slack (no antagonist, weight toward +y, w = 0) and a stiff rod: small deflection."""
    d = Design(segments_mm=(30,) * 6, winding_mm=0.0, rod=Rod(youngs_modulus_MPa=2600.0))
    sh = ReducedModel(ReducedConfig(resolution_mm=2.5, gravity=True, gravity_direction_deg=90.0,
                                    antagonist=False)).solve(d)
    assert sh.converged and sh.tension_N == 0.0
    L, ei, q, p = d.length_mm, d.rod.bending_stiffness_Nmm2, d.rod.weight_per_length_N_mm, d.discs.weight_N
    a = d.disc_positions_mm[1:]  # the base disc sits on the clamp
    tip = q * L**4 / (8 * ei) + float(np.sum(p * a**2 * (3 * L - a) / (6 * ei)))
    assert sh.tip_mm[1] == pytest.approx(tip, rel=5e-3)


def test_sweep_is_a_continuation_in_the_given_order():
    d = _design("table3_hf")
    ws = [0.0, 4.0, 8.0, 12.0, 16.0, 10.0, -6.0]
    model = ReducedModel(ReducedConfig(resolution_mm=RES))
    shapes = model.sweep(d, ws)
    assert [s.winding_mm for s in shapes] == ws
    assert all(s.converged for s in shapes)
    for s in shapes[1:]:
        alone = ReducedModel(ReducedConfig(resolution_mm=RES, warm_start=False)).solve(d.with_winding(s.winding_mm))
        assert np.abs(alone.xy_mm - s.xy_mm).max() < 1e-6
    assert shapes[-1].antagonist_tension_N > 0 and shapes[-1].tension_N == 0.0
    tensions = [s.tension_N for s in shapes[:5]]
    assert tensions == sorted(tensions)


def test_a_sweep_after_another_designs_sweep_past_its_reach_is_that_of_a_fresh_model():
    """The topology's remembered state (another design's, wound to its reach) must not spoil the
    next design's sweep: its first step goes on from the straight rod where that start fails."""
    from cr_design.optimize import study_problem

    p = study_problem("plain", "circle")
    first, second = p.base_design([6, 2, 4, 2, 13, 3], []), p.base_design([4, 7, 0, 9, 9, 1], [])
    model = ReducedModel(ReducedConfig())
    ws1 = [p.winding_mm(first, v) for v in p.w_grid.values[::4]]
    assert not model.sweep(first, ws1)[-1].converged  # past its reach
    ws2 = [p.winding_mm(second, v) for v in p.w_grid.values[:40:8]]
    after = model.sweep(second, ws2)
    fresh = ReducedModel(ReducedConfig()).sweep(second, ws2)
    assert all(s.converged for s in after) and all(s.converged for s in fresh)
    for a, b in zip(after, fresh):
        assert np.abs(a.xy_mm - b.xy_mm).max() < 1e-6


def test_warm_start_from_a_shape_converges_to_the_same_answer_faster():
    d = _design("table2_clothoid")
    cold = ReducedModel(ReducedConfig(resolution_mm=RES, warm_start=False))
    near = cold.solve(d.with_winding(d.winding_mm - 1.0))
    direct = cold.solve(d)
    warm = cold.solve(d, initial=near)
    assert warm.converged and np.abs(warm.xy_mm - direct.xy_mm).max() < 1e-6
    assert warm.iterations < direct.iterations


@pytest.mark.parametrize("solver", ["auto", "newton", "ipopt"])
def test_unreachable_winding_is_a_failed_shape_not_an_exception(solver):
    d = _design("table2_clothoid").with_winding(125.0)  # the last segment's chord collapses near 113 mm
    sh = ReducedModel(ReducedConfig(resolution_mm=5.0, solver=solver, max_iter=30)).solve(d)
    assert not sh.converged and sh.message != "ok"
    assert sh.tension_N == 0.0 and len(sh.x_mm) == len(sh.s_mm)


@pytest.mark.parametrize(("kwargs", "field"), [
    ({"resolution_mm": 0.0}, "resolution_mm"), ({"resolution_mm": float("nan")}, "resolution_mm"),
    ({"tendon": "rope"}, "tendon"), ({"tendon_stiffness_N_mm": -1.0}, "tendon_stiffness_N_mm"),
    ({"solver": "sqp"}, "solver"), ({"tol": 0.5}, "tol"), ({"max_iter": 0}, "max_iter"),
    ({"gravity": "yes"}, "gravity"), ({"gravity_direction_deg": float("inf")}, "gravity_direction_deg"),
])
def test_bad_configuration_names_the_field(kwargs, field):
    with pytest.raises(InputError, match=field):
        ReducedConfig(**kwargs)


def test_get_model_and_simulate():
    with pytest.raises(InputError, match="allowed: reduced, exudyn"):
        get_model("beam")
    with pytest.raises(InputError, match="resolution"):
        get_model("reduced", resolution=2.0)
    sh = simulate(_design("table2_circle"), resolution_mm=RES)
    assert sh.model == "reduced" and sh.converged
    assert np.degrees(sh.disc_angle_rad[-1]) == pytest.approx(190, abs=2)  # NOTES.md: about 190 deg
