"""Real reduced-model optimizations in this process, a process pool and a Dask cluster agree."""

from __future__ import annotations

import pytest

from cr_design.optimize import FitnessConfig, OptimizerConfig, optimize, study_problem
from cr_design.optimize.parallel import InlineExecutor, chunks

PROBLEM = study_problem("penetration-2", "inchworm:b=0.912")


def _config(**kw):
    return OptimizerConfig.from_settings(population=6, generations=2, min_generations=0, **kw)


@pytest.fixture(scope="module")
def inline():
    return optimize(PROBLEM, _config(workers=1), seed=2, progress=False)


def _same(a, b):
    assert b.design == a.design
    assert b.history == a.history
    assert (b.evaluations, b.solves, b.failed_solves) == (a.evaluations, a.solves, a.failed_solves)


def test_process_pool_gives_the_same_result(inline):
    _same(inline, optimize(PROBLEM, _config(workers=2), seed=2, progress=False))


def test_dask_local_cluster_gives_the_same_result(inline):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        result = optimize(PROBLEM, _config(), seed=2, progress=False, executor=client.get_executor())
    _same(inline, result)


def test_w_sweep_variant_on_the_real_model():
    """The w-sweep picks, for each (d, j), the w-grid value whose cold solve has the least z."""
    from cr_design.optimize.fitness import Evaluator

    problem = study_problem("penetration-2", "inchworm:b=0.606")
    ev = Evaluator(problem, FitnessConfig(variant="w-sweep", sweep_stride=8))
    genome = (4, 4, 8, 6, 3)  # Table 4's d for b = 0.606: 25 25 45 35 20
    res = ev(genome)
    assert res.failed_solves == 0 and len(res.w_index) == 1
    brute = Evaluator(problem, FitnessConfig(variant="w-gene"))
    wi = res.w_index[0]
    z = {i: brute(genome + (i,)).z_mm2 for i in range(max(0, wi - 3), min(problem.w_grid.size, wi + 4))}
    assert res.z_mm2 == pytest.approx(z[wi], rel=1e-9)
    assert res.z_mm2 <= min(z.values()) * (1 + 1e-9)  # a local minimum on the full grid
    from cr_design.metrics import error_percent_from_z

    assert error_percent_from_z(res.z_mm2, 6, 150.0) < 6.0  # the published shape, E about 4.7 % in our model


def test_chunks_keep_order_and_items():
    items = list(range(23))
    parts = chunks(items, 3)
    assert sum(parts, []) == items and len(parts) <= 6
    assert InlineExecutor().submit(sum, [1, 2]).result() == 3


@pytest.mark.parametrize("variant,seed", [("w-gene", 0), ("w-gene", 1), ("w-sweep", 0)])
def test_ga_finds_the_exhaustive_optimum_of_a_small_real_problem(variant, seed):
    """N = 3, d on 30..90/30, w on 20..50/2: 7 x 16 grid points, all solved; the GA must find the best
    while evaluating fewer than half of them."""
    import itertools

    from cr_design.optimize import Grid
    from cr_design.optimize.batch_fitness import REDUCED_MODEL

    problem = study_problem("plain", "circle", n_segments=3, d_grid=Grid(30, 90, 30), w_grid=Grid(20, 50, 2))
    grid = [k + (w,) for k in itertools.product(range(3), repeat=3) if sum(k) == problem.d_index_sum
            for w in range(problem.w_grid.size)]
    assert len(grid) == 7 * 16
    evals = REDUCED_MODEL(problem, FitnessConfig(variant="w-gene"), grid)
    i = min(range(len(grid)), key=lambda n: evals[n].z_mm2)
    best, g = evals[i].z_mm2, grid[i]
    r = optimize(problem, OptimizerConfig.from_settings(population=8, generations=10, min_generations=10, variant=variant,
                                          workers=1), seed=seed, progress=False)
    # the optimum itself: the same grid point (the fitness runs on the batched solver, the result is
    # recomputed by a cold single-design solve; the two agree to < 1e-6 mm, z to ~1e-8 relative)
    assert r.design.segments_mm == problem.segments_mm(g[:3])
    assert r.poses[0].w_grid_value == problem.w_grid.value(g[3])
    assert r.z_mm2 == pytest.approx(best, rel=1e-6)
    if variant == "w-gene":
        assert r.evaluations < len(grid) / 2


def test_a_batched_pool_has_the_kernel_loaded_before_its_first_task():
    """In a fresh process (no kernel loaded yet), a batched pool's worker finds it loaded."""
    import subprocess
    import sys

    code = ("from cr_design.optimize.parallel import local_executor\n"
            "from cr_design.models.batch.sweep_kernel import sweep_many\n"
            "def loaded():\n"
            "    return len(sweep_many.signatures)\n"
            "if __name__ == '__main__':\n"
            "    print(loaded())\n"
            "    with local_executor(2, batched=True) as (ex, n):\n"
            "        print(ex.submit(loaded).result())\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.split() == ["0", "1"]
