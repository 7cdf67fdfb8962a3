"""Gravity on the batched solver (the kernels' station loads, cr_design.models.batch.gravity) against the
single-design reduced model: rod and disc weight in several in-plane directions, thin and rigid discs,
frictionless and on both slip branches, loops with reversals, and where the taut tendon goes slack
under the weight."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from cr_design.design import Design
from cr_design.errors import InputError
from cr_design.io import data_path, load_design
from cr_design.models import ReducedConfig, ReducedModel
from cr_design.models.batch import chain as ch
from cr_design.models.batch import friction_kernel, kernel
from cr_design.models.batch.friction import sweep_slip
from cr_design.models.batch.hysteresis import sweep_path
from cr_design.models.batch.lanes import NL, group_setup, group_work, lane_loads, residual_group
from cr_design.models.batch.newton import NEGATIVE_TENSION, PAST
from cr_design.models.batch.solver import applies, prepare_for, straight_start, sweep
from cr_design.models.reduced import friction as reduced_friction
from cr_design.models.reduced.problem import Prepared
from cr_design.models.reduced.topology import guide_holes
from tests.test_batch_friction import agree_with_single_model, taut_tensions

MM, REL = 1e-6, 1e-6  # the agreement asked for: centreline (mm), piece tensions (relative)
PUBLISHED = sorted(data_path("designs").glob("*.json"))
DISC_G = 3.0  # disc mass, g: ten times the default, so that the weight bends the rod by millimetres


def _heavy(design: Design, mu: float = 0.0, rigid: bool = False, w: float = 0.0) -> Design:
    discs = replace(design.discs, mass_g=DISC_G, rigid=rigid, thickness_mm=3.0 if rigid else design.discs.thickness_mm)
    return replace(design, winding_mm=w, discs=discs, tendon=replace(design.tendon, friction_coefficient=mu))


def _gravity(direction_deg: float) -> ReducedConfig:
    return ReducedConfig(gravity=True, gravity_direction_deg=direction_deg)


def frictionless_agree(design, ws, s, config):
    """Batched frictionless sweep vs cold single-design solves: (max deviation mm, max relative
    tension deviation, converged by (single, batch) per winding, statuses)."""
    res = sweep([design], np.asarray(ws)[None], s, config)
    dev = tdev = 0.0
    both = []
    for i, w in enumerate(ws):
        shape = ReducedModel(config).solve(replace(design, winding_mm=float(w)))
        both.append((shape.converged, bool(res.converged[0, i])))
        if shape.converged and res.converged[0, i]:
            dev = max(dev, float(np.abs(shape.point_at(s) - res.points_mm[0, i]).max()))
            tdev = max(tdev, abs(float(res.tension_N[0, i]) / shape.tension_N - 1.0))
    return dev, tdev, both, res.status[0]


@pytest.mark.parametrize("rigid", [False, True])
@pytest.mark.parametrize("direction_deg", [-90.0, 30.0])
def test_kernels_equal_the_single_design_shooting_systems_under_gravity(rigid, direction_deg):
    """With the weights the compiled residuals and forward-mode Jacobians (frictionless, and friction
    with slip and stick rows) equal the reduced model's CasADi shooting functions at an arbitrary point."""
    d = _heavy(Design(segments_mm=(25.0, 25.0, 45.0, 35.0, 20.0), crossings=(2, 4)), 0.2, rigid, 30.0)
    prob = Prepared(d, _gravity(direction_deg))
    assert prob.has_loads
    c = prepare_for([d], _gravity(direction_deg), friction=True)
    gw = c.loads()[0]
    k, nv = c.topology.n_intervals, len(c.vertex_side) - 1
    g, gc, vst = c.spacing[:, 0].copy(), c.compliant[:, 0].copy(), c.vertex_station[:, 0].copy()
    rng = np.random.default_rng(2)
    resid, jac, _ = prob.comp.shooting(False)
    z = rng.normal(0.0, 0.3, nv + 2)
    z[1] = 0.4
    r_ref, j_ref = np.asarray(resid(z, prob.pd, prob.pw)).ravel(), np.asarray(jac(z, prob.pd, prob.pw))
    r, J = np.zeros(nv + 2), np.zeros((nv + 2, nv + 2))
    kernel.evaluate(z, prob.targets[0], g, gc, vst, c.vertex_side, float(c.radius[0]), float(c.alpha[0] ** 2), True,
                    r, J, np.zeros((6, k + 1)), np.zeros((6, k + 1, nv + 2)), gw)
    weightless = np.zeros(nv + 2)
    kernel.evaluate(z, prob.targets[0], g, gc, vst, c.vertex_side, float(c.radius[0]), float(c.alpha[0] ** 2), False,
                    weightless, J.copy(), np.zeros((6, k + 1)), np.zeros((6, k + 1, nv + 2)))
    assert np.abs(weightless - r_ref).max() > 1e-3  # the weights matter at this point
    assert np.abs(r - r_ref).max() <= 1e-12 * max(1.0, float(np.abs(r_ref).max()))
    assert np.abs(J - j_ref).max() <= 1e-10 * max(1.0, float(np.abs(j_ref).max()))
    resid, jac, _ = reduced_friction.functions(prob)
    n = 2 * nv + 1
    z = rng.normal(0.0, 0.3, n)
    z[1:1 + nv] = rng.uniform(0.2, 0.5, nv)
    signs, held = rng.choice([-1.0, 1.0], nv - 1), (np.arange(nv - 1) % 2 == 0) * 1.0
    beyond = rng.uniform(0.1, 0.5, nv - 1)
    pf = reduced_friction.guide_parameters(signs, 0.2, held, beyond)
    r_ref, j_ref = np.asarray(resid(z, prob.pd, prob.pw, pf)).ravel(), np.asarray(jac(z, prob.pd, prob.pw, pf))
    r, J = np.zeros(n), np.zeros((n, n))
    friction_kernel.evaluate(z, prob.targets[0], g, gc, vst, c.vertex_side, float(c.radius[0]), float(c.alpha[0] ** 2),
                             0.2 * signs, held, beyond, True, r, J, np.zeros((6, k + 1)), np.zeros((6, k + 1, n)), gw)
    assert np.abs(r - r_ref).max() <= 1e-12 * max(1.0, float(np.abs(r_ref).max()))
    assert np.abs(J - j_ref).max() <= 1e-10 * max(1.0, float(np.abs(j_ref).max()))


def test_lanes_carry_each_designs_weights():
    """The lockstep march of a group, each lane with its own weights (lane_loads), gives each lane the
    residual of the single-design kernel with those weights."""
    designs = [_heavy(Design(segments_mm=s, crossings=(2, 4)), rigid=True) for s in
               ((25.0, 25.0, 45.0, 35.0, 20.0), (15.0, 45.0, 25.0, 50.0, 15.0), (35.0, 15.0, 45.0, 35.0, 20.0))]
    designs[1] = replace(designs[1], discs=replace(designs[1].discs, mass_g=0.3))
    c = prepare_for(designs, _gravity(-60.0))
    nb, n, k = c.size, c.n_unknowns, c.topology.n_intervals
    rng = np.random.default_rng(3)
    z = straight_start(c) + rng.normal(0.0, 0.05, (nb, n))
    z[:, 1] = [0.3, 0.5, 0.1]
    t = np.array([0.9, 0.85, 0.95])
    lane = np.arange(NL) % nb
    g, gc = np.ascontiguousarray(c.spacing.T)[lane], np.ascontiguousarray(c.compliant.T)[lane]
    vst = np.ascontiguousarray(c.vertex_station.T)[lane]
    M, IM = group_work(k)
    group_setup(g, gc, vst, c.vertex_side, c.radius[lane], (c.alpha**2)[lane], M, IM)
    gw = c.loads()
    for q in range(NL):
        lane_loads(q, gw[lane[q]], M)
    res = np.zeros((NL, n))
    residual_group(z[lane], t[lane], c.radius[lane], vst, c.vertex_side, np.ones(NL, dtype=np.bool_), M, IM,
                   np.zeros((NL, 6, n)), res)
    for b in range(nb):
        r = np.zeros(n)
        kernel.evaluate(z[b], t[b], g[b], gc[b], vst[b], c.vertex_side, float(c.radius[b]), float(c.alpha[b] ** 2),
                        False, r, np.zeros((n, n)), np.zeros((6, k + 1)), np.zeros((6, k + 1, n)), gw[b])
        assert np.abs(res[b] - r).max() <= 1e-13 * max(1.0, float(np.abs(r).max()))


@pytest.mark.parametrize("path", PUBLISHED, ids=lambda p: p.stem)
def test_published_designs_agree_under_gravity(path):
    """Each published design with heavy discs (three of them rigid, 3 mm thick), gravity at -90 deg,
    frictionless and with mu = 0.2 on both slip branches: each winding converges in both solvers or in
    neither (past the reach with friction), and they agree to 1e-6 mm and 1e-6 relative; the weight
    moves the centreline by millimetres."""
    base = load_design(path)
    s = np.linspace(0.0, base.length_mm, 7)
    ws = np.array([0.3, 0.7, 1.0]) * base.winding_mm
    rigid = path.stem in ("table2_circle", "table3_sine", "table4_b0606")
    config = _gravity(-90.0)
    d = _heavy(base, rigid=rigid)
    dev, tdev, both, _ = frictionless_agree(d, ws, s, config)
    assert all(b == (True, True) for b in both), both
    assert dev <= MM and tdev <= REL, (dev, tdev)
    free = sweep([d], ws[None], s, ReducedConfig())
    gravity = sweep([d], ws[None], s, config)
    assert np.abs(free.points_mm - gravity.points_mm).max() > 1.0
    for direction in ("wind", "release"):
        dev, tdev, both, _ = agree_with_single_model(_heavy(base, 0.2, rigid), ws, direction, s, config)
        assert all(a == b for a, b in both) and both[1] == (True, True), (direction, both)
        assert dev <= MM and tdev <= REL, (direction, dev, tdev)


@settings(max_examples=12, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(cuts=st.lists(st.integers(0, 20), min_size=4, max_size=4), crossings=st.sampled_from([(), (3,), (2, 4)]),
       mu=st.sampled_from([0.0, 0.1, 0.3]), rigid=st.booleans(), direction=st.sampled_from(["wind", "release"]),
       gravity_deg=st.floats(-170.0, -10.0))
def test_random_designs_agree_under_gravity(cuts, crossings, mu, rigid, direction, gravity_deg):
    """Random segmentations of a 150 mm rod, 0-2 crossings, thin or rigid discs, frictionless or on a
    slip branch, gravity in a random direction below the rod: every winding the batch converges,
    the single-design model converges too, to 1e-6 mm and 1e-6 relative; where the batch fails, the
    rest of the row is PAST or the tendon went slack under the weight."""
    parts = np.diff(np.concatenate([[0], np.sort(cuts), [20]]))
    d = _heavy(Design(segments_mm=tuple(float(v) for v in 5.0 * (2 + parts)), crossings=crossings), mu, rigid)
    ws = np.array([4.0, 12.0, 25.0, 40.0])
    s = np.linspace(0.0, 150.0, 7)
    config = _gravity(gravity_deg)
    if mu == 0.0:
        dev, tdev, both, status = frictionless_agree(d, ws, s, config)
    else:
        dev, tdev, both, status = agree_with_single_model(d, ws, direction, s, config)
    for (single, batched), code in zip(both, status):
        assert single or not batched, (both, status)
        assert batched or code in (PAST, NEGATIVE_TENSION) or not single, (both, status)
    assert sum(b for _, b in both) >= 2
    assert dev <= MM and tdev <= REL, (dev, tdev)


@pytest.mark.parametrize("rigid", [False, True])
def test_gravity_with_a_spring_tendon_and_per_guide_friction_agrees(rigid):
    """Gravity with an elastic tendon (k = 0.5 N/mm) and per-guide friction factors: the design settles
    under its weight with the tendon's own compliance and then winds; frictionless and on both slip
    branches each winding agrees with cold single-design solves to 1e-6 mm and 1e-6 relative, and the
    spring changes the shape by more than 0.1 mm (so a kernel that dropped it fails here)."""
    d = _heavy(Design(segments_mm=(50.0, 15.0, 20.0, 25.0, 30.0, 40.0), crossings=(3,)), rigid=rigid)
    s = np.linspace(0.0, d.length_mm, 7)
    ws = np.array([6.0, 15.0, 24.0])
    n_guides = len(guide_holes(d.n_segments, d.crossings, d.discs.rigid))
    config = replace(_gravity(-90.0), tendon="spring", tendon_stiffness_N_mm=0.5,
                     guide_friction_factors=tuple(0.6 + 0.15 * k for k in range(n_guides)))
    dev, tdev, both, _ = frictionless_agree(d, ws, s, config)
    assert all(b == (True, True) for b in both), both
    assert dev <= MM and tdev <= REL, (dev, tdev)
    stiff = sweep([d], ws[None], s, _gravity(-90.0))
    assert np.abs(sweep([d], ws[None], s, config).points_mm - stiff.points_mm).max() > 0.1
    for direction in ("wind", "release"):
        dev, tdev, both, _ = agree_with_single_model(_heavy(d, 0.2, rigid), ws, direction, s, config)
        assert all(b == (True, True) for b in both), (direction, both)
        assert dev <= MM and tdev <= REL, (direction, dev, tdev)


def test_a_tendon_slack_under_the_weight_fails_as_the_reduced_newton_does():
    """Gravity toward the main tendon's side (+90 deg): at w = 0 the weight pulls the rod toward that
    tendon, which goes slack (the antagonist holds the rod). The batch reports NEGATIVE_TENSION at
    every winding, frictionless and with friction; the reduced model's Newton fails there too (its
    default solver then leaves the state to IPOPT)."""
    d = _heavy(Design(segments_mm=(50.0, 15.0, 20.0, 25.0, 30.0, 40.0)))
    ws = np.array([3.0, 6.0])
    config = _gravity(90.0)
    res = sweep([d], ws[None], [0.0, 180.0], config)
    assert np.all(res.status == NEGATIVE_TENSION)
    fr = sweep_slip([_heavy(d, 0.2)], ws[None], [0.0, 180.0], "wind", config)
    assert np.all(fr.status == NEGATIVE_TENSION)
    newton = ReducedModel(replace(config, solver="newton"))
    assert not any(newton.solve(replace(d, winding_mm=float(w))).converged for w in ws)
    below = sweep([d], ws[None], [0.0, 180.0], _gravity(-90.0))  # the weight on the other side: both taut
    assert below.converged.all()


def test_loops_with_reversals_under_gravity_equal_the_reduced_sweep():
    """A wind-release-wind loop under the weight (the tendon sticking after each reversal) equals the
    reduced model's hysteresis sweep of the same path: 1e-6 mm, 1e-6 relative, the same stuck guides."""
    d = _heavy(Design(segments_mm=(25.0, 25.0, 45.0, 35.0, 20.0), crossings=(2, 4)), 0.2)
    row = np.concatenate([np.arange(2.0, 26.0, 3.0), np.arange(23.0, 4.0, -3.0), np.arange(7.0, 18.0, 3.0)])
    s = np.linspace(0.0, d.length_mm, 9)
    config = _gravity(-75.0)
    res, stuck = sweep_path([d], row[None], s, "wind", config)
    shapes = ReducedModel(config).sweep(d, row, direction="wind")
    assert res.converged.all() and all(sh.converged for sh in shapes)
    for i, (w, sh) in enumerate(zip(row, shapes)):
        assert np.abs(sh.point_at(s) - res.points_mm[0, i]).max() <= MM
        assert np.abs(res.tension_N[0, i] / taut_tensions(sh, w) - 1.0).max() <= REL
        assert [g + 1 for g in np.flatnonzero(stuck[0, i])] == sorted(sh.info.get("stuck_guides", []))
    assert stuck.any()


def test_gravity_is_accepted_and_a_mismatched_batch_refused():
    """`applies` takes gravity; a batch prepared without the weights for a config with gravity (and
    the other way round) and a path through w = 0 under gravity are refused with the field's name."""
    d = _heavy(Design(segments_mm=(50.0, 15.0, 20.0, 25.0, 30.0, 40.0)))
    config = _gravity(-90.0)
    assert applies(config) and applies(replace(config, tendon="spring")) and not applies(replace(config, solver="ipopt"))
    with pytest.raises(InputError, match="chain"):
        sweep([d], [[5.0]], [0.0], config, chain=ch.prepare([d]))
    with pytest.raises(InputError, match="chain"):
        sweep([d], [[5.0]], [0.0], ReducedConfig(), chain=prepare_for([d], config))
    with pytest.raises(InputError, match="windings_mm"):
        sweep_path([_heavy(d, 0.2)], [[5.0, 0.0, 5.0]], [0.0], "wind", config)
