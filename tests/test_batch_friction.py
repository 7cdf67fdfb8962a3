"""The batched solver with capstan friction (cr_design.models.batch.friction) against the single-design
reduced model's friction solves and sweeps, on both slip branches and for both taut tendons."""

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
from cr_design.models.batch import friction_kernel
from cr_design.models.batch.friction import sweep_slip
from cr_design.models.batch.hysteresis import sweep_path
from cr_design.models.batch.newton import NO_CONVERGENCE, OK, PAST, REVERSED
from cr_design.models.reduced import friction as reduced_friction
from cr_design.models.reduced.problem import Prepared

MM, REL = 1e-6, 1e-6  # the agreement asked for: centreline (mm), piece tensions (relative)
MODEL = ReducedModel(ReducedConfig())  # one model: its CasADi functions are built once per topology
PUBLISHED = sorted(data_path("designs").glob("*.json"))


def _with_mu(design: Design, mu: float, w: float = 0.0) -> Design:
    return replace(design, winding_mm=w, tendon=replace(design.tendon, friction_coefficient=mu))


def taut_tensions(shape, w):
    """The reduced model's piece tensions of the taut tendon (the antagonist's where w < 0)."""
    return np.asarray(shape.segment_tensions_N if w > 0 else shape.info["antagonist_segment_tensions_N"])


def agree_with_single_model(design, ws, direction, s, setting=None):
    """Batched sweep vs cold single-design solves at each winding: (max deviation mm, max relative
    tension deviation, converged by both, statuses). ``setting``: None (the default model), a
    ReducedModel (its config, solves on it) or a ReducedConfig (a fresh reduced model of that config
    for each winding, nothing remembered)."""
    fresh = isinstance(setting, ReducedConfig)
    config = setting if fresh else (MODEL if setting is None else setting).config
    res = sweep_slip([design], np.asarray(ws)[None], s, direction, config)
    dev = tdev = 0.0
    both = []
    for i, w in enumerate(ws):
        model = ReducedModel(config) if fresh else (MODEL if setting is None else setting)
        shape = model.solve(replace(design, winding_mm=float(w)), direction=direction)
        both.append((shape.converged, bool(res.converged[0, i])))
        if shape.converged and res.converged[0, i]:
            dev = max(dev, float(np.abs(shape.point_at(s) - res.points_mm[0, i]).max()))
            ref = taut_tensions(shape, w)
            tdev = max(tdev, float(np.abs(res.tension_N[0, i] / ref - 1.0).max()))
    return dev, tdev, both, res.status[0]


@pytest.mark.parametrize("segments,crossings,w", [((50.0, 15.0, 20.0, 25.0, 30.0, 40.0), (), 30.0),
                                                  ((25.0, 25.0, 45.0, 35.0, 20.0), (2, 4), -20.0)])
@pytest.mark.parametrize("stuck", [False, True])
def test_kernel_equals_the_reduced_friction_system(segments, crossings, w, stuck):
    """Residual and forward-mode Jacobian of the compiled friction march equal the CasADi friction
    shooting functions of the reduced model at an arbitrary point (slip and stick rows; main tendon
    and antagonist)."""
    d = _with_mu(Design(segments_mm=segments, crossings=crossings), 0.2, w)
    prob = Prepared(d, ReducedConfig())
    resid, jac, _ = reduced_friction.functions(prob)
    c = ch.prepare([d], friction=True)
    nv = len(c.vertex_side) - 1
    n, k = 2 * nv + 1, c.topology.n_intervals
    rng = np.random.default_rng(1)
    z = rng.normal(0.0, 0.3, n)
    z[1:1 + nv] = rng.uniform(0.2, 0.5, nv)
    signs = rng.choice([-1.0, 1.0], nv - 1)
    held = (np.arange(nv - 1) % 2 == 0) * 1.0 if stuck else np.zeros(nv - 1)
    beyond = rng.uniform(0.1, 0.5, nv - 1)
    pf = reduced_friction.guide_parameters(signs, 0.2, held, beyond)
    r_ref = np.asarray(resid(z, prob.pd, prob.pw, pf)).ravel()
    j_ref = np.asarray(jac(z, prob.pd, prob.pw, pf))
    r, J = np.zeros(n), np.zeros((n, n))
    target = prob.targets[0] if w > 0 else prob.targets[1]
    friction_kernel.evaluate(z, target, c.spacing[:, 0].copy(), c.compliant[:, 0].copy(), c.vertex_station[:, 0].copy(),
                             np.sign(w) * c.vertex_side, float(c.radius[0]), float(c.alpha[0] ** 2), 0.2 * signs,
                             held, beyond, True, r, J, np.zeros((6, k + 1)), np.zeros((6, k + 1, n)))
    assert np.abs(r - r_ref).max() <= 1e-12 * max(1.0, float(np.abs(r_ref).max()))
    assert np.abs(J - j_ref).max() <= 1e-10 * max(1.0, float(np.abs(j_ref).max()))


@pytest.mark.parametrize("path", PUBLISHED, ids=lambda p: p.stem)
def test_published_designs_agree_with_cold_single_design_solves(path):
    """Each published design (mu = 0.2), wound on both slip branches with either tendon taut, agrees
    with cold single-design solves to 1e-6 mm and 1e-6 relative on every piece's tension."""
    base = load_design(path)
    s = np.linspace(0.0, base.length_mm, 7)
    w = base.winding_mm
    for direction in ("wind", "release"):
        for sign in (1.0, -1.0):
            ws = sign * np.array([0.3, 0.7, 1.0]) * w
            dev, tdev, both, _ = agree_with_single_model(_with_mu(base, 0.2), ws, direction, s)
            assert all(b == (True, True) for b in both), (direction, sign, both)
            assert dev <= MM and tdev <= REL, (direction, sign, dev, tdev)


@settings(max_examples=20, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(cuts=st.lists(st.integers(0, 20), min_size=4, max_size=4),
       crossings=st.sampled_from([(), (3,), (2, 4)]), mu=st.floats(0.05, 0.4),
       direction=st.sampled_from(["wind", "release"]),
       sign=st.sampled_from([1.0, -1.0]))
def test_random_designs_agree(cuts, crossings, mu, direction, sign):
    """Random segmentations of a 150 mm rod (5 mm grid), 0-2 crossings, mu in [0.05, 0.4], both slip
    branches and both tendons: every winding that either solver converges, both converge, and they
    agree to 1e-6 mm and 1e-6 relative."""
    parts = np.diff(np.concatenate([[0], np.sort(cuts), [20]]))  # 5 segments of >= 10 mm, 150 mm in all
    d = _with_mu(Design(segments_mm=tuple(float(v) for v in 5.0 * (2 + parts)), crossings=crossings), mu)
    ws = sign * np.array([4.0, 12.0, 25.0, 40.0])
    dev, tdev, both, status = agree_with_single_model(d, ws, direction, np.linspace(0.0, 150.0, 7))
    for (single, batched), code in zip(both, status):
        assert single == batched or code == PAST, (both, status)
    assert dev <= MM and tdev <= REL, (dev, tdev)


def test_without_friction_every_piece_carries_the_frictionless_tension():
    """mu = 0 is the frictionless model exactly: on either branch every piece carries the tension of
    the reduced model's frictionless solve, and the centreline is its centreline."""
    d = _with_mu(Design(segments_mm=(25.0, 25.0, 45.0, 35.0, 20.0), crossings=(2, 4)), 0.0)
    ws = np.array([5.0, 20.0, 40.0])
    s = np.linspace(0.0, 150.0, 7)
    for direction in ("wind", "release"):
        res = sweep_slip([d], ws[None], s, direction)
        for i, w in enumerate(ws):
            shape = MODEL.solve(replace(d, winding_mm=float(w)))
            assert res.converged[0, i] and shape.converged
            assert np.abs(shape.point_at(s) - res.points_mm[0, i]).max() <= MM
            assert np.abs(res.tension_N[0, i] / shape.tension_N - 1.0).max() <= REL


@pytest.mark.parametrize("direction", ["wind", "release"])
def test_a_batch_in_lanes_equals_one_design_at_a_time_and_the_single_model(direction):
    """Eleven designs of one class (more than a group of lanes), each its own mu and taut tendon:
    the lanes' continuation equals the one-design-at-a-time one and cold single-design solves."""
    rng = np.random.default_rng(3)
    designs, rows = [], []
    for b in range(11):
        cuts = np.sort(rng.integers(0, 21, 4))
        seg = 5.0 * (2 + np.diff(np.concatenate([[0], cuts, [20]])))
        designs.append(_with_mu(Design(segments_mm=tuple(float(v) for v in seg), crossings=(2, 4)),
                                float(rng.uniform(0.05, 0.4))))
        rows.append((1.0 if b % 2 else -1.0) * np.array([3.0, 9.0, 18.0, 30.0]))
    s = np.linspace(0.0, 150.0, 7)
    lanes = sweep_slip(designs, np.array(rows), s, direction)
    one = sweep_slip(designs, np.array(rows), s, direction, lanes=0)
    assert lanes.converged.sum() >= 40 and np.array_equal(lanes.status, one.status)
    ok = lanes.converged
    assert np.abs(lanes.points_mm[ok] - one.points_mm[ok]).max() <= 1e-9
    for b in (0, 5, 10):
        for i, w in enumerate(rows[b]):
            shape = MODEL.solve(replace(designs[b], winding_mm=float(w)), direction=direction)
            assert shape.converged == ok[b, i]
            if ok[b, i]:
                assert np.abs(shape.point_at(s) - lanes.points_mm[b, i]).max() <= MM
                assert np.abs(lanes.tension_N[b, i] / taut_tensions(shape, w) - 1.0).max() <= REL


@pytest.mark.parametrize("direction", ["wind", "release"])
def test_monotonic_sweeps_equal_the_reduced_sweep(direction):
    """A row of growing |w| is the reduced model's wind sweep; for release, its sweep of the reversed
    row (|w| falling, one slip branch) read backwards."""
    d = _with_mu(Design(segments_mm=(45.0, 10.0, 20.0, 50.0, 30.0, 25.0), crossings=(4,)), 0.3)
    ws = np.arange(2.0, 50.0, 4.0)
    s = np.linspace(0.0, 180.0, 9)
    res = sweep_slip([d], ws[None], s, direction)
    shapes = MODEL.sweep(d, ws if direction == "wind" else ws[::-1], direction=direction)
    shapes = shapes if direction == "wind" else shapes[::-1]
    assert res.converged.all() and all(sh.converged for sh in shapes)
    dev = max(float(np.abs(sh.point_at(s) - res.points_mm[0, i]).max()) for i, sh in enumerate(shapes))
    tdev = max(float(np.abs(res.tension_N[0, i] / sh.segment_tensions_N - 1).max()) for i, sh in enumerate(shapes))
    assert dev <= MM and tdev <= REL
    fall = -np.diff(res.tension_N[0, -1]) * (1.0 if direction == "wind" else -1.0)  # the capstan law's sign:
    assert np.all(fall >= -1e-9) and np.any(fall > 1e-3)  # winding, the tension falls toward the tip


@pytest.mark.parametrize("direction,ws,why", [("wind", (20.0, 60.0, 90.0, 100.0, 110.0, 130.0), NO_CONVERGENCE),
                                              ("release", (20.0, 60.0, 90.0, 100.0, 105.0, 110.0), REVERSED)])
def test_past_the_reach_fails_in_both(direction, ws, why):
    """Wound past its reach (at mu = 0.2 about 92 mm winding, 100-105 mm releasing, against more
    than 130 mm without friction), a design fails in both solvers at the same windings: the batch
    says why at the first (releasing: a piece reversed, as the reduced model says; winding: no
    convergence, as the reduced model's Newton) and marks every larger winding PAST, where the
    reduced model finds a piece reversed."""
    d = _with_mu(Design(segments_mm=(50.0, 15.0, 20.0, 25.0, 30.0, 40.0)), 0.2)
    ws = np.array(ws)
    res = sweep_slip([d], ws[None], [0.0, 180.0], direction)
    single = [MODEL.solve(replace(d, winding_mm=float(w)), direction=direction) for w in ws]
    ok = [sh.converged for sh in single]
    first = ok.index(False)
    assert ok == [True] * first + [False] * (len(ws) - first) and first >= 3
    assert list(res.converged[0]) == ok
    assert res.status[0, first] == why
    assert np.all(res.status[0, first + 1:] == PAST) and all("reach" in sh.message for sh in single[first + 1:])


def test_bad_input_is_refused():
    """A batch of thin and rigid discs, mixed signs in a row and a non-monotonic |w| are refused
    with the field's name."""
    d = _with_mu(Design(segments_mm=(50.0, 15.0, 20.0, 25.0, 30.0, 40.0)), 0.2)
    with pytest.raises(InputError, match="rigid"):
        sweep_slip([d, replace(d, discs=replace(d.discs, rigid=True))], [[5.0], [5.0]], [0.0])
    for ws in ([[5.0, -6.0]], [[5.0, 4.0]], [[0.0, 4.0]]):
        with pytest.raises(InputError, match="windings_mm"):
            sweep_slip([d], ws, [0.0])
    with pytest.raises(InputError, match="direction"):
        sweep_slip([d], [[5.0]], [0.0], "up")
    assert sweep_slip([d], [[5.0]], [0.0]).status[0, 0] == OK
    for ws, s, direction, field in (([[5.0, 200.0]], [0.0], "wind", "windings_mm"),
                                    ([[5.0]], [-1.0], "wind", "sample_s_mm"), ([[5.0]], [0.0], "up", "direction")):
        with pytest.raises(InputError, match=field):
            sweep_path([d], ws, s, direction)


LOOP = np.concatenate([np.arange(2.0, 42.0, 2.0), np.arange(38.0, 0.0, -2.0), np.arange(4.0, 30.0, 2.0)])


@pytest.mark.parametrize("segments,crossings,mu,row", [
    ((50.0, 15.0, 20.0, 25.0, 30.0, 40.0), (), 0.2, LOOP),
    ((25.0, 25.0, 45.0, 35.0, 20.0), (2, 4), 0.3, -LOOP),
    ((45.0, 10.0, 20.0, 50.0, 30.0, 25.0), (4,), 0.1,
     np.array([10.0, 25.0, 24.0, 12.0, 0.0, -8.0, -30.0, -29.0, -15.0, -22.0]))])
def test_loops_with_reversals_equal_the_reduced_sweep(segments, crossings, mu, row):
    """Wind-release-wind loops (and a path through the straight rod to the antagonist): every
    winding, the guides stuck after each reversal and the piece tensions equal the reduced model's
    hysteresis sweep (1e-6 mm, 1e-6 relative); the loop is one (release differs from wind)."""
    d = _with_mu(Design(segments_mm=segments, crossings=crossings), mu)
    s = np.linspace(0.0, d.length_mm, 9)
    res, stuck = sweep_path([d], row[None], s, "wind")
    shapes = MODEL.sweep(d, row, direction="wind")
    assert res.converged.all() and all(sh.converged for sh in shapes)
    for i, (w, sh) in enumerate(zip(row, shapes)):
        assert np.abs(sh.point_at(s) - res.points_mm[0, i]).max() <= MM
        if w != 0.0:
            assert np.abs(res.tension_N[0, i] / taut_tensions(sh, w) - 1.0).max() <= REL
        assert [g + 1 for g in np.flatnonzero(stuck[0, i])] == sorted(sh.info.get("stuck_guides", []))
    assert stuck.any()
    up = {w: i for i, w in enumerate(row[:len(row) // 2])}
    back = [(up[w], i) for i, w in enumerate(row) if i > len(row) // 2 and w in up]
    assert not back or max(float(np.abs(res.points_mm[0, a] - res.points_mm[0, b]).max()) for a, b in back) > 0.1


@settings(max_examples=8, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(cuts=st.lists(st.integers(0, 20), min_size=4, max_size=4), crossings=st.sampled_from([(), (3,), (2, 4)]),
       mu=st.floats(0.05, 0.4), top=st.floats(8.0, 35.0), sign=st.sampled_from([1.0, -1.0]),
       direction=st.sampled_from(["wind", "release"]))
def test_random_loops_agree(cuts, crossings, mu, top, sign, direction):
    """Random designs wound up to a random top, back and up again (either first direction, either
    tendon): every winding that either converges, both converge, to 1e-6 mm, 1e-6 relative and
    the same stuck guides."""
    parts = np.diff(np.concatenate([[0], np.sort(cuts), [20]]))
    d = _with_mu(Design(segments_mm=tuple(float(v) for v in 5.0 * (2 + parts)), crossings=crossings), mu)
    up = np.linspace(1.0, top, 8)
    row = sign * np.concatenate([up, up[-2::-1], up[1:5]])
    s = np.linspace(0.0, 150.0, 7)
    res, stuck = sweep_path([d], row[None], s, direction)
    for i, (w, sh) in enumerate(zip(row, MODEL.sweep(d, row, direction=direction))):
        assert sh.converged == res.converged[0, i], (i, w, sh.message, res.message(0, i))
        if sh.converged:
            assert np.abs(sh.point_at(s) - res.points_mm[0, i]).max() <= MM
            assert np.abs(res.tension_N[0, i] / taut_tensions(sh, w) - 1.0).max() <= REL
            assert [g + 1 for g in np.flatnonzero(stuck[0, i])] == sorted(sh.info.get("stuck_guides", []))


def test_a_loop_past_the_reach_is_the_same_with_and_without_the_table_of_halvings():
    """Wound past its reach (w = 95 mm fails) and back: each failed winding's halvings are solved once
    per last state and then taken from the table (path_memo); every output is bit for bit the one of
    solving them again, for less work."""
    d = _with_mu(Design(segments_mm=(50.0, 15.0, 20.0, 25.0, 30.0, 40.0)), 0.2)
    row = np.concatenate([np.arange(86.0, 104.0), np.arange(102.0, 85.0, -1.0)])
    s = np.linspace(0.0, d.length_mm, 9)
    (a, sa), (b, sb) = sweep_path([d], row[None], s), sweep_path([d], row[None], s, memo_rows=0)
    assert (~a.converged).sum() >= 10 and a.converged[0, :8].all() and a.converged[0, -6:].all()
    for x, y in ((a.points_mm, b.points_mm), (a.tension_N, b.tension_N), (a.status, b.status), (sa, sb)):
        assert np.array_equal(x, y, equal_nan=True)
    assert a.evaluations.sum() < 0.9 * b.evaluations.sum()
