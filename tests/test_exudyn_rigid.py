"""Rigid discs in the Exudyn model: straight spans, guide holes at the faces, the thin-disc limit,
friction at both faces, bad input."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from cr_design.design import Design, Tendon
from cr_design.errors import InputError
from cr_design.io import load_design
from cr_design.models.exudyn.build import hermite_points
from cr_design.models.exudyn.friction import turn_angles
from cr_design.models.exudyn.model import ExudynModel
from cr_design.models.exudyn.rigid import rigid_mesh, rigid_routes
from tests.conftest import DESIGNS


def rigid(design: Design, thickness_mm: float = 3.0) -> Design:
    return replace(design, discs=replace(design.discs, rigid=True, thickness_mm=thickness_mm))


def test_mesh_has_a_node_at_every_face_and_the_route_meets_the_faces():
    design = rigid(Design(segments_mm=(40.0, 30.0, 50.0), crossings=(2,), winding_mm=10.0))
    mesh = rigid_mesh(design, 5.0)
    half = 1.5
    s_disc = design.disc_positions_mm
    for n, node in enumerate(mesh.disc_nodes):
        assert mesh.s_mm[node] == pytest.approx(s_disc[n])
        if 0 < n < design.n_segments:
            assert mesh.s_mm[node - 1] == pytest.approx(s_disc[n] - half)
            assert mesh.s_mm[node + 1] == pytest.approx(s_disc[n] + half)
    assert mesh.s_mm[mesh.crossing_nodes[0]] == pytest.approx(design.crossing_positions_mm[0])
    main, _ = rigid_routes(design, mesh)
    # pieces: base face -> disc 1, disc 1 -> crossing -> disc 2, disc 2 -> tip; two runs inside holes
    assert len(main.in_hole) == design.n_tendon_pieces + 2 and sum(main.in_hole) == 2
    assert main.base_xy_mm == (pytest.approx(half), 10.0)


@pytest.mark.parametrize("mu,direction", [(0.0, "wind"), (0.3, "release")])
def test_rigid_spans_stay_straight_and_the_tendon_runs_through_them(mu, direction):
    design = replace(rigid(load_design(DESIGNS / "table3_sine.json")), tendon=Tendon(friction_coefficient=mu))
    model = ExudynModel()
    shape = model.solve(design, direction=direction)
    assert shape.converged, shape.message
    # the Shape's stations: inside every span the centreline is a straight line of length t (or t/2)
    mesh = rigid_mesh(design, 5.0)
    for e in mesh.rigid_elements:
        a, b = mesh.s_mm[e], mesh.s_mm[e + 1]
        s = np.linspace(a, b, 5)
        pts = shape.point_at(s)
        chord = pts[-1] - pts[0]
        assert np.linalg.norm(chord) == pytest.approx(b - a, rel=2e-2)  # axial strain of the rod only
        normal = np.array([-chord[1], chord[0]]) / np.linalg.norm(chord)
        assert np.max(np.abs((pts - pts[0]) @ normal)) < 1e-9 * design.length_mm
    # the run inside each hole is parallel to the disc's tangent, at offset R
    verts = shape.tendon_xy_mm
    main, _ = rigid_routes(design, mesh)
    runs = np.diff(verts, axis=0)
    for k, inside in enumerate(main.in_hole):
        if inside:
            n = sum(1 for j in range(k) if main.in_hole[j]) + 1  # disc number
            angle = shape.disc_angle_rad[n]
            u = runs[k] / np.linalg.norm(runs[k])
            assert abs(u[0] * np.sin(angle) - u[1] * np.cos(angle)) < 1e-9
            assert np.linalg.norm(runs[k]) == pytest.approx(design.discs.thickness_mm, rel=2e-2)
            off = verts[k] - shape.disc_xy_mm[n]
            assert abs(abs(off @ np.array([-np.sin(angle), np.cos(angle)])) - design.discs.radius_mm) < 1e-9
    if mu > 0:  # friction at both faces: piece n+1 / piece n = exp(mu (phi_entry + phi_exit))
        t = shape.piece_tensions_N
        turns = turn_angles(verts)
        exps = np.cumsum(np.concatenate([[0.0], turns]))
        pieces = [k for k, inside in enumerate(main.in_hole) if not inside]
        np.testing.assert_allclose(t, t[0] * np.exp(mu * (exps[pieces] - exps[0])), rtol=1e-7)


def test_thin_rigid_discs_approach_the_thin_disc_model():
    """The shape moves from the paper's model in proportion to the disc thickness."""
    design = load_design(DESIGNS / "table2_circle.json")
    model = ExudynModel()
    base = model.solve(design)
    dists = []
    for t in (0.5, 1.5):
        shape = model.solve(rigid(design, t))
        assert shape.converged, shape.message
        assert shape.info["distance_to_reference_percent"] < 0.1  # checked against the reduced model's rigid discs
        dists.append(float(np.max(np.linalg.norm(shape.point_at(base.s_mm) - base.xy_mm, axis=1))))
    assert dists[0] < 0.5e-2 * design.length_mm
    assert dists[1] / dists[0] == pytest.approx(3.0, rel=0.1)


def test_a_segment_not_longer_than_the_disc_is_an_input_error():
    design = rigid(Design(segments_mm=(40.0, 3.0, 50.0), winding_mm=10.0))
    with pytest.raises(InputError, match="segments_mm.*rigid.*segment 2"):
        ExudynModel().solve(design)


def test_hermite_points_of_a_rigid_element_are_on_its_chord():
    """The constraint rows make the cubic a line: a unit check of the node coordinates it allows."""
    s = np.array([0.0, 3.0])
    q = np.array([[1.0, 2.0, 0.6, 0.8], [1.0 + 3.0 * 0.6, 2.0 + 3.0 * 0.8, 0.6, 0.8]])
    _, pts = hermite_points(s, q, 6)
    np.testing.assert_allclose(pts, np.array([1.0, 2.0]) + np.linspace(0, 3, 7)[:, None] * np.array([0.6, 0.8]),
                               atol=1e-12)
