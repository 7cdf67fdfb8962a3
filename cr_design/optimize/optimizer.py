"""The GA loop joining problem, fitness and executor; observers see each generation (no I/O here).

:func:`minimize` is the core (pymoo's ``minimize(problem, algorithm, termination)``): it asks the
GA for genomes, evaluates the new ones through the executor, tells the GA their fitness and,
once before the first generation and after each, hands every callback a :class:`Generation`.
Checkpoints and the progress bar are such callbacks (:mod:`cr_design.optimize.observers`), wired
in by :func:`cr_design.optimize.optimize`, the CLI and the studies; this module neither reads
nor writes files nor prints.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from concurrent.futures import Executor
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from cr_design.errors import InputError
from cr_design.metrics import error_percent_from_z
from cr_design.optimize.config import OptimizerConfig
from cr_design.optimize.batch_fitness import applies as batched, evaluate_batch
from cr_design.optimize.fitness import Evaluation, layout_for
from cr_design.optimize.ga import GeneticAlgorithm, Genome
from cr_design.optimize.parallel import chunks, local_executor
from cr_design.optimize.polish import polish, sweep_config
from cr_design.optimize.problem import Problem, design_with_poses
from cr_design.optimize.result import OptimizationResult, PoseResult

Fitness = Callable[[Problem, OptimizerConfig, list[Genome]], list[Evaluation]]


@dataclass
class RunState:
    """The mutable bookkeeping of a run besides the GA itself."""

    cache: dict[Genome, Evaluation] = field(default_factory=dict)
    """Fitness of every distinct genome evaluated so far."""
    history: list[float] = field(default_factory=list)
    """Best E (percent) after each generation."""
    history_s: list[float] = field(default_factory=list)
    """Elapsed wall time at the end of each generation, s."""
    evaluations: int = 0
    """Distinct genomes evaluated."""
    solves: int = 0
    """Equilibrium solves."""
    failed_solves: int = 0
    """Solves that did not converge."""
    elapsed_s: float = 0.0
    """Wall time of the completed generations, s."""

    def to_dict(self, cache: bool = True) -> dict:
        """JSON form (checkpoints); ``cache=False`` leaves the fitness cache out (a checkpoint writer
        encodes it entry by entry, :func:`cache_entry`, and adds it as the last key)."""
        out = {
            "history": list(self.history),
            "history_s": list(self.history_s),
            "evaluations": self.evaluations,
            "solves": self.solves,
            "failed_solves": self.failed_solves,
            "elapsed_s": self.elapsed_s,
        }
        if cache:
            out["cache"] = [cache_entry(g, e) for g, e in self.cache.items()]
        return out

    @classmethod
    def from_dict(cls, obj: dict) -> RunState:
        """Inverse of :meth:`to_dict`."""
        cache = {tuple(int(v) for v in g): Evaluation(float(z), tuple(float(v) for v in pz), tuple(int(v) for v in wi),
                                                      int(s), int(f))
                 for g, z, pz, wi, s, f in obj["cache"]}
        return cls(cache, [float(v) for v in obj["history"]], [float(v) for v in obj["history_s"]],
                   int(obj["evaluations"]), int(obj["solves"]), int(obj["failed_solves"]), float(obj["elapsed_s"]))


def cache_entry(genome: Genome, ev: Evaluation) -> list:
    """One entry of :attr:`RunState.cache` in JSON form (read back by :meth:`RunState.from_dict`)."""
    return [list(genome), ev.z_mm2, list(ev.pose_z_mm2), list(ev.w_index), ev.solves, ev.failed_solves]


@dataclass(frozen=True)
class Resume:
    """Where a run goes on from: the GA's state and the bookkeeping of its completed generations."""

    ga_state: dict
    """:meth:`GeneticAlgorithm.state_dict` of the last completed generation."""
    state: RunState
    """The run's bookkeeping then."""


@dataclass(frozen=True, eq=False)
class Generation:
    """What a callback sees: the run before its first generation (``started``) or after one.

    ``algorithm`` and ``state`` are the live objects of the run, to be read, not changed.
    """

    problem: Problem
    config: OptimizerConfig
    """The resolved config (``variant`` concrete)."""
    seed: int
    algorithm: GeneticAlgorithm
    state: RunState
    started: bool
    """True for the call before the first generation of this call of :func:`minimize`."""
    resumed: bool
    """The run goes on from a :class:`Resume`."""
    rate_per_s: float = 0.0
    """Evaluations per second in the last generation."""
    stop_reason: str | None = None
    """Why the run stops after this generation; None while it goes on."""

    @property
    def generation(self) -> int:
        """Generations completed."""
        return self.algorithm.generation

    @property
    def best_E_percent(self) -> float:
        """The best E so far, percent (nan before the first generation)."""
        return self.state.history[-1] if self.state.history else math.nan


class Callback(Protocol):
    """An observer of a run (pymoo's ``Callback``), called with each :class:`Generation`."""

    def __call__(self, generation: Generation) -> None: ...


def minimize(problem: Problem, config: OptimizerConfig | None = None, seed: int = 0,
             executor: Executor | None = None, fitness: Fitness | None = None,
             callbacks: Sequence[Callback] = (), resume: Resume | None = None) -> OptimizationResult:
    """Optimize a design with the GA; return the best design and its recomputed error.

    Args:
        problem: a :class:`DesignProblem` or :class:`MultiTargetProblem`.
        config: GA settings; default ``OptimizerConfig()``.
        seed: seed of the run's ``numpy.random.Generator``; the same seed gives the same result.
        executor: where evaluations run; default a local process pool over ``config.workers``
            CPUs (this process when 1). A Dask ``Client.get_executor()`` works too.
        fitness: the batch fitness function (``evaluate_batch``, the reduced model, by default;
            tests pass a cheap stand-in). Must be picklable for process pools.
        callbacks: observers called before the first generation and after each one.
        resume: go on from a completed generation of the same problem, config and seed.
    """
    config = (config or OptimizerConfig()).resolved(len(problem.targets), batched(problem))
    seed = check_seed(seed)
    fitness = fitness or evaluate_batch
    ga = GeneticAlgorithm(layout_for(problem, config.variant), config, np.random.default_rng(seed))
    state = RunState()
    if resume is not None:
        ga.load_state_dict(resume.ga_state)
        state = resume.state

    def tell_all(**kw) -> None:
        report = Generation(problem, config, seed, ga, state, resumed=resume is not None, **kw)
        for callback in callbacks:
            callback(report)

    t_start = time.perf_counter() - state.elapsed_s
    stop = _stop_reason(ga, config, ga.best[1], state.elapsed_s) if ga.generation else None
    tell_all(started=True, stop_reason=stop)
    with _executor(executor, config.workers, fitness is evaluate_batch and batched(problem)) as (ex, workers):
        while stop is None:
            rate = _generation(ga, state, fitness, problem, config, ex, workers)
            state.elapsed_s = time.perf_counter() - t_start
            state.history_s.append(state.elapsed_s)
            stop = _stop_reason(ga, config, ga.best[1], state.elapsed_s)
            tell_all(started=False, rate_per_s=rate, stop_reason=stop)
        best_g, _ = ga.best
        if fitness is evaluate_batch and config.polish_starts:  # on the same executor
            deadline = None if config.budget_s is None else t_start + config.budget_s
            cfg = sweep_config(config)
            best_g = _polish(problem, config, seed, best_g, state, deadline,
                             lambda genomes: _evaluate(fitness, problem, cfg, genomes, ex, workers))
            state.elapsed_s = time.perf_counter() - t_start  # the run's wall time includes the polish
    return _result(problem, config, seed, best_g, state.cache[best_g], ga.generation, state, stop)


def _polish(problem: Problem, config: OptimizerConfig, seed: int, genome: Genome, state: RunState,
            deadline: float | None, evaluate_many: Callable[[list[Genome]], list[Evaluation]]) -> Genome:
    """The best genome after :func:`cr_design.optimize.polish.polish`: descents from the run's
    ``config.polish_starts`` best distinct genomes, then kicks until ``config.polish_patience`` in a
    row find nothing better (``genome`` itself where all that finds nothing better).

    The polish costs at most twice as many equilibrium solves as the GA did, and ends with the
    budget; its kicks draw from their own generator, seeded by ``seed``."""
    ranked = sorted(state.cache, key=lambda g: state.cache[g].z_mm2)
    out = polish(problem, config, [genome] + ranked, max_starts=config.polish_starts,
                 max_candidates=max(1, 2 * state.solves // problem.w_grid.size), deadline=deadline,
                 patience=config.polish_patience, rng=np.random.default_rng([seed, 1]),
                 evaluate_many=evaluate_many)
    if out is None:
        return genome
    g, ev, count = out
    state.evaluations += count
    state.solves += count * problem.w_grid.size
    if not ev.z_mm2 < state.cache[genome].z_mm2:
        return genome
    state.cache[g] = ev
    if state.history:  # the last generation's best now includes the polish
        state.history[-1] = _objective_E(problem, ev.z_mm2)
    return g


def check_seed(seed: object) -> int:
    """The seed as an int; InputError unless it is an integer >= 0."""
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise InputError(f"seed: expected an integer >= 0, got {seed!r}")
    return int(seed)


def _generation(ga: GeneticAlgorithm, state: RunState, fitness: Fitness, problem: Problem, config: OptimizerConfig,
                executor: Executor, workers: int) -> float:
    """One generation: ask, evaluate the new genomes, tell; returns evaluations per second."""
    genomes = ga.ask(state.cache)
    todo = list(dict.fromkeys(g for g in genomes if g not in state.cache))
    t0 = time.perf_counter()
    for g, ev in zip(todo, _evaluate(fitness, problem, config, todo, executor, workers)):
        state.cache[g] = ev
        state.evaluations += 1
        state.solves += ev.solves
        state.failed_solves += ev.failed_solves
    rate = len(todo) / max(time.perf_counter() - t0, 1e-9)
    ga.tell(genomes, [state.cache[g].z_mm2 for g in genomes])
    state.history.append(_objective_E(problem, ga.best[1]))
    return rate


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
        wall_s=state.elapsed_s, history=tuple(state.history), history_s=tuple(state.history_s), stop_reason=stop,
        seed=seed, problem=problem, config=config,
    )


def _pose_result(problem: Problem, spec: str, design, winding_mm: float, w_value: float) -> PoseResult:
    from cr_design.metrics import target_error
    from cr_design.models import simulate
    from cr_design.targets import make_target

    shape = simulate(design, direction=problem.direction, **problem.model_options)
    err = target_error(shape, make_target(spec, problem.length_mm), problem.points)
    if err is None:
        return PoseResult(spec, winding_mm, w_value, math.inf, math.inf, False, shape.message, shape)
    return PoseResult(spec, winding_mm, w_value, err.z_mm2, err.E_percent, True, shape=shape)
