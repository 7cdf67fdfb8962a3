"""The optimizer's stages: a fitness is asked for its capabilities (never which function it is),
the termination names why a run stops, the settings split by stage round-trip, and one z table
serves the GA and the exhaustive search."""

from __future__ import annotations

import json

import numpy as np
import pytest

from cr_design.errors import InputError
from cr_design.design import Discs
from cr_design.optimize import (
    Capabilities,
    FitnessConfig,
    FunctionFitness,
    OptimizationResult,
    OptimizerConfig,
    Termination,
    minimize,
    study_problem,
)
from cr_design.optimize.batch_fitness import REDUCED_MODEL, batched_solver_covers, evaluate_genomes, z_table
from cr_design.optimize.fitness import evaluate_each
from cr_design.optimize.grid import Grid
from tests.test_optimize_pinned import CASES

PLAIN = study_problem("plain", "circle")
SMALL = OptimizerConfig.from_settings(population=12, generations=6, min_generations=6, workers=1, polish_starts=4,
                                      polish_patience=8)


@pytest.fixture(scope="module")
def default_run():
    return minimize(PLAIN, SMALL, seed=0)


def test_a_custom_fitness_with_grid_best_windings_gets_the_polish(default_run):
    """The same batched evaluations behind a custom fitness: the same run, polish included."""
    custom = FunctionFitness(evaluate_genomes, Capabilities(batched=True, grid_best_winding=True))
    r = minimize(PLAIN, SMALL, seed=0, fitness=custom)
    want = CASES["plain circle, batched w-sweep, polish"][2]
    assert r.design == default_run.design and r.E_percent == default_run.E_percent
    assert r.evaluations == default_run.evaluations == want["evaluations"]
    assert default_run.wall_s > default_run.history_s[-1]  # the polish ran after the last generation


def test_a_fitness_without_grid_best_windings_gets_no_polish(default_run):
    batched_only = FunctionFitness(evaluate_genomes, Capabilities(batched=True))
    r = minimize(PLAIN, SMALL, seed=0, fitness=batched_only)
    assert r.config.fitness.variant == "w-sweep"  # batched: auto searches d only
    assert r.wall_s == r.history_s[-1] and r.evaluations < default_run.evaluations
    assert r.history[:4] == default_run.history[:4]  # the same GA


def test_the_reduced_fitness_declares_the_batch_where_the_batched_solver_covers_the_problem():
    friction = study_problem("plain", "circle", friction_coefficient=0.1)
    rigid = study_problem("plain", "circle", friction_coefficient=0.1, disc_template=Discs(rigid=True))
    weight = study_problem("plain", "circle", gravity=True)
    motors = study_problem("plain", "circle", motors=2)
    assert batched_solver_covers(PLAIN) and batched_solver_covers(friction)  # friction on its slip branch
    assert batched_solver_covers(rigid)  # rigid discs, with friction too
    assert batched_solver_covers(weight)  # gravity (-y: the wound tendon stays taut as the rod settles)
    assert not batched_solver_covers(motors)  # several motors: the single-design model
    for covered in (PLAIN, friction, rigid, weight):
        assert REDUCED_MODEL.capabilities(covered) == Capabilities(batched=True, grid_best_winding=True)
    assert REDUCED_MODEL.capabilities(motors) == Capabilities()
    assert OptimizerConfig().resolved(1, REDUCED_MODEL.capabilities(motors).batched).fitness.variant == "w-gene"


@pytest.mark.parametrize("direction", ["wind", "release"])
def test_the_batched_friction_fitness_is_the_single_design_friction_fitness(direction):
    """The same genomes scored on the batched friction sweep and one by one on the CasADi friction
    solve (w as a gene: one cold solve at the gene's winding) give the same z."""
    problem = study_problem("plain", "circle", friction_coefficient=0.2, direction=direction)
    config = FitnessConfig(variant="w-gene")
    rng = np.random.default_rng(1)
    from cr_design.optimize.fitness import layout_for
    from cr_design.optimize.ga import GeneticAlgorithm
    from cr_design.optimize.config import GAConfig

    ga = GeneticAlgorithm(layout_for(problem, "w-gene"), GAConfig(population=8), rng)
    genomes = [tuple(int(v) for v in g) for g in ga.ask()]
    batched = evaluate_genomes(problem, config, genomes)
    single = evaluate_each(problem, config, genomes)
    compared = 0
    for b, s in zip(batched, single):
        assert b.w_index == s.w_index
        if np.isfinite(s.z_mm2) and s.failed_solves == 0:
            assert b.z_mm2 == pytest.approx(s.z_mm2, rel=1e-6, abs=1e-9)
            compared += 1
    assert compared >= 4


@pytest.mark.parametrize("generation, z, evaluations, elapsed, reason", [
    (100, 0.5, 10, 1.0, "z-threshold"), (99, 0.5, 10, 1.0, None), (100, 2.0, 10, 1.0, None),
    (200, 2.0, 10, 1.0, "generations"), (5, 2.0, 500, 1.0, "evaluations"), (5, 2.0, 10, 60.0, "budget"),
])
def test_termination_names_why_a_run_stops(generation, z, evaluations, elapsed, reason):
    t = Termination(generations=200, min_generations=100, stop_z_mm2=1.0, evaluations=500, budget_s=60.0)
    assert t.reason(generation, z, evaluations, elapsed) == reason


def test_an_evaluation_budget_stops_the_run():
    cfg = OptimizerConfig.from_settings(population=8, generations=50, min_generations=50, workers=1,
                                        polish_starts=0, evaluations=20)
    r = minimize(PLAIN, cfg, seed=2)
    assert r.stop_reason == "evaluations" and 20 <= r.evaluations < 28 and r.generations < 50


@pytest.mark.parametrize("settings, match", [
    ({"populaton": 8}, "unknown settings.*populaton"), ({"evaluations": 0}, "evaluations"),
    ({"polish_starts": -1}, "polish_starts"), ({"sweep_stride": 0}, "sweep_stride"),
])
def test_bad_settings_name_the_setting(settings, match):
    with pytest.raises(InputError, match=match):
        OptimizerConfig.from_settings(**settings)


def test_config_round_trips_through_its_json_by_stage():
    cfg = OptimizerConfig.from_settings(population=10, budget_s=3.5, variant="w-gene", polish_patience=3, workers=2)
    obj = json.loads(json.dumps(cfg.to_dict()))
    assert set(obj) == {"ga", "termination", "fitness", "polish", "workers"} and obj["polish"]["patience"] == 3
    assert OptimizerConfig.from_dict(obj) == cfg
    with pytest.raises(InputError, match="config.ga: unknown fields"):
        OptimizerConfig.from_dict({**obj, "ga": {**obj["ga"], "size": 3}})


def test_a_result_round_trips_through_its_report(default_run):
    back = OptimizationResult.from_report_dict(json.loads(json.dumps(default_run.to_report_dict())))
    assert back == default_run  # shapes are not compared
    assert back.to_report_dict() == default_run.to_report_dict()


def test_the_z_table_groups_designs_of_different_topology_classes():
    """On a 3 mm grid the designs have different station counts; one call gives what each design
    alone gives."""
    problem = study_problem("plain", "circle", n_segments=3, length_mm=60.0, d_grid=Grid(12, 30, 3, "d_grid"),
                            w_grid=Grid(2, 30, 4, "w_grid"))
    designs = [problem.base_design(k) for k in ((0, 4, 4), (1, 3, 4), (2, 2, 4), (4, 4, 0))]
    z, failed = z_table(problem, designs, problem.w_grid.values)
    assert z.shape == (4, 1, problem.w_grid.size) and failed.shape == (4,)
    for i, d in enumerate(designs):
        zi, fi = z_table(problem, [d], problem.w_grid.values)
        np.testing.assert_array_equal(zi[0], z[i])
        assert fi[0] == failed[i]
    assert np.isfinite(z[:, 0, 0]).all()


def test_the_polish_settings_keep_the_fitness_settings_but_the_variant():
    from cr_design.optimize.polish import sweep_settings

    cfg = FitnessConfig(variant="w-gene", sweep_stride=4, penalty_z_mm2=1e9)
    assert sweep_settings(cfg) == FitnessConfig(variant="w-sweep", sweep_stride=4, penalty_z_mm2=1e9)



def test_a_kick_reverses_a_block_of_segments_half_of_the_time():
    """Half of the kicks reverse a block of consecutive segments (more than one polish step away),
    which swaps and steps reach only in many moves."""
    from cr_design.optimize.polish import kick

    k, rng = (3, 0, 5, 5, 9, 8), np.random.default_rng(1)
    reversals = {k[:a] + k[a:c][::-1] + k[c:] for a in range(6) for c in range(a + 2, 7)} - {k}
    share = np.mean([kick(PLAIN, k, (), rng, 1)[0] in reversals for _ in range(400)])
    assert 0.4 < share < 0.65


@pytest.mark.parametrize("w_top", [None, 0, 30])
def test_a_w_ceiling_marches_each_candidate_up_to_it(w_top):
    """``w_top`` (the polish's ceiling): each candidate at its best winding up to that w-grid index,
    for as many solves; the grid-best winding of this design (index 33) lies above 30."""
    from cr_design.optimize.polish import w_ceiling

    genome = (6, 1, 6, 6, 5, 6)
    full = evaluate_genomes(PLAIN, FitnessConfig(variant="w-sweep"), [genome])[0]
    part = evaluate_genomes(PLAIN, FitnessConfig(variant="w-sweep", w_top=w_top), [genome])[0]
    top = PLAIN.w_grid.size - 1 if w_top is None else w_top
    assert full.w_index == (33,) and full.solves == PLAIN.w_grid.size
    assert part.solves == top + 1 and part.w_index[0] <= top and np.isfinite(part.z_mm2)
    assert (part == full) == (w_top is None) and part.z_mm2 >= full.z_mm2
    assert w_ceiling(PLAIN, 33) == 49 and w_ceiling(PLAIN, 4) == 14 and w_ceiling(PLAIN, 120) == PLAIN.w_grid.size - 1
