"""Reduced model against closed forms and invariances (kernels, linear beam theory, scaling, mirror)."""

from __future__ import annotations

import math

import casadi as cs
import numpy as np
import pytest

from cr_design.design import Design, Rod
from cr_design.models import ReducedConfig, ReducedModel
from cr_design.models.reduced import kinematics as kin

RES = 2.5  # a resolution that keeps these tests fast; closed forms hold at any resolution


@pytest.mark.parametrize("k", [8, 32, 128])
def test_pure_end_moment_gives_a_circular_arc(k):
    """Minimizing sum EI/(2g) dtheta^2 - M theta_K: uniform dtheta, stations on a circle of radius EI/M."""
    length, ei, moment = 180.0, 326.7, 326.7 * math.pi / 180.0  # a half circle
    g = [length / k] * k
    th = cs.SX.sym("th", k)
    theta = [0.0] + [th[i] for i in range(k)]
    energy = kin.bending_energy(theta, g, ei) - moment * theta[-1]
    grad = cs.Function("grad", [th], [cs.gradient(energy, th)])
    uniform = np.arange(1, k + 1) * moment * g[0] / ei
    assert np.abs(np.asarray(grad(uniform))).max() < 1e-9  # it is the (unique, convex) minimum
    x, y = kin.chain_positions([0.0, *uniform], g, None, np)
    rho = ei / moment
    dtheta = moment * g[0] / ei
    # Exact: equal chords g cos(dtheta/2) turning by dtheta put the stations on a circle tangent to +x ...
    chord = g[0] * math.cos(dtheta / 2)
    radius = chord / (2 * math.sin(dtheta / 2))
    r = np.hypot(np.array(x), np.array(y) - radius)
    assert np.ptp(r) < 1e-9 * rho and abs(r.mean() - radius) < 1e-9 * rho
    # ... which approaches EI/M at second order.
    assert abs(radius - rho) / rho < 0.1 * dtheta**2


@pytest.mark.parametrize("segments", [(50, 15, 20, 25, 30, 40), (30,) * 6, (60, 60, 60)])
@pytest.mark.parametrize("axial", [True, False])
def test_small_winding_matches_linear_beam_theory(segments, axial):
    """w -> 0: uniform moment T R, w = T (R^2 L / EI + L / EA), tip angle T R L / EI, tip y T R L^2 / (2 EI)."""
    w = 0.01
    d = Design(segments_mm=segments, winding_mm=w)
    sh = ReducedModel(ReducedConfig(resolution_mm=RES, axial=axial)).solve(d)
    assert sh.converged, sh.message
    L, R = d.length_mm, d.discs.radius_mm
    ei, ea = d.rod.bending_stiffness_Nmm2, d.rod.axial_stiffness_N
    t_lin = w / (R**2 * L / ei + (L / ea if axial else 0.0))
    assert sh.tension_N == pytest.approx(t_lin, rel=2e-3)
    assert sh.disc_angle_rad[-1] == pytest.approx(t_lin * R * L / ei, rel=2e-3)
    assert sh.tip_mm[1] == pytest.approx(t_lin * R * L**2 / (2 * ei), rel=2e-3)
    curvature = np.diff(sh.disc_angle_rad) / np.diff(d.disc_positions_mm)
    assert np.ptp(curvature) < 2e-3 * curvature.mean()


def _tip_angle_from_tendon_length(n: int, d: float, R: float, path: float) -> float:
    """Tip angle of a constant-curvature rod whose +y chords (offset R) sum to ``path``."""
    def f(theta):
        return 2 * n * (d * n / theta - R) * math.sin(theta / (2 * n)) - path

    lo, hi = 1e-6, 2 * math.pi
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if f(lo) * f(mid) <= 0 else (mid, hi)
    return 0.5 * (lo + hi)


@pytest.mark.parametrize("n", [3, 6, 12])
def test_many_short_segments_approach_constant_curvature(n):
    """Equal segments (inextensible rod): equal bends; tip angle -> the constant-curvature tendon relation."""
    L, w = 180.0, 15.0
    d = Design(segments_mm=(L / n,) * n, winding_mm=w)
    sh = ReducedModel(ReducedConfig(resolution_mm=1.25, axial=False)).solve(d)
    assert sh.converged
    bends = np.diff(sh.disc_angle_rad)
    assert np.ptp(bends) < 1e-8
    expected = _tip_angle_from_tendon_length(n, L / n, d.discs.radius_mm, L - w)
    # The rod bows between discs; the deviations shrink like 1/N^2 (0.75 %, 0.08 %, 0.015 %).
    assert abs(sh.disc_angle_rad[-1] / expected - 1) < 0.07 / n**2
    kappa = np.diff(sh.info["theta_rad"]) / np.diff(sh.s_mm)
    assert np.ptp(kappa) / kappa.mean() < 3.5 / n**2


@pytest.mark.parametrize("name", ["table2_circle", "table3_sine", "table4_b0606"])
@pytest.mark.parametrize("modulus", [13.0, 52.0])
def test_modulus_scales_tension_not_shape(name, modulus):
    from cr_design.io import data_path, load_design

    d = load_design(data_path("designs", f"{name}.json"))
    soft = Design(d.segments_mm, d.crossings, d.winding_mm, Rod(youngs_modulus_MPa=modulus), d.discs)
    model = ReducedModel(ReducedConfig(resolution_mm=RES))
    a, b = model.solve(d), model.solve(soft)
    assert a.converged and b.converged
    assert np.abs(a.xy_mm - b.xy_mm).max() < 1e-7 * d.length_mm
    assert b.tension_N / a.tension_N == pytest.approx(modulus / 26.0, rel=1e-8)


def test_gravity_makes_the_shape_depend_on_modulus():
    d = Design(segments_mm=(50, 15, 20, 25, 30, 40), winding_mm=20.0)
    model = ReducedModel(ReducedConfig(resolution_mm=RES, gravity=True))
    stiff = model.solve(d)
    soft = model.solve(Design(d.segments_mm, winding_mm=20.0, rod=Rod(youngs_modulus_MPa=5.0)))
    free = ReducedModel(ReducedConfig(resolution_mm=RES)).solve(d)
    assert stiff.converged and soft.converged
    sag_stiff, sag_soft = free.tip_mm[1] - stiff.tip_mm[1], free.tip_mm[1] - soft.tip_mm[1]
    assert 0 < sag_stiff < sag_soft  # gravity (-y) pulls the tip down, more on a softer rod


@pytest.mark.parametrize("name", ["table2_clothoid", "table3_hf", "table4_b0912"])
def test_mirrored_winding_gives_the_mirrored_shape(name):
    from cr_design.io import data_path, load_design

    d = load_design(data_path("designs", f"{name}.json"))
    model = ReducedModel(ReducedConfig(resolution_mm=RES))
    a, b = model.solve(d), model.solve(d.mirrored())
    assert a.converged and b.converged
    assert np.abs(a.x_mm - b.x_mm).max() < 1e-8 and np.abs(a.y_mm + b.y_mm).max() < 1e-8
    assert b.antagonist_tension_N == pytest.approx(a.tension_N, rel=1e-9)
    assert b.tension_N == 0.0 and a.antagonist_tension_N == 0.0
    assert np.abs(b.antagonist_xy_mm * [1, -1] - a.tendon_xy_mm).max() < 1e-8
