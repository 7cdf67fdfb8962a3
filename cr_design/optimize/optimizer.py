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
from dataclasses import replace

import numpy as np

from cr_design.optimize.batch_fitness import REDUCED_MODEL
from cr_design.optimize.config import FitnessConfig, OptimizerConfig, Termination
from cr_design.optimize.fitness import Evaluation, Fitness, layout_for
from cr_design.optimize.ga import GeneticAlgorithm, Genome
from cr_design.optimize.parallel import evaluate_on, local_executor
from cr_design.optimize.polish import polish_stage, w_ceiling
from cr_design.optimize.problem import Problem
from cr_design.optimize.result import OptimizationResult, make_result
from cr_design.optimize.state import Callback, Generation, Resume, RunState, check_seed, objective_E_percent

__all__ = ["best_evaluated", "minimize", "run_ga", "search_end"]

Evaluate = Callable[[FitnessConfig, list[Genome]], list[Evaluation]]
"""Evaluates genomes with fitness settings (the fitness on the run's executor)."""


def minimize(problem: Problem, config: OptimizerConfig | None = None, seed: int = 0,
             executor: Executor | None = None, fitness: Fitness | None = None,
             callbacks: Sequence[Callback] = (), resume: Resume | None = None,
             deadline: float | None = None) -> OptimizationResult:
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
            Must be picklable for process pools. Its ``warm_up(problem)``, where it has one, runs
            before the run's clock starts (the batched solver's kernels: a first run compiles them).
        callbacks: observers called before the first generation and after each one.
        resume: go on from a completed generation of the same problem, config and seed.
        deadline: a ``time.perf_counter()`` value at which the search (GA and polish) ends, as at
            the end of ``config.termination.budget_s`` (whichever comes first; the stop reason is
            ``"budget"``): a command line's budget that counts its start-up and its outputs.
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

    warm_up = getattr(fitness, "warm_up", None)
    if warm_up is not None:  # a first run's compile is not the search's time (a forked pool inherits it)
        warm_up(problem)
    t_start = time.perf_counter() - state.elapsed_s
    with _executor(executor, config.workers, can.batched) as (ex, workers):
        def evaluate(settings: FitnessConfig, genomes: list[Genome]) -> list[Evaluation]:
            return evaluate_on(ex, workers, fitness, problem, settings, genomes)

        end = search_end(t_start, config.termination.budget_s, deadline)
        polished = can.grid_best_winding and config.polish.starts > 0 and not problem.optional_crossings
        stop = run_ga(ga, state, problem, config.fitness, config.termination, evaluate, report, t_start, end,
                      ceiling=polished and problem.motors == 1)
        best = best_evaluated(ga, state)
        if can.grid_best_winding and config.polish.starts and best in state.cache:  # (not one the budget cut)
            best = polish_stage(problem, config.fitness, config.polish, seed, best, state, end, evaluate)
            state.elapsed_s = time.perf_counter() - t_start  # the run's wall time includes the polish
        if problem.motors > 1 and config.polish.starts and best in state.cache:  # several motors: the
            from cr_design.optimize.motor_fitness import refine  # best body's windings, searched per target

            best, state.cache[best] = _refined(refine(problem, config.fitness, best, state.cache[best], state.cache),
                                               state)
            state.elapsed_s = time.perf_counter() - t_start
    return make_result(problem, config, seed, best, state.cache.get(best) or state.unfinished[best], ga.generation,
                       state, stop)


def _refined(found: tuple[Genome, Evaluation, int, int], state: RunState) -> tuple[Genome, Evaluation]:
    """The refined best (several motors) with its solves counted in ``state``."""
    g, ev, solves, failed = found
    state.solves += solves
    state.failed_solves += failed
    return g, ev


def search_end(t_start: float, budget_s: float | None, deadline: float | None) -> float | None:
    """The ``time.perf_counter()`` value at which the search ends: the first of ``t_start +
    budget_s`` and ``deadline`` (None: no time limit)."""
    ends = [t for t in (None if budget_s is None else t_start + budget_s, deadline) if t is not None]
    return min(ends) if ends else None


def run_ga(ga: GeneticAlgorithm, state: RunState, problem: Problem, settings: FitnessConfig,
           termination: Termination, evaluate: Evaluate, report: Callable[..., None], t_start: float,
           deadline: float | None = None, ceiling: bool = False) -> str:
    """Generations of ``ga`` until ``termination`` gives a reason to stop (returned); ``report``
    sees the run before the first generation and after each (``started``, ``rate_per_s``,
    ``stop_reason``). ``t_start``: the ``time.perf_counter()`` at which the run's clock started;
    ``deadline``: the one at which the search ends (default ``t_start`` + the budget,
    `search_end`). ``ceiling`` (a w-sweep run that the polish finishes, which solves its best over
    the whole w grid): from the second generation on, each candidate is marched up to the
    `cr_design.optimize.polish.w_ceiling` of the best design's winding only (``w_top``).

    With a wall-time budget, a generation is evaluated in waves and the budget is checked after
    each: a generation that would end past it stops there (``"budget"``), the GA stays at its
    last complete generation and what the cut generation evaluated is kept apart
    (``state.unfinished``), so that a checkpoint resumes exactly."""
    stop = _stop(ga, state, termination) if ga.generation else None
    report(started=True, stop_reason=stop)
    if deadline is None:
        deadline = search_end(t_start, termination.budget_s, None)
    while stop is None:
        now_settings = settings
        best = state.cache.get(ga.best[0]) if ceiling and ga.generation and settings.variant == "w-sweep" else None
        if best is not None:
            now_settings = replace(settings, w_top=w_ceiling(problem, max(best.w_index)))
        rate, complete = _generation(ga, state, problem, now_settings, evaluate, deadline)
        now = time.perf_counter()
        state.elapsed_s = now - t_start
        if complete:
            state.history_s.append(state.elapsed_s)
            stop = _stop(ga, state, termination) or ("budget" if deadline is not None and now >= deadline else None)
        else:
            stop = "budget"
        report(started=False, rate_per_s=rate, stop_reason=stop)
    return stop


def best_evaluated(ga: GeneticAlgorithm, state: RunState) -> Genome:
    """The run's best genome: the GA's (its elite keeps it) or, where a generation was cut short
    by the budget, the best of everything evaluated (the cache holds both)."""
    if ga.generation and all(ev.z_mm2 >= ga.best[1] for ev in state.unfinished.values()):
        return ga.best[0]
    pool = {**state.cache, **state.unfinished}
    return min(pool, key=lambda g: pool[g].z_mm2)


def _stop(ga: GeneticAlgorithm, state: RunState, termination: Termination) -> str | None:
    return termination.reason(ga.generation, ga.best[1], state.evaluations, state.elapsed_s)


#: A wave of a generation under a wall-time budget takes about this long, s.
WAVE_S = 0.25


def _generation(ga: GeneticAlgorithm, state: RunState, problem: Problem, settings: FitnessConfig,
                evaluate: Evaluate, deadline: float | None = None) -> tuple[float, bool]:
    """One generation: ask, evaluate the new genomes, tell; (evaluations per second, whether it
    completed). With a ``deadline`` (a ``time.perf_counter()`` value) the new genomes are
    evaluated in waves of about `WAVE_S` seconds; past the deadline the generation ends
    incomplete: the GA is set back to before its ask and told nothing."""
    before = ga.state_dict() if deadline is not None else None
    genomes = ga.ask(state.cache)
    todo = list(dict.fromkeys(g for g in genomes if g not in state.cache))
    t0 = time.perf_counter()
    new: dict[Genome, Evaluation] = {}
    wave = len(todo) if deadline is None else min(len(todo), 2)
    while len(new) < len(todo):
        part = todo[len(new):len(new) + wave]
        tw = time.perf_counter()
        for g, ev in zip(part, evaluate(settings, part)):
            new[g] = ev
            state.evaluations += 1
            state.solves += ev.solves
            state.failed_solves += ev.failed_solves
        done = len(new)
        if deadline is not None and done < len(todo):
            now = time.perf_counter()
            if now >= deadline:
                ga.load_state_dict(before)
                state.unfinished = new
                return done / max(now - t0, 1e-9), False
            per = max(now - tw, 1e-9) / len(part)  # the next wave: about WAVE_S, never past the deadline
            wave = max(1, min(len(todo) - done, int(min(WAVE_S, deadline - now) / per)))
    state.cache.update(new)
    rate = len(todo) / max(time.perf_counter() - t0, 1e-9)
    ga.tell(genomes, [state.cache[g].z_mm2 for g in genomes])
    state.history.append(objective_E_percent(problem, ga.best[1]))
    return rate, True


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
