"""Reduced model with capstan friction: the slip law on the solved geometry, mu = 0, closed forms,
hysteresis in sweeps (branches differ, stick after a reversal, the loop closes), bad input."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from cr_design.design import Design, Tendon
from cr_design.errors import InputError
from cr_design.io import data_path, load_design
from cr_design.models import ReducedConfig, ReducedModel
from cr_design.models.reduced import friction
from cr_design.models.reduced.problem import Prepared

RES = 2.5
CFG = ReducedConfig(resolution_mm=RES)
DESIGNS = ["table2_circle", "table3_hf", "table4_b0606"]  # 0, 1 and 2 crossings


def _design(name: str, mu: float = 0.2) -> Design:
    return replace(load_design(data_path("designs", f"{name}.json")), tendon=Tendon(mu))


def _turns(vertices: np.ndarray) -> np.ndarray:
    d = np.diff(vertices, axis=0)
    return np.abs(np.diff(np.unwrap(np.arctan2(d[:, 1], d[:, 0]))))


def _path(vertices: np.ndarray) -> float:
    return float(np.linalg.norm(np.diff(vertices, axis=0), axis=1).sum())


@pytest.mark.parametrize("direction, sign", [("wind", -1.0), ("release", 1.0)])
@pytest.mark.parametrize("name", DESIGNS)
def test_the_slip_law_holds_on_the_solved_geometry(name, direction, sign):
    d = _design(name)
    sh = ReducedModel(CFG).solve(d, direction=direction)
    assert sh.converged, sh.message
    t = sh.segment_tensions_N
    assert t.shape == (d.n_tendon_pieces,) and np.all(t > 0)
    assert sh.tension_N == pytest.approx(t[0])
    # the ratio at each guide is exp(-/+ mu phi) with phi measured on the returned tendon path
    np.testing.assert_allclose(t[1:] / t[:-1], np.exp(sign * 0.2 * _turns(sh.tendon_xy_mm)), rtol=1e-8)
    assert _path(sh.tendon_xy_mm) == pytest.approx(d.tendon_length_mm - d.winding_mm, abs=1e-7 * d.length_mm)
    free = ReducedModel(CFG).solve(replace(d, tendon=Tendon()))
    # wind: the motor pulls harder than without friction and the tip feels less; release: the reverse
    assert (t[0] - free.tension_N) * sign < 0 and (t[-1] - free.tension_N) * sign > 0


@pytest.mark.parametrize("name", DESIGNS)
def test_mu_zero_is_the_frictionless_model(name):
    d = _design(name, mu=0.0)
    model = ReducedModel(CFG)
    wind = model.solve(d, direction="wind")
    release = ReducedModel(CFG).solve(d, direction="release")
    assert wind.segment_tensions_N is None  # the frictionless path, unchanged
    np.testing.assert_array_equal(wind.x_mm, release.x_mm)
    np.testing.assert_array_equal(release.piece_tensions_N, np.full(d.n_tendon_pieces, release.tension_N))
    # the friction system itself at mu = 0 (release law) reproduces the frictionless equilibrium
    prob = Prepared(d, CFG)
    z_free = model.remembered(prob.topology).z
    state, _, why, _ = friction.slip(prob, 0.0, 1.0, [friction.expand(z_free) + 1e-3], lambda: z_free, CFG.tol)
    assert state is not None, why
    np.testing.assert_allclose(state.core, model.remembered(prob.topology).core, atol=1e-9)
    np.testing.assert_allclose(state.tensions_scaled(prob.radius) * prob.force_scale, wind.tension_N, rtol=1e-9)


@pytest.mark.parametrize("direction", ["wind", "release"])
def test_one_wrap_capstan_ratio(direction):
    # two segments: one guide (disc 1) between the two pieces, T2 / T1 = exp(-/+ mu phi)
    d = Design(segments_mm=(90.0, 90.0), winding_mm=25.0, tendon=Tendon(0.3))
    sh = ReducedModel(CFG).solve(d, direction=direction)
    assert sh.converged, sh.message
    (phi,) = _turns(sh.tendon_xy_mm)
    assert phi > 0.2
    sign = -1.0 if direction == "wind" else 1.0
    t1, t2 = sh.segment_tensions_N
    assert t2 / t1 == pytest.approx(np.exp(sign * 0.3 * phi), rel=1e-9)


def test_straight_rod_carries_no_tension():
    d = _design("table2_circle").with_winding(0.0)
    for direction in ("wind", "release"):
        sh = ReducedModel(CFG).solve(d, direction=direction)
        assert sh.converged
        np.testing.assert_array_equal(sh.segment_tensions_N, np.zeros(d.n_tendon_pieces))
        assert np.abs(sh.y_mm).max() == 0.0


def _tip_deg(shape) -> float:
    return float(np.degrees(shape.disc_angle_rad[-1]))


@pytest.mark.parametrize("name", ["table2_circle", "table3_hf"])
def test_hysteresis_loop(name):
    d = _design(name)
    up = list(np.arange(0.0, 21.0, 4.0))
    ws = [*up, *up[-2::-1], *up[1:]]  # 0..20, 16..0, 4..20
    shapes = ReducedModel(CFG).sweep(d, ws)
    assert all(s.converged for s in shapes), [s.message for s in shapes if not s.converged]
    n = len(up)
    # ascending: the wind branch; right after the reversal the tendon sticks
    assert [s.info["direction"] for s in shapes[1:n]] == ["wind"] * (n - 1)
    after = shapes[n]
    assert after.info["direction"] == "release" and after.info["stuck_guides"]
    # the tendon beyond a stuck guide keeps its length from the reversal
    top = shapes[n - 1]
    for g in after.info["stuck_guides"]:
        assert _path(after.tendon_xy_mm[g:]) == pytest.approx(_path(top.tendon_xy_mm[g:]), abs=1e-8)
    # the ratios of the stuck guides are within their slip bounds
    t = after.segment_tensions_N
    lr = np.log(t[1:] / t[:-1])[np.array(after.info["stuck_guides"]) - 1]
    bound = 0.2 * _turns(after.tendon_xy_mm)[np.array(after.info["stuck_guides"]) - 1]
    assert np.all(np.abs(lr) <= bound + 1e-9)
    # the branches differ at the same winding ...
    down_8 = shapes[ws.index(8.0, n)]
    up_8 = shapes[ws.index(8.0)]
    assert abs(down_8.segment_tensions_N[0] - up_8.segment_tensions_N[0]) > 0.05 * up_8.segment_tensions_N[0]
    # ... once every guide slips, the sweep is on the release branch exactly
    assert not down_8.info["stuck_guides"]
    branch = ReducedModel(CFG).solve(d.with_winding(8.0), direction="release")
    np.testing.assert_allclose(down_8.segment_tensions_N, branch.segment_tensions_N, rtol=1e-7)
    # the loop closes: back at the top on the wind branch
    np.testing.assert_allclose(shapes[-1].x_mm, top.x_mm, atol=1e-8)
    np.testing.assert_allclose(shapes[-1].segment_tensions_N, top.segment_tensions_N, rtol=1e-8)


def test_bad_direction():
    d = _design("table2_circle")
    with pytest.raises(InputError, match="direction"):
        ReducedModel(CFG).solve(d, direction="sideways")
    with pytest.raises(InputError, match="direction"):
        ReducedModel(CFG).sweep(d, [1.0, 2.0], direction="up")
