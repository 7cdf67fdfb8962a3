"""How the optimizer runs: population, stop rule, variant, workers (not what it optimizes)."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields
from numbers import Real

from cr_design.errors import InputError
from cr_design.validate import choice, integer, non_negative

VARIANTS = ("auto", "w-sweep", "w-gene")
#: Largest population, generations and population x generations (evaluations) of a run; the
#: paper's runs take 24 x 100.
MAX_POPULATION = 10_000
MAX_GENERATIONS = 100_000
MAX_EVALUATIONS = 1_000_000


@dataclass(frozen=True)
class OptimizerConfig:
    """Settings of the genetic algorithm and of the fitness evaluation.

    The run stops at the first of: the paper's rule (best z <= ``stop_z_mm2`` after at least
    ``min_generations`` generations), ``generations`` generations, or ``budget_s`` seconds.
    """

    population: int = 24
    """Individuals per generation."""
    generations: int = 100
    """Generation budget (the run never goes past it)."""
    budget_s: float | None = None
    """Wall-time budget, s (checked after each generation); None: no time limit."""
    variant: str = "auto"
    """``"w-gene"``: w is a gene; one equilibrium solve per individual and pose. ``"w-sweep"``:
    the GA searches d (and j) only; for each candidate the winding(s) come from a warm-started
    sweep of the reduced model over the w grid, refined to the best grid value (on the batched
    solver: the whole w grid, so the candidate's grid-best winding). ``"auto"`` (default): w-sweep
    where the batched solver applies (frictionless, thin discs, no gravity) or for several targets,
    else w-gene (one single-design solve per candidate is then the cheaper). With the batched solver a candidate's whole w grid costs little more than one cold solve, and
    the GA then searches d (and j) only: on penetration (ii), b = 0.606, with a 60 s budget, seeds
    0 and 1 reach the grid optimum (E 0.833 %), the w-gene variant ends at 1.21 %."""
    workers: int | None = None
    """Processes for the default local pool; None: all CPUs; 1: evaluate in this process."""
    stop_z_mm2: float = 1.0
    """The paper's stop threshold on z, mm^2."""
    min_generations: int = 100
    """The paper's minimum number of generations before the z threshold may stop the run."""
    elite: int = 2
    """Best individuals copied unchanged into the next generation."""
    local_search: int = 6
    """Children per generation that are unevaluated one-step neighbours of the best genome (0: a
    plain GA); at most a quarter of the population."""
    tournament: int = 3
    """Tournament size of the parent selection."""
    crossover_rate: float = 0.9
    """Probability that a child is a crossover of two parents (else a copy of one)."""
    mutation_rate: float = 0.9
    """Probability that a child is mutated."""
    sweep_stride: int = 8
    """w-sweep: the coarse sweep visits every ``sweep_stride``-th grid value; the best one is then
    refined on the full grid by halving steps of warm-started solves (1 = sweep the full grid)."""
    penalty_z_mm2: float | None = None
    """z given to a pose whose solve failed, mm^2. None (default): 4 M L^2, which no converged
    shape reaches (every point of the rod and of the target lies within s_m < L of the origin, so
    z < 4 M L^2); a value below that bound is raised to it (:func:`failed_solve_penalty_z`)."""
    polish_starts: int = 24
    """After the GA, a steepest descent over one-step moves of d (and of a free crossing), every
    candidate at its grid-best winding, from each of the run's this many best distinct designs
    (the descents share their evaluations), then kicks (``polish_patience``); 0: no polish. The
    polish evaluates at most twice as many designs as the GA did, within ``budget_s``. On the
    batched solver only (:mod:`cr_design.optimize.polish`). On penetration (ii), b = 0.606, the
    GA's best alone descends to the grid optimum for 2 of 5 seeds, the best 24 for 5 of 5."""
    polish_patience: int = 40
    """After the descents, kicks (an iterated local search: segments swapped and random steps, then
    a descent; kept where better) until this many in a row find nothing better; 0: descents only.
    On the plain circle (seed 0) the descents end 17 % above the grid optimum, the 37th kick
    reaches it."""

    def __post_init__(self) -> None:
        for name, low in (("population", 2), ("generations", 1), ("min_generations", 0), ("elite", 0),
                          ("local_search", 0), ("tournament", 1), ("sweep_stride", 1), ("polish_starts", 0),
                          ("polish_patience", 0)):
            integer(name, getattr(self, name), low)
        for name, high in (("population", MAX_POPULATION), ("generations", MAX_GENERATIONS)):
            if getattr(self, name) > high:
                raise InputError(f"{name}: at most {high}, got {getattr(self, name)}")
        if self.population * self.generations > MAX_EVALUATIONS:
            raise InputError(f"population x generations: at most {MAX_EVALUATIONS} evaluations, got"
                             f" {self.population} x {self.generations} = {self.population * self.generations}")
        if self.elite >= self.population:
            raise InputError(f"elite: must be < population = {self.population}, got {self.elite}")

        if self.budget_s is not None:
            b = self.budget_s
            if isinstance(b, bool) or not isinstance(b, Real) or not math.isfinite(b) or b <= 0:
                raise InputError(f"budget_s (--budget-s): must be a finite number > 0, got {b!r}")
        choice("variant", self.variant, VARIANTS)
        if self.workers is not None:
            integer("workers", self.workers, 1)
        for name in ("crossover_rate", "mutation_rate"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, Real) or not 0.0 <= v <= 1.0:
                raise InputError(f"{name}: expected a number in [0, 1], got {v!r}")
        for name in ("stop_z_mm2", "penalty_z_mm2"):
            if getattr(self, name) is None and name == "penalty_z_mm2":
                continue
            non_negative(name, getattr(self, name))

    def resolved(self, n_targets: int, batched: bool = True) -> OptimizerConfig:
        """This config with ``variant="auto"`` replaced by the concrete variant: w-sweep for several
        targets or where the batched solver evaluates the candidates (``batched``), else w-gene."""
        from dataclasses import replace

        if self.variant != "auto":
            return self
        return replace(self, variant="w-sweep" if batched or n_targets > 1 else "w-gene")

    def to_dict(self) -> dict:
        """JSON form (checkpoints and reports)."""
        return asdict(self)

    @classmethod
    def from_dict(cls, obj: dict) -> OptimizerConfig:
        """Inverse of :meth:`to_dict`; unknown keys are an error."""
        names = {f.name for f in fields(cls)}
        if not isinstance(obj, dict) or set(obj) - names:
            raise InputError(f"config: unknown fields {sorted(set(obj) - names) if isinstance(obj, dict) else obj!r}")
        return cls(**obj)
