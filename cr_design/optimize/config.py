"""How the optimizer runs, one small frozen settings object per stage of the pipeline.

* [`GAConfig`][cr_design.optimize.config.GAConfig]: the genetic algorithm (population, elitism, operators).
* [`Termination`][cr_design.optimize.config.Termination]: when the GA stops (the paper's z rule and the budgets).
* [`FitnessConfig`][cr_design.optimize.config.FitnessConfig]: how a genome is evaluated (variant, sweep stride, failure penalty).
* [`PolishConfig`][cr_design.optimize.config.PolishConfig]: the local search after the GA.
* [`OptimizerConfig`][cr_design.optimize.config.OptimizerConfig]: the four, plus the processes the evaluations run on.

``OptimizerConfig.from_settings(population=8, generations=3, polish_starts=0)`` builds one from
the flat names that the CLI's options and the JSON of older tools use (`SETTINGS`).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, fields, replace
from numbers import Real

from cr_design.errors import InputError
from cr_design.validate import choice, integer, non_negative

VARIANTS = ("auto", "w-sweep", "w-gene")
#: Largest population, generations and population x generations (evaluations) of a run; the
#: paper's runs take 24 x 100.
MAX_POPULATION = 10_000
MAX_GENERATIONS = 100_000
MAX_EVALUATIONS = 1_000_000


def _rate(name: str, v: object) -> None:
    if isinstance(v, bool) or not isinstance(v, Real) or not 0.0 <= v <= 1.0:
        raise InputError(f"{name}: expected a number in [0, 1], got {v!r}")


@dataclass(frozen=True)
class GAConfig:
    """The genetic algorithm ([`cr_design.optimize.ga.GeneticAlgorithm`][cr_design.optimize.ga.GeneticAlgorithm])."""

    population: int = 24
    """Individuals per generation."""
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

    def __post_init__(self) -> None:
        for name, low in (("population", 2), ("elite", 0), ("local_search", 0), ("tournament", 1)):
            integer(name, getattr(self, name), low)
        if self.population > MAX_POPULATION:
            raise InputError(f"population: at most {MAX_POPULATION}, got {self.population}")
        if self.elite >= self.population:
            raise InputError(f"elite: must be < population = {self.population}, got {self.elite}")
        _rate("crossover_rate", self.crossover_rate)
        _rate("mutation_rate", self.mutation_rate)


@dataclass(frozen=True)
class Termination:
    """When the GA stops: at the first of the paper's rule (best z <= ``stop_z_mm2`` after at least
    ``min_generations`` generations), ``generations`` generations, ``evaluations`` distinct
    evaluations (checked after a generation) or ``budget_s`` seconds (checked within one)."""

    generations: int = 100
    """Generation budget (the run never goes past it)."""
    min_generations: int = 100
    """The paper's minimum number of generations before the z threshold may stop the run."""
    stop_z_mm2: float = 1.0
    """The paper's stop threshold on z, mm^2."""
    evaluations: int | None = None
    """Budget of distinct genomes evaluated (checked after each generation); None: no limit."""
    budget_s: float | None = None
    """Wall-time budget, s (checked within each generation; the polish ends with it too); None: no
    time limit."""

    def __post_init__(self) -> None:
        integer("generations", self.generations, 1)
        integer("min_generations", self.min_generations, 0)
        if self.generations > MAX_GENERATIONS:
            raise InputError(f"generations: at most {MAX_GENERATIONS}, got {self.generations}")
        non_negative("stop_z_mm2", self.stop_z_mm2)
        if self.evaluations is not None:
            integer("evaluations", self.evaluations, 1)
        if self.budget_s is not None:
            b = self.budget_s
            if isinstance(b, bool) or not isinstance(b, Real) or not math.isfinite(b) or b <= 0:
                raise InputError(f"budget_s (--budget-s): must be a finite number > 0, got {b!r}")

    def reason(self, generation: int, best_z_mm2: float, evaluations: int, elapsed_s: float) -> str | None:
        """Why the run stops after ``generation`` completed generations, or None to go on:
        ``"z-threshold"``, ``"generations"``, ``"evaluations"`` or ``"budget"``."""
        if generation >= self.min_generations and best_z_mm2 <= self.stop_z_mm2:
            return "z-threshold"
        if generation >= self.generations:
            return "generations"
        if self.evaluations is not None and evaluations >= self.evaluations:
            return "evaluations"
        if self.budget_s is not None and elapsed_s >= self.budget_s:
            return "budget"
        return None


@dataclass(frozen=True)
class FitnessConfig:
    """How a genome is evaluated (what a fitness and its per-process evaluators depend on)."""

    variant: str = "auto"
    """``"w-gene"``: w is a gene; one equilibrium solve per individual and pose. ``"w-sweep"``:
    the GA searches d (and j) only; for each candidate the winding(s) come from a warm-started
    sweep of the reduced model over the w grid, refined to the best grid value (on the batched
    solver: the whole w grid, so the candidate's grid-best winding). ``"auto"`` (default): w-sweep
    where the fitness is batched (the reduced model's, where the batched solver covers the
    problem: frictionless, thin discs, no gravity) or for several targets, else w-gene (one
    single-design solve per candidate is then the cheaper). On penetration (ii), b = 0.606, with
    a 60 s budget, seeds 0 and 1 reach the grid optimum (E 0.833 %) with w-sweep on the batched
    solver; the w-gene variant ends at 1.21 %."""
    sweep_stride: int = 8
    """w-sweep on the single-design path: the coarse sweep visits every ``sweep_stride``-th grid
    value; the best one is then refined on the full grid by halving steps of warm-started solves
    (1 = sweep the full grid)."""
    penalty_z_mm2: float | None = None
    """z given to a pose whose solve failed, mm^2. None (default): 4 M L^2, which no converged
    shape reaches (every point of the rod and of the target lies within s_m < L of the origin, so
    z < 4 M L^2); a value below that bound is raised to it
    (`cr_design.optimize.fitness.failed_solve_penalty_z`)."""

    w_top: int | None = None
    """w-sweep on the batched solver: march each candidate up to this w-grid index only (its best
    winding up to there); None (default): the whole w grid. The polish sets it (its candidates'
    best windings lie near those of its starts), never the GA."""

    def __post_init__(self) -> None:
        choice("variant", self.variant, VARIANTS)
        integer("sweep_stride", self.sweep_stride, 1)
        if self.w_top is not None:
            integer("w_top", self.w_top, 0)
        if self.penalty_z_mm2 is not None:
            non_negative("penalty_z_mm2", self.penalty_z_mm2)

    def resolved(self, n_targets: int, batched: bool) -> FitnessConfig:
        """This config with ``variant="auto"`` made concrete: w-sweep for several targets or where
        the fitness is ``batched``, else w-gene."""
        if self.variant != "auto":
            return self
        return replace(self, variant="w-sweep" if batched or n_targets > 1 else "w-gene")


@dataclass(frozen=True)
class PolishConfig:
    """The local search after the GA (`cr_design.optimize.polish`), run for any fitness whose
    w-sweep evaluates a candidate at its grid-best winding (the reduced model's on the batched
    solver). It costs at most twice as many equilibrium solves as the GA did, within the wall-time budget."""

    starts: int = 24
    """A steepest descent over one-step moves of d (and of a free crossing), every candidate at its
    grid-best winding, from each of the run's this many best distinct designs (the descents share
    their evaluations), then kicks (``patience``); 0: no polish. On penetration (ii), b = 0.606,
    the GA's best alone descends to the grid optimum for 2 of 5 seeds, the best 24 for 5 of 5."""
    patience: int = 24
    """After the descents, kicks (an iterated local search: a block of segments reversed, or
    segments swapped and random steps, then a descent; kept where better) until this many in a row
    find nothing better; 0: descents only. On the plain circle (seed 0) the descents end 17 % above
    the grid optimum, the 16th kick reaches it; with rigid 3 mm discs at mu 0.2 the 8th kick reaches
    the certified optimum (40 before the block reversals: the 37th kick reached the plain circle's)."""

    solve_factor: int = 2
    """The polish's cap: at most this many times as many equilibrium solves as the GA did (its
    candidates count ``w_top`` + 1 solves each). A short GA (quick mode's 16 x 12) leaves the
    polish too few solves at 2 to reach the grid optima; quick mode raises it."""

    def __post_init__(self) -> None:
        integer("polish_starts", self.starts, 0)
        integer("polish_patience", self.patience, 0)
        integer("polish_solve_factor", self.solve_factor, 1)


@dataclass(frozen=True)
class OptimizerConfig:
    """The settings of every stage of a run, and where its evaluations run."""

    ga: GAConfig = field(default_factory=GAConfig)
    """The genetic algorithm."""
    termination: Termination = field(default_factory=Termination)
    """When the GA stops."""
    fitness: FitnessConfig = field(default_factory=FitnessConfig)
    """How a genome is evaluated."""
    polish: PolishConfig = field(default_factory=PolishConfig)
    """The local search after the GA."""
    workers: int | None = None
    """Processes for the default local pool; None: all CPUs for the single-design fitness, this
    process for a batched one (`cr_design.optimize.parallel.default_workers`); 1: evaluate in
    this process."""

    def __post_init__(self) -> None:
        for name, kind in (("ga", GAConfig), ("termination", Termination), ("fitness", FitnessConfig),
                           ("polish", PolishConfig)):
            if not isinstance(getattr(self, name), kind):
                raise InputError(f"{name}: expected a {kind.__name__}, got {getattr(self, name)!r}")
        if self.workers is not None:
            integer("workers", self.workers, 1)
        p, g = self.ga.population, self.termination.generations
        if p * g > MAX_EVALUATIONS:
            raise InputError(f"population x generations: at most {MAX_EVALUATIONS} evaluations, got"
                             f" {p} x {g} = {p * g}")

    @classmethod
    def from_settings(cls, **settings: object) -> OptimizerConfig:
        """The default config with the flat settings of `SETTINGS` changed (``population=8``,
        ``polish_starts=0``, ...); an unknown name is an InputError."""
        return cls().with_settings(**settings)

    def with_settings(self, **settings: object) -> OptimizerConfig:
        """This config with the flat settings of `SETTINGS` changed."""
        unknown = sorted(set(settings) - set(SETTINGS))
        if unknown:
            raise InputError(f"config: unknown settings {unknown}; expected some of {', '.join(sorted(SETTINGS))}")
        parts: dict[str, dict[str, object]] = {}
        top: dict[str, object] = {}
        for name, value in settings.items():
            part, attr = SETTINGS[name]
            if part is None:
                top[attr] = value
            else:
                parts.setdefault(part, {})[attr] = value
        return replace(self, **{part: replace(getattr(self, part), **kw) for part, kw in parts.items()}, **top)

    def resolved(self, n_targets: int, batched: bool) -> OptimizerConfig:
        """This config with ``fitness.variant="auto"`` made concrete ([`FitnessConfig.resolved`][cr_design.optimize.config.FitnessConfig.resolved])."""
        return replace(self, fitness=self.fitness.resolved(n_targets, batched))

    def to_dict(self) -> dict:
        """JSON form (checkpoints and reports): one object per stage, and ``workers``."""
        return asdict(self)

    @classmethod
    def from_dict(cls, obj: dict) -> OptimizerConfig:
        """Inverse of [`to_dict`][cr_design.optimize.config.OptimizerConfig.to_dict]; unknown keys are an error."""
        kinds = {"ga": GAConfig, "termination": Termination, "fitness": FitnessConfig, "polish": PolishConfig}
        if not isinstance(obj, dict) or set(obj) - {*kinds, "workers"}:
            raise InputError(f"config: unknown fields {sorted(set(obj) - {*kinds, 'workers'}) if isinstance(obj, dict) else obj!r}")
        parts = {}
        for name, kind in kinds.items():
            sub = obj.get(name, {})
            names = {f.name for f in fields(kind)}
            if not isinstance(sub, dict) or set(sub) - names:
                raise InputError(f"config.{name}: unknown fields {sorted(set(sub) - names) if isinstance(sub, dict) else sub!r}")
            parts[name] = kind(**sub)
        return cls(**parts, workers=obj.get("workers"))


#: The flat settings of [`OptimizerConfig.from_settings`][cr_design.optimize.config.OptimizerConfig.from_settings] (the CLI's option names): name ->
#: (stage, field); stage None: a field of [`OptimizerConfig`][cr_design.optimize.config.OptimizerConfig] itself.
SETTINGS: dict[str, tuple[str | None, str]] = {
    **{f.name: ("ga", f.name) for f in fields(GAConfig)},
    **{f.name: ("termination", f.name) for f in fields(Termination)},
    **{f.name: ("fitness", f.name) for f in fields(FitnessConfig)},
    "polish_starts": ("polish", "starts"),
    "polish_patience": ("polish", "patience"),
    "polish_solve_factor": ("polish", "solve_factor"),
    "workers": (None, "workers"),
}
