"""The spring (elastic) tendon and the per-guide friction factors on the batched solver against the
single-design reduced model (``ReducedConfig.tendon = "spring"``, ``guide_friction_factors``):
frictionless and with friction, thin and rigid discs, both slip branches, loops with reversals."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from cr_design.design import Design
from cr_design.errors import InputError
from cr_design.io import load_design
from cr_design.models import ReducedConfig, ReducedModel
from cr_design.models.batch import chain as ch
from cr_design.models.batch import friction_kernel, kernel
from cr_design.models.batch.friction import sweep_slip
from cr_design.models.batch.hysteresis import sweep_path
from cr_design.models.batch.newton import PAST
from cr_design.models.batch.shapes import sweep_shapes
from cr_design.models.batch.solver import applies, sweep
from cr_design.models.batch.tendon import compliance
from cr_design.models.reduced import friction as reduced_friction
from cr_design.models.reduced.problem import Prepared
from cr_design.models.reduced.topology import guide_holes
from tests.test_batch_friction import MM, PUBLISHED, REL, _with_mu, agree_with_single_model, taut_tensions
from tests.test_batch_rigid import _frictionless, _rigid
from tests.test_batch_shapes import _check as check_shapes

STIFF = (0.2, 2.0, 20.0)  # k, N/mm: a soft monofilament, the truth prototype's ~1 N/mm, the paper's 20 N/mm
_MODELS: dict[ReducedConfig, ReducedModel] = {}


def model(config: ReducedConfig) -> ReducedModel:
    """One reduced model per configuration (its CasADi functions are built once per topology)."""
    return _MODELS.setdefault(config, ReducedModel(config))


def spring(k: float, factors: tuple[float, ...] = ()) -> ReducedConfig:
    return ReducedConfig(tendon="spring", tendon_stiffness_N_mm=k, guide_friction_factors=factors)


def factors_of(design: Design, seed: int = 0) -> tuple[float, ...]:
    """Per-guide factors in [0.5, 1.5], one per guide point of the design's tendon."""
    n = len(guide_holes(design.n_segments, design.crossings, design.discs.rigid))
    return tuple(float(v) for v in np.random.default_rng(seed).uniform(0.5, 1.5, n))


@pytest.mark.parametrize("rigid", [False, True])
@pytest.mark.parametrize("segments,crossings,w", [((50.0, 15.0, 20.0, 25.0, 30.0, 40.0), (), 30.0),
                                                  ((25.0, 25.0, 45.0, 35.0, 20.0), (2, 4), -20.0)])
def test_kernels_equal_the_reduced_spring_systems(segments, crossings, w, rigid):
    """With a spring tendon the compiled residuals and forward-mode Jacobians (frictionless; friction
    with slip and stick rows) equal the reduced model's CasADi shooting functions at an arbitrary point."""
    d = _with_mu(Design(segments_mm=segments, crossings=crossings), 0.2, w)
    d = _rigid(d, 0.2, w) if rigid else d
    cfg = spring(0.5)
    prob = Prepared(d, cfg)
    assert prob.inv_k > 0.0
    c = ch.prepare([d], friction=True)
    k = c.topology.n_intervals
    g, gc, vst = c.spacing[:, 0].copy(), c.compliant[:, 0].copy(), c.vertex_station[:, 0].copy()
    sides, R, a2 = np.sign(w) * c.vertex_side, float(c.radius[0]), float(c.alpha[0] ** 2)
    target = prob.targets[0] if w > 0 else prob.targets[1]
    ik = float(compliance([d], cfg)[0])
    assert ik == pytest.approx(prob.inv_k, rel=1e-15)
    rng = np.random.default_rng(1)
    if w > 0:  # the frictionless system (main tendon taut)
        resid, jac, _ = prob.comp.shooting(False)
        n = c.n_unknowns
        z = rng.normal(0.0, 0.3, n)
        z[1] = 0.4
        r, J = np.zeros(n), np.zeros((n, n))
        kernel.evaluate(z, target, g, gc, vst, sides, R, a2, True, r, J, np.zeros((6, k + 1)), np.zeros((6, k + 1, n)),
                        ik=ik)
        r_ref, j_ref = np.asarray(resid(z, prob.pd, prob.pw)).ravel(), np.asarray(jac(z, prob.pd, prob.pw))
        assert np.abs(r - r_ref).max() <= 1e-12 * max(1.0, float(np.abs(r_ref).max()))
        assert np.abs(J - j_ref).max() <= 1e-10 * max(1.0, float(np.abs(j_ref).max()))
    resid, jac, _ = reduced_friction.functions(prob)
    nv = len(c.vertex_side) - 1
    n = 2 * nv + 1
    z = rng.normal(0.0, 0.3, n)
    z[1:1 + nv] = rng.uniform(0.2, 0.5, nv)
    for stuck in (False, True):
        signs = rng.choice([-1.0, 1.0], nv - 1)
        held = (np.arange(nv - 1) % 2 == 0) * 1.0 if stuck else np.zeros(nv - 1)
        beyond = rng.uniform(0.1, 0.5, nv - 1)
        pf = reduced_friction.guide_parameters(signs, 0.2, held, beyond)
        r, J = np.zeros(n), np.zeros((n, n))
        friction_kernel.evaluate(z, target, g, gc, vst, sides, R, a2, 0.2 * signs, held, beyond, True, r, J,
                                 np.zeros((6, k + 1)), np.zeros((6, k + 1, n)), ik=ik)
        r_ref, j_ref = np.asarray(resid(z, prob.pd, prob.pw, pf)).ravel(), np.asarray(jac(z, prob.pd, prob.pw, pf))
        assert np.abs(r - r_ref).max() <= 1e-12 * max(1.0, float(np.abs(r_ref).max()))
        assert np.abs(J - j_ref).max() <= 1e-10 * max(1.0, float(np.abs(j_ref).max()))


@pytest.mark.parametrize("path", PUBLISHED, ids=lambda p: p.stem)
def test_published_designs_agree_with_cold_single_design_solves(path):
    """Each published design with a spring tendon (k = 0.2, 2, 20 N/mm; with per-guide factors under
    friction): frictionless with either tendon taut, and at mu = 0.2 on both slip branches, it agrees
    with cold single-design solves to 1e-6 mm and 1e-6 relative on every piece's tension."""
    base = load_design(path)
    s = np.linspace(0.0, base.length_mm, 7)
    w = base.winding_mm
    for i, k in enumerate(STIFF):
        sign = 1.0 if i % 2 == 0 else -1.0
        ws = np.array([0.4, 1.0]) * w
        dev, tdev, both, _ = _frictionless(base, ws, s, config=spring(k))
        assert all(b == (True, True) for b in both), (k, both)
        assert dev <= MM and tdev <= REL, (k, dev, tdev)
        direction = ("wind", "release", "wind")[i]
        cfg = spring(k, factors_of(base, i))
        dev, tdev, both, _ = agree_with_single_model(_with_mu(base, 0.2), sign * ws, direction, s, model(cfg))
        assert all(b == (True, True) for b in both), (k, direction, both)
        assert dev <= MM and tdev <= REL, (k, direction, dev, tdev)


@settings(max_examples=10, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(cuts=st.lists(st.integers(0, 20), min_size=4, max_size=4), crossings=st.sampled_from([(), (3,), (2, 4)]),
       mu=st.floats(0.0, 0.4), k=st.sampled_from(STIFF), rigid=st.booleans(), factors=st.booleans(),
       direction=st.sampled_from(["wind", "release"]), sign=st.sampled_from([1.0, -1.0]))
def test_random_designs_agree(cuts, crossings, mu, k, rigid, factors, direction, sign):
    """Random segmentations of a 150 mm rod, 0-2 crossings, thin or rigid discs, mu in [0, 0.4], a
    spring tendon with or without per-guide factors, both branches and both tendons: every winding
    that either solver converges, both converge (or the batch is past the reach), to 1e-6 mm and 1e-6
    relative."""
    parts = np.diff(np.concatenate([[0], np.sort(cuts), [20]]))
    d = _with_mu(Design(segments_mm=tuple(float(v) for v in 5.0 * (2 + parts)), crossings=crossings), mu)
    d = _rigid(d, mu) if rigid else d
    cfg = spring(k, factors_of(d, len(cuts)) if factors else ())
    ws = sign * np.array([4.0, 12.0, 25.0, 40.0])
    s = np.linspace(0.0, 150.0, 7)
    if mu == 0.0 and not factors:
        dev, tdev, both, status = _frictionless(d, np.abs(ws), s, config=cfg)
    else:
        dev, tdev, both, status = agree_with_single_model(d, ws, direction, s, model(cfg))
    for (single, batched), code in zip(both, status):
        assert single == batched or code == PAST, (both, status)
    assert dev <= MM and tdev <= REL, (dev, tdev)


@pytest.mark.parametrize("mu", [0.0, 0.2])
def test_a_stiff_spring_is_the_inextensible_tendon(mu):
    """k -> infinity gives the inextensible tendon: the batch's spring solution approaches its
    inextensible one as 1 / k (the stretch T / k), and at k = 1e9 N/mm they agree to 1e-8 mm."""
    d = _with_mu(Design(segments_mm=(45.0, 10.0, 20.0, 50.0, 30.0, 25.0), crossings=(4,)), mu)
    ws = np.array([[10.0, 25.0, 40.0]])
    s = np.linspace(0.0, 180.0, 9)

    def solve(cfg):
        return sweep([d], ws, s, cfg) if mu == 0.0 else sweep_slip([d], ws, s, "wind", cfg)

    stiff = solve(ReducedConfig())
    devs = []
    for k in (1e3, 1e6, 1e9):
        res = solve(spring(k))
        assert res.converged.all()
        devs.append(float(np.abs(res.points_mm - stiff.points_mm).max()))
    assert 1e-2 > devs[0] > 1e-5 and devs[1] == pytest.approx(devs[0] * 1e-3, rel=0.05) and devs[2] <= 1e-8, devs


def test_a_spring_at_w_is_the_inextensible_tendon_at_w_less_its_stretch():
    """Closed form: a frictionless spring tendon of tension T at winding w has the path of the
    inextensible tendon at w - T / k, so both give the same equilibrium (centreline and tension)."""
    d = Design(segments_mm=(25.0, 25.0, 45.0, 35.0, 20.0), crossings=(2, 4))
    s = np.linspace(0.0, 150.0, 7)
    k = 0.5
    soft = sweep([d], [[10.0, 25.0, 40.0]], s, spring(k))
    assert soft.converged.all()
    stretch = soft.tension_N[0] / k
    assert np.all(stretch > 0.5)  # a soft tendon: millimetres of stretch
    same = sweep([d], (np.array([10.0, 25.0, 40.0]) - stretch)[None], s)
    assert np.abs(same.points_mm - soft.points_mm).max() <= 1e-7
    assert np.abs(same.tension_N / soft.tension_N - 1.0).max() <= 1e-7


@pytest.mark.parametrize("rigid", [False, True])
@pytest.mark.parametrize("direction", ["wind", "release"])
def test_half_factors_at_twice_mu_equal_mu(direction, rigid):
    """Every guide's factor 0.5 at mu = 0.4 is mu = 0.2 at every guide (the capstan law takes only
    mu f_g): the same equilibria to rounding, with and without a spring tendon, and not mu = 0.4."""
    d = Design(segments_mm=(25.0, 25.0, 45.0, 35.0, 20.0), crossings=(2, 4))
    d = _rigid(d) if rigid else d
    n = len(guide_holes(d.n_segments, d.crossings, d.discs.rigid))
    ws = np.array([[5.0, 15.0, 30.0]])
    s = np.linspace(0.0, 150.0, 7)
    for base in (ReducedConfig(), spring(2.0)):
        half = sweep_slip([_with_mu(d, 0.4)], ws, s, direction, replace(base, guide_friction_factors=(0.5,) * n))
        plain = sweep_slip([_with_mu(d, 0.2)], ws, s, direction, base)
        full = sweep_slip([_with_mu(d, 0.4)], ws, s, direction, base)
        assert half.converged.all() and plain.converged.all()
        assert np.abs(half.points_mm - plain.points_mm).max() <= 1e-9
        assert np.abs(half.tension_N / plain.tension_N - 1.0).max() <= 1e-9
        assert np.abs(full.points_mm - plain.points_mm).max() > 0.05


LOOP = np.concatenate([np.arange(2.0, 31.0, 4.0), np.arange(26.0, 0.0, -4.0), np.arange(6.0, 19.0, 4.0)])


@pytest.mark.parametrize("rigid,row", [(False, LOOP), (True, -LOOP)])
def test_loops_with_a_spring_and_per_guide_factors_equal_the_reduced_sweep(rigid, row):
    """Wind-release-wind loops with a spring tendon (k = 1 N/mm) and per-guide factors: every
    winding, the stuck guides and the piece tensions equal the reduced model's hysteresis sweep."""
    d = _with_mu(Design(segments_mm=(45.0, 10.0, 20.0, 50.0, 30.0, 25.0), crossings=(4,)), 0.25)
    d = _rigid(d, 0.25) if rigid else d
    cfg = spring(1.0, factors_of(d, 3))
    s = np.linspace(0.0, d.length_mm, 9)
    res, stuck = sweep_path([d], row[None], s, "wind", cfg)
    shapes = model(cfg).sweep(d, row, direction="wind")
    assert res.converged.all() and all(sh.converged for sh in shapes)
    for i, (w, sh) in enumerate(zip(row, shapes)):
        assert np.abs(sh.point_at(s) - res.points_mm[0, i]).max() <= MM
        assert np.abs(res.tension_N[0, i] / taut_tensions(sh, w) - 1.0).max() <= REL
        assert [g + 1 for g in np.flatnonzero(stuck[0, i])] == sorted(sh.info.get("stuck_guides", []))
    assert stuck.any()


def test_each_design_its_own_stiffness_and_factors():
    """Per-design k and factors (robots as built) equal solving each design with them in its config,
    in lanes and one design at a time."""
    rng = np.random.default_rng(5)
    designs = [_with_mu(Design(segments_mm=(25.0, 25.0, 45.0, 35.0, 20.0), crossings=(2, 4)), float(m))
               for m in rng.uniform(0.1, 0.3, 9)]
    n = len(guide_holes(5, (2, 4), False))
    ks, fs = rng.uniform(0.5, 5.0, 9), rng.uniform(0.5, 1.5, (9, n))
    ws = np.array([[5.0, 15.0, 30.0]] * 9)
    s = np.linspace(0.0, 150.0, 7)
    cfg = spring(1.0)
    lanes = sweep_slip(designs, ws, s, "wind", cfg, tendon_stiffness_N_mm=ks, guide_factors=fs)
    one = sweep_slip(designs, ws, s, "wind", cfg, lanes=0, tendon_stiffness_N_mm=ks, guide_factors=fs)
    assert lanes.converged.all() and np.abs(lanes.points_mm - one.points_mm).max() <= 1e-9
    for b in (0, 4, 8):
        own = sweep_slip([designs[b]], ws[b:b + 1], s, "wind", spring(float(ks[b]), tuple(fs[b])))
        assert np.abs(own.points_mm[0] - lanes.points_mm[b]).max() <= 1e-9
        assert np.abs(own.tension_N[0] / lanes.tension_N[b] - 1.0).max() <= 1e-9
    d0 = replace(designs[0], tendon=replace(designs[0].tendon, friction_coefficient=0.0))
    own = sweep([d0], ws[:1], s, spring(float(ks[0])))
    per = sweep([d0, d0], ws[:2], s, cfg, tendon_stiffness_N_mm=ks[:2])
    assert np.array_equal(own.points_mm[0], per.points_mm[0])


def test_applies_and_bad_input():
    """`applies` takes the spring tendon and per-guide factors (with or without gravity); factors of another count
    than the guide points, negative ones and bad per-design stiffnesses are refused naming the field."""
    assert applies(spring(1.0, (0.5, 1.0))) and applies(replace(spring(1.0), gravity=True))
    assert not applies(replace(spring(1.0), solver="ipopt"))
    d = _with_mu(Design(segments_mm=(50.0, 15.0, 20.0, 25.0, 30.0, 40.0)), 0.2)
    with pytest.raises(InputError, match="guide_friction_factors"):
        sweep_slip([d], [[5.0]], [0.0], "wind", spring(1.0, (1.0, 1.0)))
    with pytest.raises(InputError, match="guide_friction_factors"):
        sweep_slip([d], [[5.0]], [0.0], "wind", ReducedConfig(), guide_factors=-np.ones((1, 5)))
    d0 = _with_mu(d, 0.0)
    with pytest.raises(InputError, match="tendon_stiffness_N_mm"):
        sweep([d0], [[5.0]], [0.0], spring(1.0), tendon_stiffness_N_mm=[0.0])
    with pytest.raises(InputError, match="tendon_stiffness_N_mm"):
        sweep([d0], [[5.0]], [0.0], ReducedConfig(), tendon_stiffness_N_mm=[1.0])
    assert sweep([d0], [[5.0]], [0.0], spring(1.0), tendon_stiffness_N_mm=[2.0]).converged.all()


@pytest.mark.parametrize("rigid", [False, True])
@pytest.mark.parametrize("mu", [0.0, 0.2])
def test_the_batched_shapes_are_the_reduced_models(mu, rigid):
    """`sweep_shapes` (what simulate, view, calibrate and the truth prototype ride) with a spring
    tendon and per-guide factors, thin or rigid discs, gives ReducedModel.sweep's Shapes along a loop."""
    d = _with_mu(load_design(PUBLISHED[0]), mu)
    d = _rigid(d, mu) if rigid else d
    cfg = spring(1.0, factors_of(d, 7))
    ws = np.concatenate([np.linspace(0.0, 30.0, 7), np.linspace(30.0, 0.0, 7)[1:]])
    batched = sweep_shapes(d, ws, "wind", cfg, compile=True)
    assert batched is not None
    check_shapes(batched, model(cfg).sweep(d, ws, direction="wind"))


def test_robots_with_their_own_stiffness_and_factors_in_the_robustness_evaluation():
    """`robustness.evaluation.evaluate` with each robot's own k and per-guide factors: every robot on
    the batch (the single-design model is never called) gives the E of the single-design model with
    that robot's k and factors, and the draws matter (E differs from the nominal k and factors)."""
    import cr_design as cr
    from cr_design.robustness import FrictionRange, Tolerances, Uncertainty, scenarios
    from cr_design.robustness.evaluation import evaluate
    from tests.test_robustness_batched import CIRCLE, _SingleForbidden

    design = cr.load_design(CIRCLE)
    u = Uncertainty(FrictionRange(0.1, 0.3), Tolerances(segment_mm=0.3))
    robots = scenarios.robots(design, u, scenarios.draw(design, u, 6, seed=2))
    rng = np.random.default_rng(4)
    ks = rng.uniform(0.5, 2.0, 6)
    fs = rng.uniform(0.7, 1.3, (6, len(guide_holes(6, (), False))))
    target = cr.make_target("circle", design.length_mm)
    ws = [design.winding_mm + np.arange(-4.0, 5.0) for _ in robots]
    cfg = {"tendon": "spring", "tendon_stiffness_N_mm": 1.0}
    forbidden = _SingleForbidden()
    forbidden.config = spring(1.0)
    a = evaluate(robots, target, 6, forbidden, ws, tendon_stiffness_N_mm=ks, guide_factors=fs)
    b = evaluate(robots, target, 6, cr.models.get_model("reduced", **cfg), ws, batched=False,
                 tendon_stiffness_N_mm=ks, guide_factors=fs)
    nominal = evaluate(robots, target, 6, cr.models.get_model("reduced", **cfg), ws)
    assert all(k == "ok" for k in a.kinds) and a.kinds == b.kinds
    np.testing.assert_allclose(a.E_percent, b.E_percent, rtol=0, atol=1e-6)
    assert np.abs(a.E_percent - nominal.E_percent).max() > 1e-3
    with pytest.raises(InputError, match="tendon_stiffness_N_mm"):
        evaluate(robots, target, 6, cr.models.get_model("reduced"), ws, tendon_stiffness_N_mm=ks)
