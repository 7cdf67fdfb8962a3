"""The GA's fitness on the batched solver (cr_design.optimize.batch_fitness) and the final polish
(cr_design.optimize.polish)."""

from __future__ import annotations

import numpy as np
import pytest

from cr_design.optimize import FitnessConfig, OptimizerConfig, study_problem
from cr_design.optimize import exhaustive as ex
from cr_design.optimize.batch_fitness import evaluate_genomes
from cr_design.optimize.polish import kick, neighbours, polish
from cr_design.optimize.fitness import Evaluator
from cr_design.optimize.grid import Grid


@pytest.fixture(scope="module")
def problem():
    return study_problem("penetration-2", "inchworm:b=0.606", d_grid=Grid(10, 50, 10, "d_grid"),
                         w_grid=Grid(5, 75, 10, "w_grid"))


def _genomes(problem, n, seed):
    ks = ex.compositions(problem.d_index_sum, problem.n_segments, problem.d_grid.size - 1)
    rng = np.random.default_rng(seed)
    return [ks[i] for i in rng.choice(len(ks), n, replace=False)]


@pytest.mark.parametrize("seed", [0, 1])
def test_w_gene_batch_equals_the_single_design_evaluator(problem, seed):
    cfg = FitnessConfig(variant="w-gene")
    rng = np.random.default_rng(seed)
    genomes = [k + (int(rng.integers(problem.w_grid.size)),) for k in _genomes(problem, 5, seed)]
    single = Evaluator(problem, cfg)
    for g, ev in zip(genomes, evaluate_genomes(problem, cfg, genomes)):
        ref = single(g)
        assert ev.z_mm2 == pytest.approx(ref.z_mm2, rel=1e-7, abs=1e-9)
        assert ev.w_index == ref.w_index


def test_w_sweep_batch_is_the_grid_best_winding(problem):
    """The w-sweep fitness on the batch is z at the best winding of the whole w grid."""
    k = _genomes(problem, 1, 3)[0]
    ev = evaluate_genomes(problem, FitnessConfig(variant="w-sweep"), [k])[0]
    gene = FitnessConfig(variant="w-gene")
    every = evaluate_genomes(problem, gene, [k + (w,) for w in range(problem.w_grid.size)])
    zs = [e.z_mm2 for e in every]
    assert ev.z_mm2 == pytest.approx(min(zs), rel=1e-12)
    assert ev.w_index == (int(np.argmin(zs)),)


def test_polish_descends_to_a_local_optimum_no_worse_than_its_start(problem):
    results = [ex.evaluate_unit(problem, u) for u in ex.units(problem, chunk=400)]
    opt = ex.merge(results)[2][0]
    cfg = FitnessConfig(variant="w-gene")
    start = _genomes(problem, 1, 5)[0] + (0,)
    g, ev, count = polish(problem, cfg, start)
    assert ev.z_mm2 <= evaluate_genomes(problem, cfg, [start])[0].z_mm2
    assert ev.z_mm2 >= opt.z_mm2 * (1 - 1e-9)
    assert count > 1 and len(g) == problem.n_segments + 1
    # from the optimum's neighbour, the polish finds the optimum
    k = list(opt.k)
    a = next(i for i in range(len(k)) if k[i] > 0)
    b = next(i for i in range(len(k)) if i != a and k[i] < problem.d_grid.size - 1)
    k[a] -= 1
    k[b] += 1
    g, ev, _ = polish(problem, cfg, tuple(k) + (0,))
    assert ev.z_mm2 == pytest.approx(opt.z_mm2, rel=1e-9)


def test_polish_from_several_starts_is_no_worse_than_from_each(problem):
    """Descents from several starts share their evaluations and return the best of their ends."""
    cfg = FitnessConfig(variant="w-sweep")
    starts = _genomes(problem, 4, 11)
    ends = [polish(problem, cfg, g) for g in starts]
    g, ev, count = polish(problem, cfg, starts)
    assert ev.z_mm2 == pytest.approx(min(e[1].z_mm2 for e in ends), rel=1e-12)
    assert count <= sum(e[2] for e in ends)  # shared evaluations
    one, _, _ = polish(problem, cfg, starts, max_starts=1)
    assert one == ends[0][0]


def test_a_kick_keeps_the_sum_the_bounds_and_distinct_crossings():
    problem = study_problem("penetration-1", "sine")
    top = problem.d_grid.size - 1
    rng = np.random.default_rng(0)
    k = (6, 6, 3, 7, 2, 6)
    near = set(neighbours(problem, k, (4,)))
    spread = []
    for strength in (1, 2, 4):
        dist, one_step = [], 0
        for _ in range(300):
            kk, jj = kick(problem, k, (4,), rng, strength)
            assert sum(kk) == sum(k) and all(0 <= v <= top for v in kk)
            assert len(jj) == 1 and 1 <= jj[0] <= problem.n_segments
            dist.append(sum(abs(a - b) for a, b in zip(kk, k)))
            one_step += (kk, jj) in near or (kk, jj) == (k, (4,))
        assert one_step < 0.1 * 300  # a kick leaves the descent's neighbourhood
        spread.append(np.mean(dist))
    assert spread[0] < spread[1] < spread[2]  # stronger kicks go further
    a = [kick(problem, k, (4,), np.random.default_rng(3), 2) for _ in range(5)]
    assert a == [kick(problem, k, (4,), np.random.default_rng(3), 2) for _ in range(5)]


def test_kicks_are_never_worse_than_the_descents_and_keep_the_budget(problem):
    """Kicks replace the best only by a better design, are repeatable for one seed, and stop at the
    candidate budget (the last descent's neighbourhood may go past it)."""
    cfg = FitnessConfig(variant="w-sweep")
    starts = _genomes(problem, 2, 21)
    _, plain, n0 = polish(problem, cfg, starts)
    g1, ev1, n1 = polish(problem, cfg, starts, patience=30, max_candidates=n0 + 60, rng=np.random.default_rng(1))
    assert ev1.z_mm2 <= plain.z_mm2
    assert n0 < n1 <= n0 + 60 + 2 * problem.n_segments**2
    again = polish(problem, cfg, starts, patience=30, max_candidates=n0 + 60, rng=np.random.default_rng(1))
    assert again[0] == g1 and again[1].z_mm2 == ev1.z_mm2
    with pytest.raises(ValueError, match="kicks need an rng"):
        polish(problem, cfg, starts, patience=1)


def test_kicks_leave_a_local_optimum_that_the_descents_cannot(problem):
    """From a local optimum that is not the grid's, descents stay; kicks reach a better design (on
    this small grid, the grid optimum)."""
    results = [ex.evaluate_unit(problem, u) for u in ex.units(problem, chunk=400)]
    opt = ex.merge(results)[2][0]
    cfg = FitnessConfig(variant="w-sweep")
    stuck = None
    for g in _genomes(problem, 40, 7):
        end = polish(problem, cfg, g)
        if end[1].z_mm2 > opt.z_mm2 * (1 + 1e-6):
            stuck = end
            break
    assert stuck is not None, "every descent reached the optimum: no local optimum to leave"
    assert polish(problem, cfg, stuck[0])[1].z_mm2 == stuck[1].z_mm2  # a fixed point of the descent
    g, ev, _ = polish(problem, cfg, stuck[0], patience=200, max_candidates=400, rng=np.random.default_rng(0))
    assert ev.z_mm2 == pytest.approx(opt.z_mm2, rel=1e-9)


def test_a_run_reports_the_polish_in_its_wall_time_and_evaluations(problem):
    from cr_design.optimize.optimizer import minimize

    cfg = OptimizerConfig.from_settings(population=8, generations=3, min_generations=3, workers=1, polish_starts=2,
                                        polish_patience=3)
    polished = minimize(problem, cfg, seed=1)
    plain = minimize(problem, OptimizerConfig.from_settings(population=8, generations=3, min_generations=3,
                                                            workers=1, polish_starts=0), seed=1)
    assert polished.wall_s > polished.history_s[-1] and plain.wall_s == plain.history_s[-1]
    assert polished.evaluations > plain.evaluations and polished.z_mm2 <= plain.z_mm2
