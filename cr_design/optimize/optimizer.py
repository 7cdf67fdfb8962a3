"""The optimizer as a pipeline (pymoo's ``minimize(problem, algorithm, termination)``; no I/O here).

[`minimize`][cr_design.optimize.optimizer.minimize] reads top to bottom:

1. **Fitness.** The fitness (default: the reduced model's,
   `ReducedModelFitness`) declares its
   [`Capabilities`][cr_design.optimize.Capabilities] for the problem; ``variant="auto"`` is
   resolved from them, and a local pool is warmed for a batched fitness.
2. **GA.** [`run_ga`][cr_design.optimize.optimizer.run_ga] asks the [`GeneticAlgorithm`][cr_design.optimize.ga.GeneticAlgorithm] for genomes,
   evaluates the new ones on the executor, tells the GA their fitness, and hands every callback a
   [`Generation`][cr_design.optimize.Generation] before the first generation and after each, until
   the [`Termination`][cr_design.optimize.config.Termination] gives a reason to stop.
3. **Polish.** For a fitness whose w-sweep gives each candidate's grid-best winding,
   `polish_stage` descends from the run's best designs on the
   same executor, within the same wall-time budget.
4. **Result.** [`make_result`][cr_design.optimize.result.make_result] decodes the best genome and
   recomputes its error by fresh solves.

Checkpoints and the progress bar are callbacks ([`cr_design.optimize.observers`][cr_design.optimize.observers]), wired in by
[`cr_design.optimize.optimize`][cr_design.optimize.optimize], the CLI and the studies.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from concurrent.futures import Executor

import numpy as np

from cr_design.optimize.batch_fitness import REDUCED_MODEL
from cr_design.optimize.config import FitnessConfig, OptimizerConfig, Termination
from cr_design.optimize.fitness import Evaluation, Fitness, layout_for
from cr_design.optimize.ga import GeneticAlgorithm, Genome
from cr_design.optimize.parallel import evaluate_on, local_executor
from cr_design.optimize.polish import polish_stage, sweep_settings
from cr_design.optimize.problem import Problem
from cr_design.optimize.result import OptimizationResult, make_result
from cr_design.optimize.state import Callback, Generation, Resume, RunState, check_seed, objective_E_percent

__all__ = ["minimize", "run_ga"]

Evaluate = Callable[[FitnessConfig, list[Genome]], list[Evaluation]]
"""Evaluates genomes with fitness settings (the fitness on the run's executor)."""


def minimize(problem: Problem, config: OptimizerConfig | None = None, seed: int = 0,
             executor: Executor | None = None, fitness: Fitness | None = None,
             callbacks: Sequence[Callback] = (), resume: Resume | None = None) -> OptimizationResult:
    """Optimize a design: the GA, then the polish where the fitness allows it; the best design
    with its recomputed error.

    Args:
        problem: a [`DesignProblem`][cr_design.optimize.problem.DesignProblem] or [`MultiTargetProblem`][cr_design.optimize.problem.MultiTargetProblem].
        config: the stages' settings; default ``OptimizerConfig()``.
        seed: seed of the run's ``numpy.random.Generator``; the same seed gives the same result.
        executor: where evaluations run; default a local process pool over ``config.workers``
            CPUs (this process when 1). A Dask ``Client.get_executor()`` works too.
        fitness: a [`Fitness`][cr_design.optimize.Fitness] (default the reduced model's;
            tests pass a cheap stand-in, [`FunctionFitness`][cr_design.optimize.FunctionFitness]).
            Must be picklable for process pools.
        callbacks: observers called before the first generation and after each one.
        resume: go on from a completed generation of the same problem, config and seed.
    """
    fitness = fitness or REDUCED_MODEL
    can = fitness.capabilities(problem)
    config = (config or OptimizerConfig()).resolved(len(problem.targets), can.batched)
    seed = check_seed(seed)
    ga = GeneticAlgorithm(layout_for(problem, config.fitness.variant), config.ga, np.random.default_rng(seed))
    state = RunState()
    if resume is not None:
        ga.load_state_dict(resume.ga_state)
        state = resume.state

    def report(**kw) -> None:
        g = Generation(problem, config, seed, ga, state, resumed=resume is not None, **kw)
        for callback in callbacks:
            callback(g)

    t_start = time.perf_counter() - state.elapsed_s
    with _executor(executor, config.workers, can.batched) as (ex, workers):
        def evaluate(settings: FitnessConfig, genomes: list[Genome]) -> list[Evaluation]:
            return evaluate_on(ex, workers, fitness, problem, settings, genomes)

        stop = run_ga(ga, state, problem, config.fitness, config.termination, evaluate, report, t_start)
        best = ga.best[0]
        if can.grid_best_winding and config.polish.starts:
            budget = config.termination.budget_s
            sweep = sweep_settings(config.fitness)
            best = polish_stage(problem, config.fitness, config.polish, seed, best, state,
                                None if budget is None else t_start + budget,
                                lambda genomes: evaluate(sweep, genomes))
            state.elapsed_s = time.perf_counter() - t_start  # the run's wall time includes the polish
    return make_result(problem, config, seed, best, state.cache[best], ga.generation, state, stop)


def run_ga(ga: GeneticAlgorithm, state: RunState, problem: Problem, settings: FitnessConfig,
           termination: Termination, evaluate: Evaluate, report: Callable[..., None], t_start: float) -> str:
    """Generations of ``ga`` until ``termination`` gives a reason to stop (returned); ``report``
    sees the run before the first generation and after each (``started``, ``rate_per_s``,
    ``stop_reason``). ``t_start``: the ``time.perf_counter()`` at which the run's clock started."""
    stop = _stop(ga, state, termination) if ga.generation else None
    report(started=True, stop_reason=stop)
    while stop is None:
        rate = _generation(ga, state, problem, settings, evaluate)
        state.elapsed_s = time.perf_counter() - t_start
        state.history_s.append(state.elapsed_s)
        stop = _stop(ga, state, termination)
        report(started=False, rate_per_s=rate, stop_reason=stop)
    return stop


def _stop(ga: GeneticAlgorithm, state: RunState, termination: Termination) -> str | None:
    return termination.reason(ga.generation, ga.best[1], state.evaluations, state.elapsed_s)


def _generation(ga: GeneticAlgorithm, state: RunState, problem: Problem, settings: FitnessConfig,
                evaluate: Evaluate) -> float:
    """One generation: ask, evaluate the new genomes, tell; returns evaluations per second."""
    genomes = ga.ask(state.cache)
    todo = list(dict.fromkeys(g for g in genomes if g not in state.cache))
    t0 = time.perf_counter()
    for g, ev in zip(todo, evaluate(settings, todo)):
        state.cache[g] = ev
        state.evaluations += 1
        state.solves += ev.solves
        state.failed_solves += ev.failed_solves
    rate = len(todo) / max(time.perf_counter() - t0, 1e-9)
    ga.tell(genomes, [state.cache[g].z_mm2 for g in genomes])
    state.history.append(objective_E_percent(problem, ga.best[1]))
    return rate


class _executor:
    """Context manager: the given executor (not shut down here) or a local one."""

    def __init__(self, executor: Executor | None, workers: int | None, batched: bool = False):
        self.executor, self.workers, self.batched, self._cm = executor, workers, batched, None

    def __enter__(self) -> tuple[Executor, int]:
        if self.executor is not None:
            return self.executor, self.workers or 2
        self._cm = local_executor(self.workers, self.batched)
        return self._cm.__enter__()

    def __exit__(self, *exc) -> None:
        if self._cm is not None:
            self._cm.__exit__(*exc)
