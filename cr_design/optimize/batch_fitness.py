"""The reduced model's fitness (`ReducedModelFitness`, the optimizer's default): a whole batch
of genomes at once on the batched solver where it covers the problem, else one by one.

`evaluate_genomes` gives exactly the fitness of `cr_design.optimize.fitness.Evaluator`
(z of the reduced model's equilibrium, Eq. 5) for every genome of a generation in one call of
[`cr_design.models.batch.solver.sweep`][cr_design.models.batch.solver.sweep] per topology class: each segmentation is wound from
straight through the w grid (``w-gene``: up to its genes' windings; ``w-sweep``: the whole grid,
so that the chosen windings are the grid's best, not a coarse sweep's). Whether the batched
solver covers a problem is asked in one place, `batched_solver_covers`.

The z table of many designs over a w grid (`z_table`) is also the certified grid search's
(`cr_design.optimize.exhaustive`). The local search after the GA is `cr_design.optimize.polish`.
"""

from __future__ import annotations

import functools

import numpy as np

from cr_design.design import Design
from cr_design.optimize.config import FitnessConfig
from cr_design.optimize.fitness import (
    Capabilities,
    Evaluation,
    choose_windings,
    combine,
    evaluate_each,
    failed_solve_penalty_z,
    layout_for,
)
from cr_design.optimize.ga import Genome
from cr_design.optimize.problem import Problem


def batched_solver_covers(problem: Problem) -> bool:
    """Whether the batched solver covers every design of the problem and its model: the reduced
    model with its antagonist, an inextensible or a spring tendon
    ([`cr_design.models.batch.solver.applies`][cr_design.models.batch.solver.applies]), thin or
    rigid discs; with capstan friction, on the problem's slip branch
    (`cr_design.models.batch.friction.sweep_slip`); under gravity where it pulls the rod away from
    the main tendon's side (direction in (-180, 0) deg: the wound tendon stays taut as the rod
    settles, `cr_design.models.batch.gravity`; otherwise the single-design model, which leaves a
    slack tendon to IPOPT)."""
    import math

    from cr_design.models.batch import solver
    from cr_design.models.reduced.config import ReducedConfig

    config = ReducedConfig(**problem.model_options)
    if problem.motors > 1 or not solver.applies(config):
        return False  # (several motors: the single-design path, cr_design.optimize.motor_fitness)
    if config.gravity and not math.sin(math.radians(config.gravity_direction_deg)) < -1e-9:
        return False
    d = problem.base_design([0] * problem.n_segments, list(range(1, problem.n_free_crossings + 1)))
    return not d.tendons  # several tendons: the single-design solver only


@functools.lru_cache(maxsize=16)
def target_points(targets: tuple[str, ...], length_mm: float, points: int) -> tuple[np.ndarray, np.ndarray]:
    """The representative arc lengths, shape (M,), mm, and each target's points there, shape
    (T, M, 2), mm (read-only; computed once per process: a generation's fitness asks for them
    again, and making a target took about a tenth of a friction run's fitness time)."""
    from cr_design.metrics import representative_arclengths
    from cr_design.targets import make_target

    s = representative_arclengths(length_mm, points)
    xy = np.stack([make_target(t, length_mm).representative_points(points)[1] for t in targets])
    s.flags.writeable = False
    xy.flags.writeable = False
    return s, xy


def z_table(problem: Problem, designs: list[Design], w_values: np.ndarray
            ) -> tuple[np.ndarray, np.ndarray]:
    """z (Eq. 5) of every design against every target of the problem at each w-grid value, shape
    (B, T, W), inf where the solve failed, and the failed solves per design, shape (B,). With
    friction each design is wound on the problem's slip branch (``problem.direction``): the state
    of one slip branch does not depend on the path along it, so each z is that of the friction
    solve at its winding.

    Designs are grouped by their topology class (`cr_design.models.batch.chain.topology_class`
    at the problem's model resolution); each group is one march of the batched solver from straight
    through ``w_values`` (shape (W,), ascending, w-grid units)."""
    from cr_design.models.batch.chain import topology_class
    from cr_design.models.batch.friction import sweep_slip
    from cr_design.models.batch.solver import sweep
    from cr_design.models.reduced.config import ReducedConfig

    config = ReducedConfig(**problem.model_options)
    s, targets = target_points(tuple(problem.targets), problem.length_mm, problem.points)  # (M,), (T, M, 2)
    z = np.full((len(designs), len(targets), len(w_values)), np.inf)
    failed = np.zeros(len(designs), dtype=np.int64)
    groups: dict[object, list[int]] = {}
    for i, d in enumerate(designs):
        groups.setdefault(topology_class(d, config.resolution_mm, config.axial), []).append(i)
    for idx in groups.values():
        ds = [designs[i] for i in idx]
        ws = np.array([problem.windings_mm(d, w_values) for d in ds])
        if any(d.tendon.friction_coefficient > 0.0 for d in ds):  # each wound up its grid on the slip branch
            res = sweep_slip(ds, ws, s, problem.direction, config)
        else:
            res = sweep(ds, ws, s, config)
        # one contiguous row per (design, target, winding): the sum's order, and so its last bits,
        # do not depend on how many designs share the batch (a process pool splits it differently)
        diff = np.ascontiguousarray(res.points_mm[:, None] - targets[None, :, None]).reshape(-1, 2 * s.size)
        zz = np.einsum("ij,ij->i", diff, diff).reshape(len(idx), len(targets), -1)  # (b, T, W)
        ok = res.converged[:, None, :] & np.isfinite(zz)
        z[idx] = np.where(ok, zz, np.inf)
        failed[idx] = (~res.converged).sum(axis=1)
    return z, failed


def evaluate_genomes(problem: Problem, config: FitnessConfig, genomes: list[Genome]) -> list[Evaluation]:
    """The fitness of every genome on the batched solver (see the module docstring); the problem
    must be one that `batched_solver_covers`."""
    if not genomes:
        return []
    layout = layout_for(problem, config.variant)
    parts = [layout.split(np.asarray(g, dtype=np.int64)) for g in genomes]
    bases = [problem.base_design(d, j) for d, j, _ in parts]
    gene = config.variant == "w-gene"
    size = problem.w_grid.size if config.w_top is None else min(problem.w_grid.size, config.w_top + 1)
    n_w = int(max(int(w.max()) for _, _, w in parts)) + 1 if gene else size
    z, failed = z_table(problem, bases, problem.w_grid.values[:n_w])
    pen = failed_solve_penalty_z(problem.length_mm, problem.points, config.penalty_z_mm2)
    out = []
    for b, (_, _, w) in enumerate(parts):
        if gene:
            cols = [int(v) for v in w]
            solves = max(cols) + 1
        else:
            cols = [int(c) for c in choose_windings(z[b], problem.monotone, problem.objective)]
            solves = size
        pose = [float(z[b, t, c]) if np.isfinite(z[b, t, c]) else pen for t, c in enumerate(cols)]
        out.append(Evaluation(combine(problem, pose), tuple(pose), tuple(cols), solves,
                              int(min(failed[b], solves))))
    return out


class ReducedModelFitness:
    """The reduced model's fitness, the optimizer's default ([`cr_design.optimize.fitness.Fitness`][cr_design.optimize.Fitness]):
    all genomes at once on the batched solver where it covers the problem (`evaluate_genomes`),
    else one by one with this process's cached single-design evaluator
    (`cr_design.optimize.fitness.evaluate_each`). Stateless, so it pickles by name."""

    def capabilities(self, problem: Problem) -> Capabilities:
        """Batched, with grid-best windings, exactly where `batched_solver_covers` the problem."""
        covered = batched_solver_covers(problem)
        return Capabilities(batched=covered, grid_best_winding=covered)

    def warm_up(self, problem: Problem) -> None:
        """Load the batched solver's kernels that ``problem`` needs (friction, rigid discs) into this
        process, compiling them where Numba's cache is empty: one design at the first two windings of
        the w grid. `cr_design.optimize.optimizer.minimize` calls it before its clock starts, so that a
        budget is spent on the search, not on a first run's compile (a minute or more)."""
        if batched_solver_covers(problem):
            lay = layout_for(problem, "w-sweep")
            d = np.full(lay.n_d, lay.k_sum // lay.n_d, dtype=np.int64)
            d[:lay.k_sum - int(d.sum())] += 1  # the segment genes' sum, evenly
            z_table(problem, [problem.base_design(d, list(range(1, lay.n_j + 1)))], problem.w_grid.values[:2])

    def __call__(self, problem: Problem, config: FitnessConfig, genomes: list[Genome]) -> list[Evaluation]:
        if problem.motors > 1:  # several motors: cr_design.optimize.motor_fitness
            from cr_design.optimize.motor_fitness import evaluate_motors

            return evaluate_motors(problem, config, genomes)
        if batched_solver_covers(problem):
            return evaluate_genomes(problem, config, [tuple(int(v) for v in g) for g in genomes])
        return evaluate_each(problem, config, genomes)


REDUCED_MODEL = ReducedModelFitness()
"""The default fitness."""
