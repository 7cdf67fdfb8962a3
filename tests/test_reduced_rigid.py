"""Rigid discs in the reduced model: the thin-disc limit, straight spans, guide holes at the faces,
friction at both faces, sweeps with hysteresis, agreement with the Exudyn model, bad input."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from cr_design.design import Design, Tendon
from cr_design.errors import InputError
from cr_design.io import load_design
from cr_design.models import ReducedModel
from cr_design.models.reduced.config import ReducedConfig
from cr_design.models.exudyn.friction import turn_angles
from cr_design.models.reduced.grid import station_grid
from cr_design.models.reduced.topology import Topology, hole_runs
from cr_design.shape_measures import centreline_distance
from tests.conftest import DESIGNS

AGREE_PERCENT = 0.1  # as the thin-disc agreement tests (test_exudyn_agreement, test_exudyn_friction_agreement)
PIECE_PERCENT = 1.0


def rigid(design: Design, thickness_mm: float = 3.0, mu: float = 0.0) -> Design:
    return replace(design, discs=replace(design.discs, rigid=True, thickness_mm=thickness_mm),
                   tendon=Tendon(friction_coefficient=mu))


def max_distance_mm(a, b) -> float:
    return float(np.max(centreline_distance(a, b)[1]))


def test_grid_has_a_station_at_every_face_and_2n_rigid_intervals():
    design = rigid(Design(segments_mm=(40.0, 30.0, 50.0), crossings=(2,), winding_mm=10.0))
    g = station_grid(design, 1.25)
    s = g.s_mm
    np.testing.assert_allclose(s[g.disc_index], design.disc_positions_mm)
    faces = [1.5, 38.5, 41.5, 68.5, 71.5, 118.5]  # base tip-side face, inner discs' two faces, tip base-side face
    np.testing.assert_allclose(s[g.guides], faces)
    assert len(g.rigid_intervals) == 2 * design.n_segments
    for k in g.rigid_intervals:  # every rigid interval lies inside a disc's span
        assert np.min(np.abs(design.disc_positions_mm - 0.5 * (s[k] + s[k + 1]))) == pytest.approx(0.75)
    assert s[g.crossing_index[0]] == pytest.approx(design.crossing_positions_mm[0])
    assert np.diff(s)[np.setdiff1d(np.arange(len(s) - 1), g.rigid_intervals)].max() <= 1.25 + 1e-12
    topo = Topology(3, (2,), g.n_intervals, True, False, True, True)
    assert topo.n_vertices == 2 * 3 + 1 and list(hole_runs(topo)) == [False, True, False, False, True, False]


@pytest.mark.parametrize("mu,direction", [(0.0, "wind"), (0.2, "wind"), (0.2, "release")])
def test_spans_stay_straight_and_the_tendon_meets_the_faces(mu, direction):
    design = rigid(load_design(DESIGNS / "table3_sine.json"), mu=mu)
    shape = ReducedModel().solve(design, direction=direction)
    assert shape.converged, shape.message
    g = station_grid(design, ReducedConfig().resolution_mm)
    theta = np.asarray(shape.info["theta_rad"])
    bend = np.diff(theta)
    assert np.max(np.abs(bend[g.rigid_intervals])) < 1e-12  # exactly straight over every span
    assert np.max(np.abs(bend)) > 1e-2  # while the rest bends
    # the guides sit at the faces, at offset R along the span's normal
    verts = shape.tendon_xy_mm
    topo_holes = hole_runs(Topology(design.n_segments, design.crossings, g.n_intervals, True, False, True, True))
    guides = [v for k, v in enumerate(verts) if k != 7]  # vertex 7: the crossing point (segment 4), before disc 4
    assert len(guides) == len(g.guides)
    xy = shape.xy_mm
    for v, k in zip(guides, g.guides):
        normal = np.array([-np.sin(theta[k]), np.cos(theta[k])])
        assert abs(abs((v - xy[k]) @ normal) - design.discs.radius_mm) < 1e-9
    assert np.linalg.norm(verts[7] - xy[g.crossing_index[0]]) < 1e-9
    runs = np.diff(verts, axis=0)
    for k in np.flatnonzero(topo_holes):  # the run inside each hole is the span's chord: length t
        assert np.linalg.norm(runs[k]) == pytest.approx(design.discs.thickness_mm, rel=1e-2)
    t = shape.piece_tensions_N
    assert len(t) == design.n_tendon_pieces
    if mu > 0:  # friction at both faces: T_piece / T_1 = exp(c mu (all turns before it, both faces))
        c = -1.0 if direction == "wind" else 1.0
        exps = np.cumsum(np.concatenate([[0.0], turn_angles(verts)]))
        pieces = np.flatnonzero(~topo_holes)
        np.testing.assert_allclose(t, t[0] * np.exp(c * mu * exps[pieces]), rtol=1e-7)
    else:
        np.testing.assert_allclose(t, shape.tension_N)


@pytest.mark.parametrize("mu", [0.0, 0.2])
def test_thin_rigid_discs_approach_the_thin_disc_model(mu):
    """The shape moves from the paper's model in proportion to the disc thickness, both with friction and without."""
    design = replace(load_design(DESIGNS / "table2_circle.json"), tendon=Tendon(friction_coefficient=mu))
    model = ReducedModel()
    base = model.solve(design)
    dists = []
    for t in (0.05, 0.5, 1.5):
        shape = model.solve(rigid(design, t, mu))
        assert shape.converged, shape.message
        dists.append(max_distance_mm(shape, base))
    assert dists[0] < 1e-3 * design.length_mm
    assert dists[2] / dists[1] == pytest.approx(3.0, rel=0.1)
    assert dists[1] / dists[0] == pytest.approx(10.0, rel=0.2)


def test_newton_and_ipopt_find_the_same_rigid_equilibrium():
    design = rigid(load_design(DESIGNS / "table4_b03.json"))
    a = ReducedModel(ReducedConfig(solver="newton")).solve(design)
    b = ReducedModel(ReducedConfig(solver="ipopt")).solve(design)
    assert a.converged and b.converged, (a.message, b.message)
    assert max_distance_mm(a, b) < 1e-4 * design.length_mm
    assert a.tension_N == pytest.approx(b.tension_N, rel=1e-5)
    assert a.info["l0_mm"] < design.tendon_length_mm  # the path starts and ends at the faces


def test_sweep_with_friction_has_hysteresis_and_the_loop_closes():
    design = rigid(load_design(DESIGNS / "table3_sine.json"), mu=0.2)
    model = ReducedModel()
    up = [4.0, 8.0, 12.0, 16.0, 20.0]
    ws = up + up[-2::-1] + up[1:]
    shapes = model.sweep(design, ws)
    assert all(s.converged for s in shapes), [s.message for s in shapes if not s.converged]
    assert shapes[5].info["direction"] == "release" and shapes[5].info["stuck_guides"]  # stuck after the reversal
    # branches differ: the same winding up and down gives different shapes
    assert max_distance_mm(shapes[1], shapes[7]) > 1.0
    # the loop closes: back up at the top, the wind branch again
    assert max_distance_mm(shapes[4], shapes[-1]) < 1e-6 * design.length_mm
    single = model.solve(design.with_winding(20.0), direction="wind")
    assert max_distance_mm(single, shapes[4]) < 1e-6 * design.length_mm
    # frictionless sweeps equal single solves, on both tendons
    free = rigid(load_design(DESIGNS / "table3_sine.json"))
    sweep = model.sweep(free, [5.0, 10.0, -5.0, -10.0])
    for w, s in zip([5.0, 10.0, -5.0, -10.0], sweep):
        assert s.converged and max_distance_mm(s, ReducedModel().solve(free.with_winding(w))) < 1e-6 * 180


@pytest.mark.parametrize("name,mu,direction,winding", [
    ("table2_circle", 0.0, "wind", None), ("table3_sine", 0.3, "release", None),
    ("table4_b03", 0.1, "wind", 60.0)])  # its published 83.5 mm is past the reach with 3 mm rigid discs
def test_rigid_discs_agree_with_the_exudyn_model(name, mu, direction, winding):
    from cr_design.models.exudyn.model import ExudynModel
    from cr_design.verify import compare_shapes

    design = rigid(load_design(DESIGNS / f"{name}.json"), mu=mu)
    if winding is not None:
        design = design.with_winding(winding)
    model = ExudynModel(reduced_resolution_mm=1.25)
    reduced = model.reduced_shape(design, direction)
    assert reduced.converged, reduced.message
    shape = model.solve(design, initial=reduced, direction=direction)
    assert shape.converged, shape.message
    assert "distance_to_reference_percent" in shape.info  # checked against the rigid-disc reduced shape
    c = compare_shapes(reduced, shape, AGREE_PERCENT)
    assert c.max_distance_percent <= AGREE_PERCENT, c.verdict
    assert len(reduced.tendon_xy_mm) == len(shape.tendon_xy_mm)
    np.testing.assert_allclose(shape.piece_tensions_N, reduced.piece_tensions_N, rtol=PIECE_PERCENT / 100)


def test_a_segment_not_longer_than_the_disc_is_an_input_error():
    design = rigid(Design(segments_mm=(40.0, 3.0, 50.0), winding_mm=10.0))
    with pytest.raises(InputError, match="segments_mm.*rigid.*segment 2"):
        ReducedModel().solve(design)


def test_the_batched_solver_takes_rigid_discs_and_agrees_with_the_single_design_model():
    """Rigid discs ride the batched solver (tests/test_batch_rigid.py checks it in depth): one
    published design with 3 mm rigid discs gives the reduced model's centreline."""
    from cr_design.models.batch.solver import sweep

    d = rigid(load_design(DESIGNS / "table2_circle.json"))
    batch = sweep([d], [[d.winding_mm]], [90.0, d.length_mm])
    assert batch.status[0, 0] == 0
    shape = ReducedModel().solve(d)
    assert np.allclose(batch.points_mm[0, 0, -1], shape.xy_mm[-1], atol=1e-6)
