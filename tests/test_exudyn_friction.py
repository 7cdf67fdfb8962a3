"""Capstan friction in the Exudyn model: closed forms, statics of its own shape, mu = 0, bad input.

The statics check reads only the Shape: the rod's bending moment EI kappa(s), from the sampled
centreline, must equal the moment of the tendon forces beyond s, each piece pulling its two end
points (the tendon vertices) toward each other with its own reported tension. So it fails if
Exudyn did not apply the tensions it reports. Its tolerance, 2 % of the largest moment, is the
curvature error of 5 mm ANCF elements (the frictionless model misses by 1.2 % on table4_b03 at
5 mm, 0.34 % at 2.5 mm: second order); wrong tensions miss by far more.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from cr_design.design import Design, Tendon
from cr_design.errors import InputError
from cr_design.io import load_design
from cr_design.models.exudyn.friction import capstan_ratios, turn_angles
from cr_design.models.exudyn.model import ExudynModel
from tests.conftest import DESIGNS

MOMENT_TOLERANCE = 2e-2


def with_mu(design: Design, mu: float) -> Design:
    return replace(design, tendon=Tendon(friction_coefficient=mu))


def bending_moment_mismatch(shape) -> float:
    """Largest |EI kappa(s) - M_tendon(s)| at the middle of every free piece, over max |M|."""
    s, xy = shape.s_mm, shape.xy_mm
    theta = np.unwrap(np.arctan2(np.diff(xy[:, 1]), np.diff(xy[:, 0])))
    mid = 0.5 * (s[1:] + s[:-1])
    kappa_s = 0.5 * (mid[1:] + mid[:-1])
    kappa = np.diff(theta) / np.diff(mid)
    verts = shape.tendon_xy_mm
    t = shape.piece_tensions_N
    e = np.diff(verts, axis=0)
    e /= np.linalg.norm(e, axis=1, keepdims=True)
    pulls = t[:, None] * e  # piece i pulls vertex i-1 by +pulls[i], vertex i by -pulls[i]
    forces = np.vstack([pulls[1:], np.zeros((1, 2))]) - pulls  # on vertices 1..P
    # arc length of each vertex: discs and crossing midpoints in base-to-tip order
    d = shape.design
    ends = [*d.disc_positions_mm[1:], *d.crossing_positions_mm]
    s_vert = np.sort(np.array(ends))
    ei = d.rod.bending_stiffness_Nmm2
    worst, scale = 0.0, 0.0
    bounds = np.concatenate([[0.0], s_vert])
    for a, b in zip(bounds[:-1], bounds[1:]):
        sc = 0.5 * (a + b)
        r = shape.point_at(sc)
        beyond = s_vert > sc
        arm = verts[1:][beyond] - r
        moment = float(np.sum(arm[:, 0] * forces[beyond, 1] - arm[:, 1] * forces[beyond, 0]))
        ek = ei * float(np.interp(sc, kappa_s, kappa))
        worst, scale = max(worst, abs(ek - moment)), max(scale, abs(moment))
    return worst / scale


@pytest.mark.parametrize("direction", ["wind", "release"])
def test_one_wrap_obeys_the_capstan_ratio(direction):
    """Two segments: one guide (disc 1) between the two pieces; T2 / T1 = exp(-+mu phi) with phi
    the turn of Exudyn's tendon there, and the path is l0 - w."""
    mu = 0.3
    design = with_mu(Design(segments_mm=(60.0, 60.0), winding_mm=25.0), mu)
    shape = ExudynModel().solve(design, direction=direction)
    assert shape.converged, shape.message
    a, b = np.diff(shape.tendon_xy_mm, axis=0)
    phi = np.arccos(np.dot(a, b) / np.linalg.norm(a) / np.linalg.norm(b))
    assert phi > 0.3  # a real wrap
    t1, t2 = shape.piece_tensions_N
    sign = -1.0 if direction == "wind" else 1.0
    assert t2 / t1 == pytest.approx(np.exp(sign * mu * phi), rel=1e-7)
    assert shape.tension_N == pytest.approx(t1)
    assert shape.info["tendon_path_mm"] == pytest.approx(design.tendon_length_mm - 25.0, abs=1e-6)
    assert bending_moment_mismatch(shape) < MOMENT_TOLERANCE


@pytest.mark.parametrize("name,mu,direction", [("table2_circle", 0.3, "wind"), ("table3_sine", 0.1, "release"),
                                               ("table4_b03", 0.3, "release")])
def test_the_rod_carries_each_piece_tension(name, mu, direction):
    """Every piece's tension follows the law on Exudyn's geometry, and the rod's bending moment is
    the moment of those piece tensions (plain, one and two crossings)."""
    design = with_mu(load_design(DESIGNS / f"{name}.json"), mu)
    shape = ExudynModel().solve(design, direction=direction)
    assert shape.converged, shape.message
    t = shape.piece_tensions_N
    assert t.shape == (design.n_tendon_pieces,)
    ratios = capstan_ratios(shape.tendon_xy_mm, mu, -1.0 if direction == "wind" else 1.0)
    np.testing.assert_allclose(t, t[0] * ratios, rtol=1e-7)
    assert np.all(np.diff(t) < 0) if direction == "wind" else np.all(np.diff(t) > -1e-12)
    assert bending_moment_mismatch(shape) < MOMENT_TOLERANCE


def test_the_statics_check_fails_on_wrong_tensions():
    """The moment check above can fail: the same shape with equal (frictionless) tensions misses."""
    design = with_mu(load_design(DESIGNS / "table2_circle.json"), 0.3)
    shape = ExudynModel().solve(design, direction="wind")
    wrong = replace(shape, segment_tensions_N=np.full(design.n_tendon_pieces, float(np.mean(shape.piece_tensions_N))))
    assert bending_moment_mismatch(wrong) > 5 * MOMENT_TOLERANCE


def test_mu_zero_is_the_frictionless_model_exactly():
    design = load_design(DESIGNS / "table3_hf.json")
    model = ExudynModel()
    base = model.solve(design)
    for direction in ("wind", "release"):
        shape = model.solve(with_mu(design, 0.0), direction=direction)
        assert shape.segment_tensions_N is None
        np.testing.assert_array_equal(shape.xy_mm, base.xy_mm)
        np.testing.assert_array_equal(shape.piece_tensions_N, np.full(design.n_tendon_pieces, base.tension_N))
    assert bending_moment_mismatch(base) < MOMENT_TOLERANCE  # the check holds for the frictionless model too


def test_branches_bracket_the_frictionless_tension():
    """Winding needs more tension at the base than without friction, releasing less."""
    design = load_design(DESIGNS / "table2_clothoid.json")
    model = ExudynModel()
    free = model.solve(design).tension_N
    wind = model.solve(with_mu(design, 0.2), direction="wind")
    release = model.solve(with_mu(design, 0.2), direction="release")
    assert release.tension_N < free < wind.tension_N
    assert wind.piece_tensions_N[-1] < free < release.piece_tensions_N[-1]


def test_turn_angles_closed_form():
    path = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [2.0, 2.0]])
    np.testing.assert_allclose(turn_angles(path), [np.pi / 2, np.pi / 4])
    np.testing.assert_allclose(capstan_ratios(path, 0.2, -1.0), np.exp(-0.2 * np.array([0, np.pi / 2, 3 * np.pi / 4])))


def test_bad_direction_is_an_input_error():
    design = Design(segments_mm=(60.0, 60.0), winding_mm=10.0)
    with pytest.raises(InputError, match="direction"):
        ExudynModel().solve(design, direction="sideways")


def test_a_negative_winding_is_the_mirror_image_with_friction_on_the_antagonist():
    design = with_mu(load_design(DESIGNS / "table3_sine.json"), 0.2)
    model = ExudynModel()
    plus = model.solve(design, direction="release")
    minus = model.solve(design.mirrored(), direction="release")
    assert plus.converged and minus.converged, (plus.message, minus.message)
    np.testing.assert_allclose(minus.xy_mm, plus.xy_mm * [1.0, -1.0], atol=1e-6)
    np.testing.assert_allclose(minus.info["antagonist_segment_tensions_N"], plus.piece_tensions_N, rtol=1e-6)
    np.testing.assert_array_equal(minus.piece_tensions_N, 0.0)  # the main tendon is slack
