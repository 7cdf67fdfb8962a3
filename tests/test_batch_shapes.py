"""The reduced model's sweep on the batched solver (`cr_design.models.batch.shapes`) against
``ReducedModel.sweep``: the same Shapes to 1e-6 mm and 1e-6 relative on the tensions."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from cr_design.io import load_design
from cr_design.models import ReducedModel
from cr_design.models.batch.shapes import chain_angles, covers, sweep_shapes
from cr_design.models.reduced.config import ReducedConfig

DESIGNS = ("table2_circle", "table3_sine", "table4_b0606")


def _design(name: str, mu: float = 0.0):
    d = load_design(f"data/designs/{name}.json")
    return replace(d, tendon=replace(d.tendon, friction_coefficient=mu))


def _paths(w: float) -> dict[str, tuple[np.ndarray, str, float]]:
    up, down = np.linspace(0.0, w, 9), np.linspace(w, 0.0, 9)[1:]
    return {
        "frictionless up": (up, "wind", 0.0),
        "frictionless loop": (np.concatenate([up, down]), "wind", 0.0),
        "frictionless both tendons": (np.concatenate([-0.5 * up[::-1], up[1:]]), "wind", 0.0),
        "friction wind": (0.8 * up, "wind", 0.2),
        "friction release": (0.8 * np.linspace(w, w / 8, 8), "release", 0.2),
        "friction loop": (0.8 * np.concatenate([up, down]), "wind", 0.2),
        "friction antagonist": (-0.5 * up, "wind", 0.2),
    }


def _check(batched, reduced) -> None:
    assert len(batched) == len(reduced)
    for b, r in zip(batched, reduced):
        assert r.converged and b.converged and b.winding_mm == r.winding_mm
        for field in ("x_mm", "y_mm", "disc_xy_mm", "tendon_xy_mm", "antagonist_xy_mm"):
            np.testing.assert_allclose(getattr(b, field), getattr(r, field), rtol=0, atol=1e-6, err_msg=field)
        np.testing.assert_allclose(b.disc_angle_rad, r.disc_angle_rad, rtol=0, atol=1e-8)
        scale = max(1e-3, float(np.max(np.abs(r.piece_tensions_N))))
        np.testing.assert_allclose(b.piece_tensions_N, r.piece_tensions_N, rtol=0, atol=1e-6 * scale)
        for t in ("tension_N", "antagonist_tension_N"):
            assert abs(getattr(b, t) - getattr(r, t)) <= 1e-6 * scale, t
        assert set(b.info) == set(r.info)
        for key in ("direction", "stuck_guides", "stations", "l0_mm"):
            assert b.info.get(key) == r.info.get(key), key
        np.testing.assert_allclose(b.info["theta_rad"], r.info["theta_rad"], rtol=0, atol=1e-8)
        np.testing.assert_allclose(b.info["axial_strain"], r.info["axial_strain"], rtol=0, atol=1e-10)


@pytest.mark.parametrize("name", DESIGNS)
@pytest.mark.parametrize("path", list(_paths(1.0)))
def test_the_batched_sweep_gives_the_reduced_models_shapes(name: str, path: str) -> None:
    d0 = _design(name)
    ws, direction, mu = _paths(d0.winding_mm)[path]
    d = _design(name, mu)
    config = ReducedConfig()
    batched = sweep_shapes(d, ws, direction, config, compile=True)
    assert batched is not None, "the batch covers this sweep"
    _check(batched, ReducedModel(config).sweep(d, ws, direction=direction))


def test_a_sweep_the_batch_does_not_cover_is_left_to_the_reduced_model() -> None:
    d = _design("table2_circle")
    ws = np.linspace(0.0, 10.0, 3)
    assert not covers(d, ws, "wind", ReducedConfig(gravity=True), compile=True)
    assert not covers(d, ws, "wind", ReducedConfig(solver="ipopt"), compile=True)
    assert sweep_shapes(d, ws, "wind", ReducedConfig(gravity=True), compile=True) is None


@pytest.mark.parametrize("axial", [True, False])
def test_the_chain_angles_are_recovered_from_the_station_positions(axial: bool) -> None:
    rng = np.random.default_rng(0)
    k = 40
    g = rng.uniform(0.5, 1.5, k)
    theta = np.concatenate([[0.0], np.cumsum(rng.normal(0.0, 0.3, k))])  # past +-pi: the branch is followed
    eps = rng.normal(0.0, 1e-3, k) if axial else np.zeros(k)
    c, s = np.cos(theta), np.sin(theta)
    d = 0.5 * (g * (1.0 + eps))[:, None] * np.column_stack([c[:-1] + c[1:], s[:-1] + s[1:]])
    xy = np.concatenate([np.zeros((1, 2)), np.cumsum(d, axis=0)])[None]
    th, strain = chain_angles(xy, g, axial)
    np.testing.assert_allclose(th[0], theta, atol=1e-12)
    np.testing.assert_allclose(strain[0], eps if axial else np.zeros(0), atol=1e-12)
