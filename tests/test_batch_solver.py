"""The batched solver (cr_design.models.batch) against the single-design reduced model."""

from __future__ import annotations

import numpy as np
import pytest

from cr_design.design import Design
from cr_design.errors import InputError
from cr_design.models import ReducedConfig, ReducedModel
from cr_design.models.batch import chain as ch
from cr_design.models.reference import batch_march
from cr_design.models.batch import kernel
from cr_design.models.batch.solver import applies, sweep
from cr_design.models.reduced.problem import Prepared

# (segments mm, crossings): plain, one crossing, two crossings; all on the 5 mm grid
DESIGNS = [
    ((50.0, 15.0, 20.0, 25.0, 30.0, 40.0), ()),
    ((45.0, 10.0, 20.0, 50.0, 30.0, 25.0), (4,)),
    ((25.0, 25.0, 45.0, 35.0, 20.0), (2, 4)),
    ((15.0, 45.0, 25.0, 50.0, 15.0), (2, 4)),
]


def _design(segments, crossings, w=0.0):
    return Design(segments_mm=segments, crossings=crossings, winding_mm=w)


@pytest.mark.parametrize("segments,crossings", DESIGNS)
def test_march_and_kernel_equal_the_single_design_shooting_system(segments, crossings):
    """Residual (NumPy reference and compiled kernel) and the kernel's forward-mode Jacobian equal
    the CasADi shooting functions of the single-design fast path at an arbitrary point."""
    d = _design(segments, crossings, 30.0)
    prob = Prepared(d, ReducedConfig())
    resid, jac, _ = prob.comp.shooting(False)
    c = ch.prepare([d])
    n = c.n_unknowns
    z = np.random.default_rng(1).normal(0.0, 0.3, n)
    z[1] = 0.4
    t = prob.targets[0]
    r_ref = np.asarray(resid(z, prob.pd, prob.pw)).ravel()
    j_ref = np.asarray(jac(z, prob.pd, prob.pw))
    r_np = batch_march.march(c, z[:, None], np.array([t]))[:, 0]
    k = c.topology.n_intervals
    r, J = np.zeros(n), np.zeros((n, n))
    kernel.evaluate(z, t, c.spacing[:, 0].copy(), c.compliant[:, 0].copy(), c.vertex_station[:, 0].copy(),
                    c.vertex_side, float(c.radius[0]), float(c.alpha[0] ** 2), True, r, J, np.zeros((6, k + 1)),
                    np.zeros((6, k + 1, n)))
    scale = max(1.0, float(np.abs(r_ref).max()))
    assert np.abs(r_np - r_ref).max() <= 1e-12 * scale
    assert np.abs(r - r_ref).max() <= 1e-12 * scale
    assert np.abs(J - j_ref).max() <= 1e-10 * max(1.0, float(np.abs(j_ref).max()))


def test_sweep_equals_cold_single_design_solves():
    """Every design of a mixed batch (same class: two crossings at 2 and 4) wound through the
    windings agrees with cold single-design solves to 1e-6 mm in every station and in the tension."""
    designs = [_design(s, c) for s, c in DESIGNS[2:]] + [_design((35.0, 15.0, 45.0, 35.0, 20.0), (2, 4))]
    ws = np.array([[5.0, 20.0, 40.0, 55.0]] * len(designs))
    res = sweep(designs, ws, [0.0, 75.0, 150.0], keep_xy=True)
    assert res.converged.all()
    model = ReducedModel(ReducedConfig(warm_start=False))
    for b, d in enumerate(designs):
        for w in range(ws.shape[1]):
            shape = model.solve(d.with_winding(ws[b, w]))
            assert shape.converged
            xy = np.column_stack([shape.x_mm, shape.y_mm])
            assert np.abs(xy - res.xy_mm[b, w]).max() <= 1e-6
            assert res.tension_N[b, w] == pytest.approx(shape.tension_N, rel=1e-7)
            assert np.abs(res.points_mm[b, w] - shape.point_at([0.0, 75.0, 150.0])).max() <= 1e-6


def test_a_design_past_its_reach_fails_there_and_the_others_go_on():
    """Failures are per design and winding: a plain design wound to 116 mm fails there and at every
    larger winding, exactly where the single-design model fails (it converges at 115 mm); its
    batch mate is unaffected."""
    far = _design((5.0, 10.0, 25.0, 40.0, 85.0, 15.0), ())
    good = _design((50.0, 15.0, 20.0, 25.0, 30.0, 40.0), ())
    ws = np.array([[100.0, 110.0, 115.0, 116.0, 120.0], [10.0, 20.0, 30.0, 40.0, 50.0]])
    res = sweep([far, good], ws, [90.0])
    assert res.converged[1].all()
    assert res.converged[0].tolist() == [True, True, True, False, False]
    assert "reach" in res.message(0, 4)
    assert np.isnan(res.points_mm[0, 3:]).all() and np.isfinite(res.points_mm[0, :3]).all()
    single = ReducedModel(ReducedConfig(warm_start=False))
    assert single.solve(far.with_winding(115.0)).converged
    assert not single.solve(far.with_winding(116.0)).converged


@pytest.mark.parametrize("config,ok", [(ReducedConfig(), True), (ReducedConfig(gravity=True), True),
                                       (ReducedConfig(tendon="spring"), True), (ReducedConfig(solver="ipopt"), False)])
def test_applies_to_the_shooting_model_with_its_antagonist(config, ok):
    assert applies(config) is ok


def test_bad_input():
    a, b = _design(*DESIGNS[0]), _design(*DESIGNS[1])
    with pytest.raises(InputError, match="designs"):
        sweep([a, b], [[1.0], [1.0]], [10.0])  # two topology classes
    with pytest.raises(InputError, match="windings_mm"):
        sweep([a], [[2.0, 1.0]], [10.0])
    with pytest.raises(InputError, match="windings_mm"):
        sweep([a], [[1e4]], [10.0])
    with pytest.raises(InputError, match="sample_s_mm"):
        sweep([a], [[1.0]], [500.0])
    with pytest.raises(InputError, match="config"):
        sweep([a], [[1.0]], [10.0], config=ReducedConfig(solver="ipopt"))
    from dataclasses import replace

    from cr_design.design import Tendon

    with pytest.raises(InputError, match="friction"):
        sweep([replace(a, tendon=Tendon(friction_coefficient=0.1))], [[1.0]], [10.0])


def test_lanes_march_several_designs_to_the_same_residual_as_one_at_a_time():
    """The lockstep march of a group (different disc and hole stations; one lane whose first
    rotations are beyond the series' range, so redone exactly) gives each marched lane the residual
    of the single-design kernel, and leaves the lanes not marched alone."""
    from cr_design.models.batch.lanes import NL, group_setup, group_work, residual_group
    from cr_design.models.batch.solver import straight_start

    designs = [_design(s, (2, 4)) for s in ((25.0, 25.0, 45.0, 35.0, 20.0), (15.0, 45.0, 25.0, 50.0, 15.0),
                                             (35.0, 15.0, 45.0, 35.0, 20.0))]
    c = ch.prepare(designs)
    nb, n, k = c.size, c.n_unknowns, c.topology.n_intervals
    rng = np.random.default_rng(3)
    z = straight_start(c) + rng.normal(0.0, 0.05, (nb, n))
    z[:, 1] = [0.3, 0.5, 0.1]
    z[2, 0] = 0.4  # theta_1 / g_0 ~ 40: the first rotation steps exceed 0.25
    t = np.array([0.9, 0.85, 0.95])
    lane = np.arange(NL) % nb  # the group: the three designs, repeated
    g, vst = np.ascontiguousarray(c.spacing.T)[lane], np.ascontiguousarray(c.vertex_station.T)[lane]
    gc = np.ascontiguousarray(c.compliant.T)[lane]
    M, IM = group_work(k)
    group_setup(g, gc, vst, c.vertex_side, c.radius[lane], (c.alpha**2)[lane], M, IM)
    res = np.full((NL, n), 7.0)
    active = np.zeros(NL, dtype=np.bool_)
    active[[2, 0]] = True
    residual_group(z[lane], t[lane], c.radius[lane], vst, c.vertex_side, active, M, IM, np.zeros((NL, 6, n)), res)
    assert (res[~active] == 7.0).all()
    for b in (0, 2):
        r = np.zeros(n)
        kernel.evaluate(z[b], t[b], g[b], gc[b], vst[b], c.vertex_side, float(c.radius[b]), float(c.alpha[b] ** 2), False, r,
                        np.zeros((n, n)), np.zeros((6, k + 1)), np.zeros((6, k + 1, n)))
        assert np.abs(res[b] - r).max() <= 1e-13 * max(1.0, float(np.abs(r).max()))


def test_a_designs_equilibria_do_not_depend_on_its_batch_mates():
    """Designs are wound in groups that share the march: the same design alone and as the fifth
    of a batch (second group, a different place in its group) gets the same equilibria."""
    mates = [_design(s, (2, 4)) for s in ((25.0, 25.0, 45.0, 35.0, 20.0), (35.0, 15.0, 45.0, 35.0, 20.0),
                                          (20.0, 30.0, 40.0, 30.0, 30.0), (45.0, 20.0, 25.0, 30.0, 30.0),
                                          (30.0, 40.0, 20.0, 20.0, 40.0))]
    d = _design((15.0, 45.0, 25.0, 50.0, 15.0), (2, 4))
    ws = np.linspace(2.0, 70.0, 35)
    alone = sweep([d], [ws], [50.0, 150.0])
    together = sweep(mates[:4] + [d] + mates[4:], np.tile(ws, (6, 1)), [50.0, 150.0])
    assert alone.converged.all() and together.converged.all()
    assert np.abs(alone.points_mm[0] - together.points_mm[4]).max() <= 1e-9
    assert (alone.iterations[0] == together.iterations[4]).all()


def test_compiled_says_whether_numbas_cache_holds_the_kernel(tmp_path):
    """An empty cache (a fresh installation): the command lines announce the one-time compile."""
    import os
    import subprocess
    import sys

    from cr_design.models.batch.solver import compiled

    code = "from cr_design.models.batch.solver import compiled; print(compiled())"
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path)}
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=120)
    assert out.stdout.strip() == "False"
    sweep([_design((45.0, 45.0, 45.0, 45.0), ())], [[5.0]], [90.0])  # this process: compiled or loaded
    assert compiled()
