"""The data of a run: its bookkeeping (`RunState`), where a resumed run goes on from
(`Resume`) and what a callback sees after each generation ([`Generation`][cr_design.optimize.Generation])."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from cr_design.errors import InputError
from cr_design.optimize.config import OptimizerConfig
from cr_design.optimize.fitness import Evaluation
from cr_design.optimize.ga import GeneticAlgorithm, Genome
from cr_design.optimize.problem import Problem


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
    unfinished: dict[Genome, Evaluation] = field(default_factory=dict)
    """Fitness of the genomes of a generation that the wall-time budget cut short: counted above,
    candidates for the result, but kept out of ``cache`` and of checkpoints, so that a resumed run
    asks exactly what an uncut run asks (it evaluates them again)."""

    def to_dict(self, cache: bool = True) -> dict:
        """JSON form (checkpoints); ``cache=False`` leaves the fitness cache out (a checkpoint writer
        encodes it entry by entry, `cache_entry`, and adds it as the last key)."""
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
        """Inverse of `to_dict`."""
        cache = {tuple(int(v) for v in g): Evaluation(float(z), tuple(float(v) for v in pz), tuple(int(v) for v in wi),
                                                      int(s), int(f))
                 for g, z, pz, wi, s, f in obj["cache"]}
        return cls(cache, [float(v) for v in obj["history"]], [float(v) for v in obj["history_s"]],
                   int(obj["evaluations"]), int(obj["solves"]), int(obj["failed_solves"]), float(obj["elapsed_s"]))


def cache_entry(genome: Genome, ev: Evaluation) -> list:
    """One entry of `RunState.cache` in JSON form (read back by `RunState.from_dict`)."""
    return [list(genome), ev.z_mm2, list(ev.pose_z_mm2), list(ev.w_index), ev.solves, ev.failed_solves]


@dataclass(frozen=True)
class Resume:
    """Where a run goes on from: the GA's state and the bookkeeping of its completed generations."""

    ga_state: dict
    """[`GeneticAlgorithm.state_dict`][cr_design.optimize.ga.GeneticAlgorithm.state_dict] of the last completed generation."""
    state: RunState
    """The run's bookkeeping then."""


@dataclass(frozen=True, eq=False)
class Generation:
    """What a callback sees: the run before its first generation (``started``) or after one.

    ``algorithm`` and ``state`` are the live objects of the run, to be read, not changed.
    """

    problem: Problem
    config: OptimizerConfig
    """The resolved config (``fitness.variant`` concrete)."""
    seed: int
    algorithm: GeneticAlgorithm
    state: RunState
    started: bool
    """True for the call before the first generation of this call of [`minimize`][cr_design.optimize.optimizer.minimize]."""
    resumed: bool
    """The run goes on from a `Resume`."""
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
    """An observer of a run (pymoo's ``Callback``), called with each [`Generation`][cr_design.optimize.Generation]."""

    def __call__(self, generation: Generation) -> None: ...


def check_seed(seed: object) -> int:
    """The seed as an int; InputError unless it is an integer >= 0."""
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise InputError(f"seed: expected an integer >= 0, got {seed!r}")
    return int(seed)


def objective_E_percent(problem: Problem, z_mm2: float) -> float:
    """E (percent) of an objective value: RMS over all poses' points (max: of the worst pose)."""
    from cr_design.metrics import error_percent_from_z

    t = 1 if problem.objective == "max" else len(problem.targets)
    return error_percent_from_z(z_mm2, t * problem.points, problem.length_mm)
