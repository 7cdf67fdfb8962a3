"""Rigid discs on the batched solver (cr_design.models.batch) against the single-design reduced model:
the rod rigid over each disc's span, the guides at the disc faces, frictionless and with capstan
friction on both slip branches, and loops with reversals."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from cr_design.design import Design
from cr_design.io import data_path, load_design
from cr_design.models import ReducedConfig, ReducedModel
from cr_design.models.batch import chain as ch
from cr_design.models.batch import friction_kernel, kernel
from cr_design.models.batch.hysteresis import sweep_path
from cr_design.models.batch.lanes import NL, group_setup, group_work, residual_group
from cr_design.models.batch.newton import PAST
from cr_design.models.batch.solver import straight_start, sweep
from cr_design.models.reduced import friction as reduced_friction
from cr_design.models.reduced.problem import Prepared
from tests.test_batch_friction import agree_with_single_model, taut_tensions

MM, REL = 1e-6, 1e-6  # the agreement asked for: centreline (mm), tension (relative)
MODEL = ReducedModel(ReducedConfig())  # one model: its CasADi functions are built once per topology
PUBLISHED = sorted(data_path("designs").glob("*.json"))


def _rigid(design: Design, mu: float = 0.0, w: float = 0.0, thickness_mm: float = 3.0) -> Design:
    return replace(design, winding_mm=w, discs=replace(design.discs, rigid=True, thickness_mm=thickness_mm),
                   tendon=replace(design.tendon, friction_coefficient=mu))


def _frictionless(design, ws, s, cold=True, config=ReducedConfig()):
    """Batched sweep vs cold single-design solves (or, not ``cold``, the reduced model's sweep of the
    same row), both with ``config``: (max deviation mm, max relative tension deviation, converged by
    (single, batch) per winding, statuses)."""
    res = sweep([design], np.asarray(ws)[None], s, config)
    dev = tdev = 0.0
    both = []
    shapes = None if cold else ReducedModel(config).sweep(design, np.asarray(ws))
    for i, w in enumerate(ws):
        shape = ReducedModel(config).solve(replace(design, winding_mm=float(w))) if cold else shapes[i]
        both.append((shape.converged, bool(res.converged[0, i])))
        if shape.converged and res.converged[0, i]:
            dev = max(dev, float(np.abs(shape.point_at(s) - res.points_mm[0, i]).max()))
            tdev = max(tdev, abs(float(res.tension_N[0, i]) / shape.tension_N - 1.0))
    return dev, tdev, both, res.status[0]


@pytest.mark.parametrize("segments,crossings", [((50.0, 15.0, 20.0, 25.0, 30.0, 40.0), ()),
                                                ((25.0, 25.0, 45.0, 35.0, 20.0), (2, 4))])
def test_kernels_equal_the_single_design_shooting_systems(segments, crossings):
    """With rigid discs the compiled residuals and forward-mode Jacobians (frictionless and friction,
    slip and stick rows) equal the CasADi shooting functions of the reduced model at an arbitrary point."""
    d = _rigid(Design(segments_mm=segments, crossings=crossings), 0.2, 30.0)
    prob = Prepared(d, ReducedConfig())
    c = ch.prepare([d], friction=True)
    k, nv = c.topology.n_intervals, len(c.vertex_side) - 1
    g, gc, vst = c.spacing[:, 0].copy(), c.compliant[:, 0].copy(), c.vertex_station[:, 0].copy()
    assert np.count_nonzero(gc == 0.0) == 2 * d.n_segments
    rng = np.random.default_rng(1)
    resid, jac, _ = prob.comp.shooting(False)
    z = rng.normal(0.0, 0.3, nv + 2)
    z[1] = 0.4
    r_ref, j_ref = np.asarray(resid(z, prob.pd, prob.pw)).ravel(), np.asarray(jac(z, prob.pd, prob.pw))
    r, J = np.zeros(nv + 2), np.zeros((nv + 2, nv + 2))
    kernel.evaluate(z, prob.targets[0], g, gc, vst, c.vertex_side, float(c.radius[0]), float(c.alpha[0] ** 2), True,
                    r, J, np.zeros((6, k + 1)), np.zeros((6, k + 1, nv + 2)))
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
                             0.2 * signs, held, beyond, True, r, J, np.zeros((6, k + 1)), np.zeros((6, k + 1, n)))
    assert np.abs(r - r_ref).max() <= 1e-12 * max(1.0, float(np.abs(r_ref).max()))
    assert np.abs(J - j_ref).max() <= 1e-10 * max(1.0, float(np.abs(j_ref).max()))


def test_lanes_march_rigid_designs_to_the_residual_of_one_at_a_time():
    """The lockstep march of a group of rigid-disc designs (the rigid intervals selected without a
    branch) gives each marched lane the residual of the single-design kernel."""
    designs = [_rigid(Design(segments_mm=s, crossings=(2, 4))) for s in
               ((25.0, 25.0, 45.0, 35.0, 20.0), (15.0, 45.0, 25.0, 50.0, 15.0), (35.0, 15.0, 45.0, 35.0, 20.0))]
    c = ch.prepare(designs)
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
    res = np.zeros((NL, n))
    active = np.ones(NL, dtype=np.bool_)
    residual_group(z[lane], t[lane], c.radius[lane], vst, c.vertex_side, active, M, IM, np.zeros((NL, 6, n)), res)
    for b in range(nb):
        r = np.zeros(n)
        kernel.evaluate(z[b], t[b], g[b], gc[b], vst[b], c.vertex_side, float(c.radius[b]), float(c.alpha[b] ** 2),
                        False, r, np.zeros((n, n)), np.zeros((6, k + 1)), np.zeros((6, k + 1, n)))
        assert np.abs(res[b] - r).max() <= 1e-13 * max(1.0, float(np.abs(r).max()))


@settings(max_examples=15, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(cuts=st.lists(st.integers(0, 20), min_size=4, max_size=4), crossings=st.sampled_from([(), (3,), (2, 4)]),
       thickness=st.sampled_from([2.0, 3.0, 5.0]))
def test_random_rigid_designs_agree_frictionless(cuts, crossings, thickness):
    """Random segmentations of a 150 mm rod (5 mm grid, 0-2 crossings, discs 2-5 mm thick) wound up
    in 3 mm steps to and past their reach: both solvers' sweeps converge at the same windings (the
    batch marks the rest PAST), and agree to 1e-6 mm and 1e-6 relative on the tension. (In steps of
    25 mm the continuations may land on different equilibria of a long free segment, with thin
    discs too: (10, 10, 10, 10, 110) from 75 to 100 mm.)"""
    parts = np.diff(np.concatenate([[0], np.sort(cuts), [20]]))
    d = _rigid(Design(segments_mm=tuple(float(v) for v in 5.0 * (2 + parts)), crossings=crossings),
               thickness_mm=thickness)
    dev, tdev, both, status = _frictionless(d, np.arange(3.0, 100.0, 3.0), np.linspace(0.0, 150.0, 7), cold=False)
    for (single, batched), code in zip(both, status):
        assert single == batched or (code == PAST and not single), (both, status)
    assert dev <= MM and tdev <= REL, (dev, tdev)


@settings(max_examples=10, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(cuts=st.lists(st.integers(0, 20), min_size=4, max_size=4), crossings=st.sampled_from([(), (3,), (2, 4)]),
       mu=st.floats(0.05, 0.4), direction=st.sampled_from(["wind", "release"]), sign=st.sampled_from([1.0, -1.0]))
def test_random_rigid_designs_agree_with_friction(cuts, crossings, mu, direction, sign):
    """Random rigid-disc designs under friction on both slip branches, either tendon taut: both
    solvers converge at the same windings and agree to 1e-6 mm, 1e-6 relative on every piece."""
    parts = np.diff(np.concatenate([[0], np.sort(cuts), [20]]))
    d = _rigid(Design(segments_mm=tuple(float(v) for v in 5.0 * (2 + parts)), crossings=crossings), mu)
    dev, tdev, both, status = agree_with_single_model(d, sign * np.array([4.0, 12.0, 25.0, 40.0]), direction,
                                        np.linspace(0.0, 150.0, 7))
    for (single, batched), code in zip(both, status):
        assert single == batched or (code == PAST and not single), (both, status)
    assert dev <= MM and tdev <= REL, (dev, tdev)


@pytest.mark.parametrize("path", PUBLISHED, ids=lambda p: p.stem)
def test_published_designs_with_rigid_discs_agree(path):
    """Each published design with 3 mm rigid discs: frictionless up to its winding, and at mu = 0.2
    on both slip branches with either tendon taut, agrees with cold single-design solves."""
    base = load_design(path)
    s = np.linspace(0.0, base.length_mm, 7)
    w = base.winding_mm
    d = _rigid(base)
    dev, tdev, both, _ = _frictionless(d, np.array([0.3, 0.7, 1.0]) * w, s)
    assert all(b[0] == b[1] for b in both) and dev <= MM and tdev <= REL, (both, dev, tdev)
    for direction in ("wind", "release"):
        for sign in (1.0, -1.0):
            ws = sign * np.array([0.3, 0.7]) * w
            dev, tdev, both, _ = agree_with_single_model(_rigid(base, 0.2), ws, direction, s)
            assert all(b[0] == b[1] for b in both), (direction, sign, both)
            assert dev <= MM and tdev <= REL, (direction, sign, dev, tdev)


LOOP = np.concatenate([np.arange(2.0, 32.0, 3.0), np.arange(29.0, 0.0, -3.0), np.arange(4.0, 22.0, 3.0)])


@pytest.mark.parametrize("segments,crossings,mu,row", [
    ((50.0, 15.0, 20.0, 25.0, 30.0, 40.0), (), 0.2, LOOP),
    ((25.0, 25.0, 45.0, 35.0, 20.0), (2, 4), 0.3, -LOOP)])
def test_rigid_loops_with_reversals_equal_the_reduced_sweep(segments, crossings, mu, row):
    """Wind-release-wind loops with rigid discs: every winding, the stuck guides after each reversal
    and the piece tensions equal the reduced model's hysteresis sweep (1e-6 mm, 1e-6 relative)."""
    d = _rigid(Design(segments_mm=segments, crossings=crossings), mu)
    s = np.linspace(0.0, d.length_mm, 9)
    res, stuck = sweep_path([d], row[None], s, "wind")
    shapes = MODEL.sweep(d, row, direction="wind")
    assert res.converged.all() and all(sh.converged for sh in shapes)
    for i, (w, sh) in enumerate(zip(row, shapes)):
        assert np.abs(sh.point_at(s) - res.points_mm[0, i]).max() <= MM
        assert np.abs(res.tension_N[0, i] / taut_tensions(sh, w) - 1.0).max() <= REL
        assert [g + 1 for g in np.flatnonzero(stuck[0, i])] == sorted(sh.info.get("stuck_guides", []))
    assert stuck.any()
