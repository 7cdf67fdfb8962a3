"""The batched several-tendon solver against the reduced model: random two- and three-tendon designs,
one tendon of the summed tension, paths of windings, and the several-motor evaluator with and without it."""

from __future__ import annotations

import numpy as np
import pytest

from cr_design.design import Design, TendonRoute
from cr_design.models.batch.several_solver import OK, applies, prepare, sweep
from cr_design.models.reduced import ReducedConfig, ReducedModel

# the evaluator's settings (cold solves); 2.5 mm stations keep the reduced model's solves short
CFG = ReducedConfig(resolution_mm=2.5, warm_start=False, reach_check=False)


def random_design(seed: int, n_tendons: int) -> Design:
    """A seeded design with ``n_tendons`` tendons on random sides, crossings and end discs, each
    motor wound or paid out (a negative winding: its tendon may go slack)."""
    rng = np.random.default_rng(seed)
    segs = tuple(float(v) for v in rng.choice(np.arange(10.0, 55.0, 5.0), 6))
    motors = n_tendons if n_tendons == 2 else 2 + int(rng.integers(0, 2))
    routes = []
    for t in range(n_tendons):
        end = int(rng.integers(2, 7))
        cross = tuple(sorted({int(j) for j in rng.integers(1, end + 1, int(rng.integers(0, 3)))}))
        routes.append(TendonRoute(float(rng.choice([10.0, -10.0, 8.0])), cross, end, 0.0, t % motors))
    windings = tuple(float(v) for v in rng.uniform(-10.0, 25.0, motors))
    return Design(segs, tendons=tuple(routes), windings_mm=windings)


def agree(design: Design, reduced, batched, w: int = 0) -> None:
    """The reduced model's Shape and row ``w`` of the batched sweep: both fail, or both converge to
    the same centreline (<= 1e-6 mm) and tensions (1e-6 relative)."""
    assert bool(batched.converged[w]) == reduced.converged, (reduced.message, batched.message(w))
    if not reduced.converged:
        return
    assert np.abs(batched.xy_mm[w] - reduced.xy_mm).max() <= 1e-6
    t_ref = reduced.tensions_N
    assert np.abs(batched.tensions_N[w] - t_ref).max() <= 1e-6 * max(t_ref.max(), 1e-3)
    assert batched.tendons_taut[w].tolist() == reduced.info["taut"]


@pytest.mark.parametrize("seed,n_tendons", [(0, 2), (1, 2), (8, 2), (3, 3), (4, 3)])
def test_random_designs_agree_with_the_reduced_model(seed, n_tendons):
    d = random_design(seed, n_tendons)
    assert applies(d, CFG)
    agree(d, ReducedModel(CFG).solve(d), sweep(prepare(d, CFG), [d.windings_mm]))


def test_the_random_designs_cover_slack_tendons_mid_rod_ends_and_crossings():
    designs = [random_design(s, n) for s, n in [(0, 2), (1, 2), (8, 2), (3, 3), (4, 3)]]
    runs = [sweep(prepare(d, CFG), [d.windings_mm]) for d in designs]
    assert all(r.converged[0] for r in runs)
    assert any(not t for r in runs for t in r.tendons_taut[0])  # a slack tendon
    assert any(rt.end_disc < 6 for d in designs for rt in d.routes)
    assert sum(len(rt.crossings) for d in designs for rt in d.routes) >= 3


PAST = Design((25.0, 25.0, 25.0, 25.0, 25.0, 25.0),
              tendons=(TendonRoute(10.0, (), 6, 0.0, 0), TendonRoute(-10.0, (), 3, 0.0, 1)), windings_mm=(120.0, 2.0))


def test_past_the_reach_both_fail():
    batched = sweep(prepare(PAST, CFG), [PAST.windings_mm])
    assert not batched.converged[0]
    agree(PAST, ReducedModel(CFG).solve(PAST), batched)


@pytest.mark.parametrize("motors", [(0, 0), (0, 1)])
def test_two_tendons_on_one_route_are_one_tendon_of_the_summed_tension(motors):
    segs = (40.0, 50.0, 10.0, 35.0, 20.0, 25.0)
    legacy = ReducedModel(CFG).solve(Design(segs, (2,), 16.342))  # one tendon (its antagonist slack)
    two = Design(segs, tendons=(TendonRoute(10.0, (2,), 6, 0.0, motors[0]), TendonRoute(10.0, (2,), 6, 0.0, motors[1])))
    two = two.with_windings((16.342,) * two.n_motors)
    assert two.windings_mm == (16.342,) * (max(motors) + 1)
    s = sweep(prepare(two, CFG), [two.windings_mm])
    assert s.converged[0], s.message(0)
    assert np.abs(s.xy_mm[0] - legacy.xy_mm).max() < 1e-8
    assert s.tensions_N[0].sum() == pytest.approx(legacy.tension_N, rel=1e-9)
    assert s.tensions_N[0, 0] == pytest.approx(s.tensions_N[0, 1], rel=1e-12)  # shared evenly


def test_on_one_route_the_less_wound_tendon_is_slack():
    segs = (40.0, 50.0, 10.0, 35.0, 20.0, 25.0)
    legacy = ReducedModel(CFG).solve(Design(segs, (), 12.0))
    two = Design(segs, tendons=(TendonRoute(10.0, (), 6, 0.0, 0), TendonRoute(10.0, (), 6, 0.0, 1)), windings_mm=(5.0, 12.0))
    s = sweep(prepare(two, CFG), [two.windings_mm])
    assert np.abs(s.xy_mm[0] - legacy.xy_mm).max() < 1e-8
    assert s.tensions_N[0, 0] == 0.0 and s.tensions_N[0, 1] == pytest.approx(legacy.tension_N, rel=1e-9)
    assert s.tendons_taut[0].tolist() == [False, True]


def test_a_path_of_windings_gives_the_cold_solves():
    d = random_design(1, 2)
    chain = prepare(d, CFG)
    w = np.column_stack([np.linspace(-5.0, 20.0, 6), np.full(6, d.windings_mm[1])])  # motor 0 swept
    path = sweep(chain, w)
    cold = [sweep(chain, [row]) for row in w]
    assert path.converged.all() and all(c.converged[0] for c in cold)
    assert np.abs(path.xy_mm - np.stack([c.xy_mm[0] for c in cold])).max() <= 1e-8
    again = sweep(chain, w[3:4], start=path.state(2))  # a warm start from another row
    assert np.abs(again.xy_mm[0] - cold[3].xy_mm[0]).max() <= 1e-8


def test_what_the_batch_does_not_cover():
    d = random_design(0, 2)
    assert not applies(d, ReducedConfig(gravity=True)) and not applies(d, ReducedConfig(solver="ipopt"))
    one = Design((30.0,) * 6, tendons=(TendonRoute(10.0, (), 6),), windings_mm=(10.0,))
    assert not applies(one, CFG)  # the legacy tendon (with its antagonist)
    from dataclasses import replace

    mu = replace(d, tendons=tuple(replace(t, friction_coefficient=0.1) for t in d.tendons))
    assert not applies(mu, CFG)
    from cr_design.errors import InputError

    with pytest.raises(InputError, match="windings_mm"):
        sweep(prepare(d, CFG), [[1.0, 2.0, 3.0]])


@pytest.mark.parametrize("seed", [0, 3])
def test_the_evaluator_gives_the_same_evaluation_with_and_without_the_batch(seed):
    from cr_design.optimize import study_problem
    from cr_design.optimize.config import FitnessConfig, GAConfig
    from cr_design.optimize.ga import GeneticAlgorithm
    from cr_design.optimize.motor_fitness import MotorEvaluator

    problem = study_problem("penetration-1", ["circle", "two-half-circles", "sine"], motors=2)
    fast = MotorEvaluator(problem, FitnessConfig(variant="w-gene"))
    slow = MotorEvaluator(problem, FitnessConfig(variant="w-gene"), model=fast.model)  # a given model: no batch
    assert fast.batch_config is not None and slow.batch_config is None
    genome = GeneticAlgorithm(fast.layout, GAConfig(), np.random.default_rng(seed)).random_genome()
    a, b = fast(genome), slow(genome)
    assert a.failed_solves == b.failed_solves and a.w_index == b.w_index
    assert np.allclose(a.pose_z_mm2, b.pose_z_mm2, rtol=1e-7, atol=1e-6)
