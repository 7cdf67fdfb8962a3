"""Fitness of a genome: z (Eq. 5) of the reduced-model equilibrium against the target(s).

What a fitness is ([`Fitness`][cr_design.optimize.Fitness]: a callable over a list of genomes that declares its
[`Capabilities`][cr_design.optimize.Capabilities]) and the reduced model's single-design evaluator (`Evaluator`).

Two variants (``FitnessConfig.variant``):

* ``"w-gene"``: the genome carries one w-grid index per pose; one IPOPT equilibrium solve per
  pose, from the model's default initial guess.
* ``"w-sweep"``: the genome carries d (and j) only. A warm-started sweep of the reduced model
  over every ``sweep_stride``-th w-grid value (in blocks, stopped once every target's z rises
  past its minimum) gives z_t(w) for every target at once; each
  target's best coarse value is refined on the full grid by warm-started solves (a discrete
  descent), the windings are chosen (argmin per target, or a dynamic programme for a monotone
  gait), and the chosen windings are solved once more from the default initial guess, so that
  the fitness is exactly what ``cr-design simulate`` gives for the saved design. The sweep and
  the refinement use Newton only (no IPOPT fallback), so a winding the rod cannot reach costs
  milliseconds; those failures are counted with the others.

A solve that does not converge is counted and given the penalty `failed_solve_penalty_z`
(4 M L^2, worse than any converged shape); it never raises.
Evaluators are cached per process (`evaluate_each`), so each pool or Dask worker builds
its model (and its CasADi solvers) once.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

from cr_design.optimize.config import FitnessConfig
from cr_design.optimize.ga import GeneLayout, Genome
from cr_design.optimize.problem import MultiTargetProblem, Problem


@dataclass(frozen=True)
class Evaluation:
    """The fitness of one genome and what it took."""

    z_mm2: float
    """The objective: sum (or max) over the poses of z, mm^2; a penalty if a pose failed."""
    pose_z_mm2: tuple[float, ...]
    """z per pose, mm^2."""
    w_index: tuple[int, ...]
    """Chosen w-grid index per pose."""
    solves: int
    """Equilibrium solves done."""
    failed_solves: int
    """Of those, the ones that did not converge."""


@dataclass(frozen=True)
class Capabilities:
    """What a fitness can do for a problem; the pipeline's stages ask this, never which function
    the fitness is."""

    batched: bool = False
    """It evaluates a whole list of genomes at once on the batched solver, so a candidate's whole
    w grid costs little more than one cold solve: ``variant="auto"`` then searches d (and j) only
    (w-sweep), and a local process pool loads the batched solver's kernel."""
    grid_best_winding: bool = False
    """Its w-sweep evaluates each candidate at its grid-best winding (the whole w grid): what the
    polish (`cr_design.optimize.polish`) needs to compare neighbouring segmentations."""
    rescores: bool = False
    """It re-scores the run's result: its ``rescore(result) -> result`` is the pipeline's last
    stage (the robust fitness's winner on a fresh sample, `cr_design.optimize.robust_fitness`)."""


class Fitness(Protocol):
    """The fitness of genomes (pymoo's ``Problem._evaluate``), sent to executors: it must be
    picklable for process pools."""

    def capabilities(self, problem: Problem) -> Capabilities:
        """What it can do for ``problem``."""
        ...

    def __call__(self, problem: Problem, config: FitnessConfig, genomes: list[Genome]) -> list[Evaluation]:
        """One `Evaluation` per genome, in order."""
        ...


@dataclass(frozen=True)
class FunctionFitness:
    """A plain function ``f(problem, config, genomes) -> list[Evaluation]`` as a [`Fitness`][cr_design.optimize.Fitness]
    with the capabilities given (none by default); picklable when the function is module-level."""

    function: Callable[[Problem, FitnessConfig, list[Genome]], list[Evaluation]]
    """The fitness function."""
    declared: Capabilities = field(default_factory=Capabilities)
    """Its capabilities, for every problem."""

    def capabilities(self, problem: Problem) -> Capabilities:
        return self.declared

    def __call__(self, problem: Problem, config: FitnessConfig, genomes: list[Genome]) -> list[Evaluation]:
        return self.function(problem, config, genomes)


def failed_solve_penalty_z(length_mm: float, points: int, configured: float | None = None) -> float:
    """z of a pose whose solve failed, mm^2: at least 4 M L^2.

    Every representative point of a converged shape and of the target lies within s_m < L of the
    origin (the clamp), so each point's squared distance is below (2 L)^2 and z < 4 M L^2: the
    penalty is worse than any converged shape for every L and M.
    """
    bound = 4.0 * points * length_mm**2
    return bound if configured is None else max(float(configured), bound)


def layout_for(problem: Problem, variant: str) -> GeneLayout:
    """The genome layout of ``problem`` for a variant."""
    if problem.motors > 1:  # several motors: w genes in every variant, and route genes
        from cr_design.optimize.motors import motor_layout

        return motor_layout(problem, len(problem.targets))
    n_w = len(problem.targets) if variant == "w-gene" else 0
    return GeneLayout(
        n_d=problem.n_segments,
        k_max=problem.d_grid.size - 1,
        k_sum=problem.d_index_sum,
        n_j=problem.n_free_crossings,
        j_optional=problem.optional_crossings,
        n_w=n_w,
        w_max=problem.w_grid.size - 1,
        monotone=problem.monotone,
    )


def combine(problem: Problem, pose_z: NDArray[np.float64] | list[float]) -> float:
    """The objective from the poses' z: their sum or their maximum."""
    z = np.asarray(pose_z, dtype=float)
    return float(z.max() if problem.objective == "max" else z.sum())


def choose_windings(table: NDArray[np.float64], monotone: bool, objective: str) -> NDArray[np.int64]:
    """Pick one column per row of ``table`` (rows: poses, columns: candidate windings).

    Args:
        table: z per pose and candidate winding, shape (T, C); columns sorted by winding;
            ``inf`` where unknown.
        monotone: require non-decreasing column indices from row to row.
        objective: ``"sum"`` or ``"max"`` of the chosen values.
    Returns:
        Column index per row, shape (T,).
    """
    t_count, c_count = table.shape
    if not monotone:
        return np.argmin(table, axis=1)
    op = np.maximum if objective == "max" else np.add
    cost = table[0].copy()
    back = np.zeros((t_count, c_count), dtype=np.int64)
    for t in range(1, t_count):
        # best over columns <= c of the previous row: a running minimum with its argument
        run_idx = np.zeros(c_count, dtype=np.int64)
        best = np.inf
        arg = 0
        run_val = np.empty(c_count)
        for c in range(c_count):
            if cost[c] < best:
                best, arg = cost[c], c
            run_val[c], run_idx[c] = best, arg
        back[t] = run_idx
        cost = op(run_val, table[t])
    cols = np.zeros(t_count, dtype=np.int64)
    cols[-1] = int(np.argmin(cost))
    for t in range(t_count - 1, 0, -1):
        cols[t - 1] = back[t, cols[t]]
    return cols


def solver_and_targets(problem: Problem, config: FitnessConfig, model: Any = None
                       ) -> tuple[Any, Any, NDArray[np.float64], NDArray[np.float64], float]:
    """What an evaluator of ``problem`` solves and scores with: the model (default the reduced model
    with cold starts and no reach check), its scout, the targets' sample arc lengths (M,), mm, and
    points (P, M, 2), mm, and the failed-solve penalty z, mm^2.

    The scout only ranks windings (the sweep and its refinement): Newton from warm starts and no
    IPOPT fallback, so that a failing step (a winding beyond what the rod can take) costs
    milliseconds rather than a full IPOPT run; the chosen windings are then solved by the model.
    """
    from cr_design.models import ReducedConfig, ReducedModel
    from cr_design.targets import make_target

    if model is None:
        model = ReducedModel(ReducedConfig(warm_start=False, reach_check=False, **problem.model_options))
    base_cfg = getattr(model, "config", None)
    scout = ReducedModel(replace(base_cfg, solver="newton")) if isinstance(base_cfg, ReducedConfig) else model
    L, M = problem.length_mm, problem.points
    s_m = make_target(problem.targets[0], L).representative_points(M)[0]
    target_xy = np.stack([make_target(t, L).representative_points(M)[1] for t in problem.targets])
    return model, scout, s_m, target_xy, failed_solve_penalty_z(L, M, config.penalty_z_mm2)


def per_process(cache: dict, key: tuple, make: Callable[[], Any], most: int = 8) -> Any:
    """``cache[key]``, made by ``make()`` on first use; the cache is emptied past ``most`` entries
    (a process serves few problems; this bounds a long-lived worker's memory)."""
    value = cache.get(key)
    if value is None:
        if len(cache) > most:
            cache.clear()
        value = cache[key] = make()
    return value


class Evaluator:
    """Fitness of genomes of one problem with the reduced model.

    Args:
        problem: the design problem.
        config: the fitness settings (variant, sweep stride, penalty).
        model: a model with ``solve(design, initial=None)`` and ``sweep(design, windings_mm)``;
            default: ``ReducedModel(ReducedConfig(warm_start=False, reach_check=False, **problem.model_options))``:
            every solve without an explicit
            ``initial`` is a cold solve, exactly as ``cr-design simulate`` does in a fresh process.
    """

    def __init__(self, problem: Problem, config: FitnessConfig, model: Any = None):
        self.problem = problem
        self.config = config
        self.layout = layout_for(problem, config.variant)
        self.model, self.scout, self.s_m, self.target_xy, self.penalty_z_mm2 = solver_and_targets(problem, config, model)
        self._solves = 0
        self._failed = 0

    # -- one solve ------------------------------------------------------------------------------
    def _pose_z(self, shape) -> NDArray[np.float64]:
        """z per target for one shape, shape (T,); penalty if it did not converge."""
        if not shape.converged:
            return np.full(len(self.target_xy), self.penalty_z_mm2)
        p = np.asarray(shape.point_at(self.s_m), dtype=float)
        z = np.sum((p[None, :, :] - self.target_xy) ** 2, axis=(1, 2))
        return np.where(np.isfinite(z), z, self.penalty_z_mm2)

    def _count(self, shapes) -> None:
        for sh in shapes:
            self._solves += 1
            self._failed += 0 if sh.converged else 1

    def _solve(self, base, w_index: int, initial=None, scout: bool = False):
        p = self.problem
        design = base.with_winding(p.winding_mm(base, p.w_grid.value(w_index)))
        model = self.scout if scout else self.model
        if p.friction_coefficient > 0.0:  # friction: the single-design path, on the problem's slip branch
            shape = model.solve(design, initial=initial, direction=p.direction)
        else:
            shape = model.solve(design, initial=initial)
        self._count([shape])
        return shape

    # -- genomes -------------------------------------------------------------------------------
    def __call__(self, genome: Genome) -> Evaluation:
        """Evaluate one genome; a solve that fails is penalized and counted, never raised.

        (Models return a non-converged Shape on failure; an exception from a model is a bug and
        is not hidden.)
        """
        return self._evaluate(genome)

    def _evaluate(self, genome: Genome) -> Evaluation:
        self._solves = self._failed = 0
        d, j, w = self.layout.split(np.asarray(genome, dtype=np.int64))
        base = self.problem.base_design(d, j)
        if self.config.variant == "w-gene":
            w_index = [int(v) for v in w]
        else:
            w_index = self._sweep_windings(base)
        pose_z = []
        for t, wi in enumerate(w_index):
            pose_z.append(float(self._pose_z(self._solve(base, wi))[t]))
        return Evaluation(combine(self.problem, pose_z), tuple(pose_z), tuple(w_index), self._solves, self._failed)

    def _sweep_windings(self, base) -> list[int]:
        """The w-sweep: coarse warm-started sweep, per-target discrete refinement, choice."""
        p, cfg = self.problem, self.config
        size = p.w_grid.size
        coarse = list(range(0, size, cfg.sweep_stride))
        if coarse[-1] != size - 1:
            coarse.append(size - 1)
        known: dict[int, tuple[NDArray[np.float64], Any]] = {}
        block = 6  # coarse points per sweep call; the sweep stops early once every z is past its minimum
        for b in range(0, len(coarse), block):
            idx = coarse[b:b + block]
            windings = [p.winding_mm(base, p.w_grid.value(i)) for i in idx]
            shapes = self._sweep(base, windings)
            self._count(shapes)
            for i, sh in zip(idx, shapes):
                known[i] = (self._pose_z(sh), sh if sh.converged else None)
            if self._past_minimum(known):
                break
        t_count = len(p.targets)
        for t in range(t_count):
            start = min(known, key=lambda i: known[i][0][t])
            self._descend(base, t, start, known)
        cols = sorted(known)
        table = np.stack([known[i][0] for i in cols], axis=1)  # (T, C)
        pick = choose_windings(table, p.monotone, p.objective)
        return [cols[c] for c in pick]

    def _sweep(self, base, windings: list[float]) -> list:
        """The scout's sweep over ``windings`` (ascending). With friction every point is on the
        problem's slip branch: ascending for ``wind``, descending (then reordered) for ``release``."""
        p = self.problem
        if p.friction_coefficient == 0.0:
            return list(self.scout.sweep(base.with_winding(windings[0]), windings))
        order = windings if p.direction == "wind" else windings[::-1]
        shapes = list(self.scout.sweep(base.with_winding(order[0]), order, direction=p.direction))
        return shapes if p.direction == "wind" else shapes[::-1]

    @staticmethod
    def _past_minimum(known: dict) -> bool:
        """True when, for every target, z rose over the last two coarse points (or they failed) and
        the last one is at least twice the best so far: larger windings only bend the rod further
        away from the target shape."""
        cols = sorted(known)
        if len(cols) < 3:
            return False
        z = np.stack([known[i][0] for i in cols], axis=1)  # (T, C)
        rising = (z[:, -1] >= z[:, -2]) & (z[:, -2] >= z[:, -3])
        return bool(np.all(rising & (z[:, -1] >= 2.0 * z.min(axis=1))))

    def _descend(self, base, t: int, start: int, known: dict) -> None:
        """Refine z_t around the best coarse index by halving steps (stride/2, stride/4, .., 1).

        Each new solve is warm-started from the nearest solved index.
        """
        size = self.problem.w_grid.size
        c, h = start, max(1, self.config.sweep_stride // 2)
        while True:
            for nxt in (c - h, c + h):
                if 0 <= nxt < size and nxt not in known:
                    near = min((i for i in known if known[i][1] is not None), key=lambda i: abs(i - nxt), default=None)
                    sh = self._solve(base, nxt, initial=None if near is None else known[near][1], scout=True)
                    known[nxt] = (self._pose_z(sh), sh if sh.converged else None)
            c = min((i for i in (c - h, c, c + h) if i in known), key=lambda i: known[i][0][t])
            if h == 1:
                break
            h //= 2


# -- per-process cache and the executor task ----------------------------------------------------
_EVALUATORS: dict[tuple, Evaluator] = {}


def evaluator_for(problem: Problem, config: FitnessConfig) -> Evaluator:
    """The cached evaluator of this process for (problem, config), both frozen and hashable."""
    return per_process(_EVALUATORS, (problem, config), lambda: Evaluator(problem, config))


def evaluate_each(problem: Problem, config: FitnessConfig, genomes: list[Genome]) -> list[Evaluation]:
    """Evaluate genomes one by one with this process's cached single-design evaluator (the fallback of
    `cr_design.optimize.batch_fitness.ReducedModelFitness`)."""
    ev = evaluator_for(problem, config)
    return [ev(tuple(g)) for g in genomes]
