"""The wall-time budget is checked inside a generation: a slow generation stops at the budget, and
the run resumes from its checkpoint as if it had not been cut short."""

from __future__ import annotations

import time

import pytest

from cr_design.optimize import FunctionFitness, OptimizerConfig, minimize, study_problem
from cr_design.optimize.checkpoint import resume_point
from cr_design.optimize.fitness import evaluate_each
from cr_design.optimize.observers import Checkpointer

#: The w-gene path on the single-design model: a generation of 24 takes about 0.3-1 s here.
PROBLEM = study_problem("penetration-2", "inchworm:b=0.606")
SLOW_S = 0.03


def slow_fitness(problem, config, genomes):
    """The real fitness, each genome at least SLOW_S seconds (a generation far slower than the budget)."""
    out = []
    for g in genomes:
        t0 = time.perf_counter()
        out.extend(evaluate_each(problem, config, [g]))
        time.sleep(max(0.0, SLOW_S - (time.perf_counter() - t0)))
    return out


SLOW = FunctionFitness(slow_fitness)


def _config(**kw):
    return OptimizerConfig.from_settings(population=40, generations=3, min_generations=3, workers=1,
                                         variant="w-gene", polish_starts=0, **kw)


def test_a_generation_slower_than_the_budget_stops_at_the_budget():
    budget = 0.4  # a generation of 40 genomes takes at least 40 * SLOW_S = 1.2 s
    t0 = time.perf_counter()
    r = minimize(PROBLEM, _config(budget_s=budget), seed=3, fitness=SLOW)
    wall = time.perf_counter() - t0
    assert r.stop_reason == "budget"
    assert r.generations == 0 and 0 < r.evaluations < 40
    assert r.wall_s < budget + 0.25 + SLOW_S
    assert wall < budget + 2.0  # the recompute of the best design included
    assert r.E_percent < 100.0  # the best of what it evaluated, recomputed


def test_a_run_cut_inside_a_generation_resumes_exactly(tmp_path):
    full = minimize(PROBLEM, _config(), seed=3, fitness=SLOW)
    cut = minimize(PROBLEM, _config(budget_s=1.5), seed=3, fitness=SLOW, callbacks=[Checkpointer(tmp_path)])
    assert cut.stop_reason == "budget" and cut.generations < 3
    point = resume_point(tmp_path, PROBLEM, _config(), seed=3)
    assert point.ga_state["generation"] == cut.generations  # the GA was set back to its last complete generation
    resumed = minimize(PROBLEM, _config(), seed=3, fitness=SLOW, resume=point)
    assert resumed.design == full.design and resumed.E_percent == pytest.approx(full.E_percent, rel=1e-12)
    assert resumed.history == pytest.approx(full.history, rel=1e-12)


def test_a_deadline_ends_the_search_before_the_budget():
    """``deadline`` (a command line's budget, which counts its start-up and keeps time for its outputs)
    ends a slow generation as the budget does, whichever comes first."""
    t0 = time.perf_counter()
    r = minimize(PROBLEM, _config(budget_s=30.0), seed=3, fitness=SLOW, deadline=t0 + 0.4)
    assert r.stop_reason == "budget"
    assert r.generations == 0 and 0 < r.evaluations < 40
    assert time.perf_counter() - t0 < 0.4 + 2.0  # the recompute of the best design included


def test_the_command_line_budget_counts_the_start_of_the_process():
    from cr_design.cli.optimize import process_started

    age = time.perf_counter() - process_started()
    assert 0.05 < age < 60.0  # this process started (interpreter, pytest, imports) before now


def test_the_command_line_budget_keeps_more_time_for_a_recompute_with_friction():
    from cr_design.cli.optimize import FINISH_MORE_S, FINISH_S, finish_s

    assert finish_s(PROBLEM) == FINISH_S
    assert finish_s(study_problem("penetration-2", "inchworm:b=0.606", friction_coefficient=0.2)) == FINISH_S + FINISH_MORE_S


class _SlowWarmUp:
    """The real fitness (fast, batched: a generation of 40 takes ~10 ms) behind a warm-up that takes
    longer than the whole budget, as a first run's compile of the batched solver's kernels does."""

    def __init__(self, warm_s: float) -> None:
        from cr_design.optimize.batch_fitness import REDUCED_MODEL

        self.inner, self.warm_s, self.warmed = REDUCED_MODEL, warm_s, 0

    def capabilities(self, problem):
        return self.inner.capabilities(problem)

    def warm_up(self, problem) -> None:
        self.warmed += 1
        time.sleep(self.warm_s)

    def __call__(self, problem, config, genomes):
        return self.inner(problem, config, genomes)


def test_the_fitness_warm_up_is_not_spent_from_the_budget():
    """A budget shorter than the warm-up still runs its generations: the clock starts after it."""
    fit = _SlowWarmUp(1.0)
    cfg = OptimizerConfig.from_settings(population=16, generations=2, min_generations=2, workers=1,
                                        polish_starts=0, budget_s=0.8)
    r = minimize(PROBLEM, cfg, seed=3, fitness=fit)
    assert fit.warmed == 1
    assert r.stop_reason != "budget" and r.generations == 2
    assert r.wall_s < 0.8  # the run's own clock leaves the warm-up out
