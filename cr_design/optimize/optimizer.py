"""``optimize(problem, config, seed)``: the GA loop joining problem, fitness, executor, checkpoints."""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from concurrent.futures import Executor
from pathlib import Path

import numpy as np

from cr_design.errors import InputError
from cr_design.metrics import error_percent_from_z
from cr_design.optimize.checkpoint import RunState, load_checkpoint, save_checkpoint
from cr_design.optimize.config import OptimizerConfig
from cr_design.optimize.fitness import Evaluation, evaluate_batch, layout_for
from cr_design.optimize.ga import GeneticAlgorithm, Genome
from cr_design.optimize.parallel import chunks, local_executor
from cr_design.optimize.problem import Problem, design_with_poses
from cr_design.optimize.result import OptimizationResult, PoseResult

Fitness = Callable[[Problem, OptimizerConfig, list[Genome]], list[Evaluation]]


def _evaluate(fitness: Fitness, problem: Problem, config: OptimizerConfig, genomes: list[Genome],
              executor: Executor, workers: int) -> list[Evaluation]:
    futures = [executor.submit(fitness, problem, config, part) for part in chunks(genomes, workers)]
    out: list[Evaluation] = []
    for f in futures:
        out.extend(f.result())
    return out


def _stop_reason(ga: GeneticAlgorithm, config: OptimizerConfig, best_z: float, elapsed_s: float) -> str | None:
    if ga.generation >= config.min_generations and best_z <= config.stop_z_mm2:
        return "z-threshold"
    if ga.generation >= config.generations:
        return "generations"
    if config.budget_s is not None and elapsed_s >= config.budget_s:
        return "budget"
    return None


def optimize(
    problem: Problem,
    config: OptimizerConfig | None = None,
    seed: int = 0,
    executor: Executor | None = None,
    progress: bool = True,
    checkpoint_dir: str | Path | None = None,
    resume: bool = False,
    fitness: Fitness | None = None,
) -> OptimizationResult:
    """Optimize a design with the GA; return the best design and its recomputed error.

    Args:
        problem: a :class:`DesignProblem` or :class:`MultiTargetProblem`.
        config: GA settings; default ``OptimizerConfig()``.
        seed: seed of the run's ``numpy.random.Generator``; the same seed gives the same result.
        executor: where evaluations run; default a local process pool over ``config.workers``
            CPUs (this process when 1). A Dask ``Client.get_executor()`` works too.
        progress: draw a progress bar on stderr (generation, best E, evaluations per second).
        checkpoint_dir: write ``checkpoint.json`` there after each generation.
        resume: continue from the checkpoint in ``checkpoint_dir`` (which must match problem,
            config and seed) instead of starting afresh.
        fitness: the batch fitness function (``evaluate_batch``, the reduced model, by default;
            tests pass a cheap stand-in). Must be picklable for process pools.
    """
    from cr_design.progress import Progress

    config = (config or OptimizerConfig()).resolved(len(problem.targets))
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise InputError(f"seed: expected an integer >= 0, got {seed!r}")
    seed = int(seed)
    fitness = fitness or evaluate_batch
    layout = layout_for(problem, config.variant)
    ga = GeneticAlgorithm(layout, config, np.random.default_rng(seed))
    state = RunState()
    pdict, cdict = problem.to_dict(), config.to_dict()
    if resume:
        if checkpoint_dir is None:
            raise InputError("resume: needs checkpoint_dir")
        ck = load_checkpoint(checkpoint_dir)
        if ck["problem"] != _roundtrip(pdict) or ck["seed"] != seed:
            raise InputError(f"--resume: the checkpoint in {str(checkpoint_dir)!r} is of another problem or seed")
        free = ("generations", "budget_s", "workers")  # may change on resume; the rest shapes the search
        if {k: v for k, v in ck["config"].items() if k not in free} != {k: v for k, v in _roundtrip(cdict).items()
                                                                         if k not in free}:
            raise InputError(f"--resume: the checkpoint in {str(checkpoint_dir)!r} was run with other GA settings")
        ga.load_state_dict(ck["ga"])
        state = RunState.from_dict(ck["state"])
    elif checkpoint_dir is not None:  # generation 0: a run killed before its first generation resumes too
        save_checkpoint(checkpoint_dir, pdict, cdict, seed, ga.state_dict(), state)

    t_start = time.perf_counter() - state.elapsed_s
    stop = _stop_reason(ga, config, ga.best[1], state.elapsed_s) if ga.generation else None
    with _executor(executor, config.workers) as (ex, workers), \
            Progress(config.generations, "optimize", enabled=progress) as bar:
        bar.count = ga.generation
        while stop is None:
            genomes = ga.ask(state.cache)
            todo = list(dict.fromkeys(g for g in genomes if g not in state.cache))
            t0 = time.perf_counter()
            for g, ev in zip(todo, _evaluate(fitness, problem, config, todo, ex, workers)):
                state.cache[g] = ev
                state.evaluations += 1
                state.solves += ev.solves
                state.failed_solves += ev.failed_solves
            rate = len(todo) / max(time.perf_counter() - t0, 1e-9)
            ga.tell(genomes, [state.cache[g].z_mm2 for g in genomes])
            best_g, best_z = ga.best
            state.history.append(_objective_E(problem, best_z))
            state.elapsed_s = time.perf_counter() - t_start
            state.history_s.append(state.elapsed_s)
            stop = _stop_reason(ga, config, best_z, state.elapsed_s)
            if checkpoint_dir is not None:
                save_checkpoint(checkpoint_dir, pdict, cdict, seed, ga.state_dict(), state, finished=stop is not None)
            bar.update(1, f"gen {ga.generation} best E {state.history[-1]:.2f} % {rate:.1f} eval/s")
    best_g, _ = ga.best
    return _result(problem, config, seed, best_g, state.cache[best_g], ga.generation, state, stop)


def _roundtrip(obj: dict) -> dict:
    import json

    from cr_design.io import dumps

    return json.loads(dumps(obj))


class _executor:
    """Context manager: the given executor (not shut down here) or a local one."""

    def __init__(self, executor: Executor | None, workers: int | None):
        self.executor, self.workers, self._cm = executor, workers, None

    def __enter__(self) -> tuple[Executor, int]:
        if self.executor is not None:
            return self.executor, self.workers or 2
        self._cm = local_executor(self.workers)
        return self._cm.__enter__()

    def __exit__(self, *exc) -> None:
        if self._cm is not None:
            self._cm.__exit__(*exc)


def _objective_E(problem: Problem, z: float) -> float:
    """E (percent) of an objective value: RMS over all poses' points (max: of the worst pose)."""
    t = 1 if problem.objective == "max" else len(problem.targets)
    return error_percent_from_z(z, t * problem.points, problem.length_mm)


def _result(problem: Problem, config: OptimizerConfig, seed: int, genome: Genome, ev: Evaluation,
            generations: int, state: RunState, stop: str) -> OptimizationResult:
    """Decode the best genome and recompute its error by fresh solves (as ``simulate`` does)."""
    layout = layout_for(problem, config.variant)
    d, j, _ = layout.split(np.asarray(genome, dtype=np.int64))
    base = problem.base_design(d, j)
    w_values = [problem.w_grid.value(i) for i in ev.w_index]
    windings = [problem.winding_mm(base, w) for w in w_values]
    design = design_with_poses(problem, base, windings)
    poses = tuple(_pose_result(problem, t, base.with_winding(wm), wm, wv)
                  for t, wm, wv in zip(problem.targets, windings, w_values))
    pose_z = [p.z_mm2 for p in poses]
    z = float(max(pose_z) if problem.objective == "max" else sum(pose_z))
    E = error_percent_from_z(sum(pose_z), len(poses) * problem.points, problem.length_mm)
    return OptimizationResult(
        design=design, E_percent=E, z_mm2=z, poses=poses, generations=generations,
        evaluations=state.evaluations, solves=state.solves, failed_solves=state.failed_solves,
        wall_s=state.elapsed_s, history=tuple(state.history), history_s=tuple(state.history_s), stop_reason=stop, seed=seed,
        problem=_roundtrip(problem.to_dict()), config=config.to_dict(),
    )


def _pose_result(problem: Problem, spec: str, design, winding_mm: float, w_value: float) -> PoseResult:
    from cr_design.metrics import target_error
    from cr_design.models import simulate
    from cr_design.targets import make_target

    shape = simulate(design)
    err = target_error(shape, make_target(spec, problem.length_mm), problem.points)
    if err is None:
        return PoseResult(spec, winding_mm, w_value, math.inf, math.inf, False, shape.message)
    return PoseResult(spec, winding_mm, w_value, err.z_mm2, err.E_percent, True)
