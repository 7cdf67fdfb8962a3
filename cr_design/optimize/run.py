"""``optimize(problem, config, seed)``: the GA core with the usual observers wired in.

[`optimize`][cr_design.optimize.run.optimize] is [`cr_design.optimize.optimizer.minimize`][cr_design.optimize.optimizer.minimize] plus what a run on a terminal
wants: a progress bar on stderr (``progress``), a checkpoint after every generation
(``checkpoint_dir``) and resuming from one (``resume``). Further observers come in ``callbacks``.
"""

from __future__ import annotations

from collections.abc import Sequence
from concurrent.futures import Executor
from pathlib import Path

from cr_design.errors import InputError
from cr_design.optimize.batch_fitness import REDUCED_MODEL
from cr_design.optimize.checkpoint import resume_point
from cr_design.optimize.config import OptimizerConfig
from cr_design.optimize.fitness import Fitness
from cr_design.optimize.observers import Checkpointer, ProgressBar
from cr_design.optimize.optimizer import minimize
from cr_design.optimize.state import Callback, check_seed
from cr_design.optimize.problem import Problem
from cr_design.optimize.result import OptimizationResult


def optimize(
    problem: Problem,
    config: OptimizerConfig | None = None,
    seed: int = 0,
    executor: Executor | None = None,
    progress: bool = True,
    checkpoint_dir: str | Path | None = None,
    resume: bool = False,
    fitness: Fitness | None = None,
    callbacks: Sequence[Callback] = (),
    deadline: float | None = None,
) -> OptimizationResult:
    """Optimize a design with the GA; return the best design and its recomputed error.

    Args:
        problem: a [`DesignProblem`][cr_design.optimize.problem.DesignProblem] or [`MultiTargetProblem`][cr_design.optimize.problem.MultiTargetProblem].
        config: the stages' settings; default ``OptimizerConfig()``.
        seed: seed of the run's ``numpy.random.Generator``; the same seed gives the same result.
        executor: where evaluations run; default a local process pool over ``config.workers``
            CPUs (this process when 1). A Dask ``Client.get_executor()`` works too.
        progress: draw a progress bar on stderr (generation, best E, evaluations per second).
        checkpoint_dir: write ``checkpoint.json`` there after each generation.
        resume: continue from the checkpoint in ``checkpoint_dir`` (which must match problem,
            config and seed) instead of starting afresh.
        fitness: a [`Fitness`][cr_design.optimize.Fitness] (default the reduced model's;
            tests pass a cheap stand-in; robust optimization:
            [`RobustFitness`][cr_design.optimize.robust_fitness.RobustFitness], whose result is
            re-scored on a fresh sample). Must be picklable for process pools.
        callbacks: further observers, called before the first generation and after each one.
        deadline: a ``time.perf_counter()`` value at which the search ends, as at the end of the
            budget (whichever comes first; [`minimize`][cr_design.optimize.optimizer.minimize]).
    """
    fitness = fitness or REDUCED_MODEL
    config = (config or OptimizerConfig()).resolved(len(problem.targets), fitness.capabilities(problem).batched)
    seed = check_seed(seed)
    start = None
    if resume:
        if checkpoint_dir is None:
            raise InputError("resume: needs checkpoint_dir")
        start = resume_point(checkpoint_dir, problem, config, seed)
    observers: list[Callback] = [Checkpointer(checkpoint_dir)] if checkpoint_dir is not None else []
    with ProgressBar(config.termination.generations, enabled=progress) as bar:
        result = minimize(problem, config, seed, executor=executor, fitness=fitness,
                          callbacks=[*observers, bar, *callbacks], resume=start, deadline=deadline)
    # the last stage: a fitness that declares it re-scores the result (the robust one: on a fresh sample)
    return fitness.rescore(result) if fitness.capabilities(problem).rescores else result
