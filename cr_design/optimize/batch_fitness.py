"""The GA's fitness for a whole batch of genomes at once, on the batched solver.

:func:`evaluate_genomes` gives exactly the fitness of :class:`cr_design.optimize.fitness.Evaluator`
(z of the reduced model's equilibrium, Eq. 5) for every genome of a generation in one call of
:func:`cr_design.models.batch.solver.sweep` per topology class: each segmentation is wound from
straight through the w grid (``w-gene``: up to its genes' windings; ``w-sweep``: the whole grid,
so that the chosen windings are the grid's best, not a coarse sweep's). It returns None where the
batched solver does not apply (then the single-design evaluator runs).

The local search after the GA, on the same evaluations, is :mod:`cr_design.optimize.polish`.
"""

from __future__ import annotations

import numpy as np

from cr_design.optimize.config import OptimizerConfig
from cr_design.optimize.fitness import (
    Evaluation,
    choose_windings,
    combine,
    evaluate_each,
    failed_solve_penalty_z,
    layout_for,
)
from cr_design.optimize.ga import Genome
from cr_design.optimize.problem import Problem


def applies(problem: Problem) -> bool:
    """Whether the batched solver covers the problem's designs and model (frictionless, thin discs,
    no gravity, the default tendon)."""
    from cr_design.models.batch.solver import applies as covers
    from cr_design.models.reduced.config import ReducedConfig

    if not covers(ReducedConfig(**problem.model_options)):
        return False
    d = problem.base_design([0] * problem.n_segments, list(range(1, problem.n_free_crossings + 1)))
    return d.tendon.friction_coefficient == 0.0 and not d.discs.rigid


def _tables(problem: Problem, bases: list, n_w: int) -> tuple[np.ndarray, np.ndarray]:
    """z per design, target and w-grid index 0..n_w-1, shape (B, T, n_w) (inf where failed), and the
    failures per design."""
    from cr_design.metrics import representative_arclengths
    from cr_design.models.batch.solver import sweep
    from cr_design.models.reduced.grid import intervals_per_segment
    from cr_design.targets import make_target

    L, M = problem.length_mm, problem.points
    s = representative_arclengths(L, M)
    targets = np.stack([make_target(t, L).representative_points(M)[1] for t in problem.targets])  # (T, M, 2)
    values = problem.w_grid.values[:n_w]
    z = np.full((len(bases), len(targets), n_w), np.inf)
    failed = np.zeros(len(bases), dtype=np.int64)
    groups: dict[tuple, list[int]] = {}
    for i, d in enumerate(bases):
        key = (d.crossings, sum(intervals_per_segment(d.segments_mm, d.crossings, 1.25)))
        groups.setdefault(key, []).append(i)
    for idx in groups.values():
        ds = [bases[i] for i in idx]
        ws = np.array([problem.windings_mm(d, values) for d in ds])
        res = sweep(ds, ws, s)
        # one contiguous row per (design, target, winding): the sum's order, and so its last bits,
        # do not depend on how many designs share the batch (a process pool splits it differently)
        diff = np.ascontiguousarray(res.points_mm[:, None] - targets[None, :, None]).reshape(-1, 2 * s.size)
        zz = np.einsum("ij,ij->i", diff, diff).reshape(len(idx), len(targets), -1)  # (b, T, W)
        ok = res.converged[:, None, :] & np.isfinite(zz)
        z[idx] = np.where(ok, zz, np.inf)
        failed[idx] = (~res.converged).sum(axis=1)
    return z, failed


def evaluate_genomes(problem: Problem, config: OptimizerConfig, genomes: list[Genome]) -> list[Evaluation] | None:
    """The fitness of every genome (see the module docstring), or None where the batch does not apply."""
    if not genomes or not applies(problem):
        return None
    layout = layout_for(problem, config.variant)
    parts = [layout.split(np.asarray(g, dtype=np.int64)) for g in genomes]
    bases = [problem.base_design(d, j) for d, j, _ in parts]
    size = problem.w_grid.size
    gene = config.variant == "w-gene"
    n_w = int(max(int(w.max()) for _, _, w in parts)) + 1 if gene else size
    z, failed = _tables(problem, bases, n_w)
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


def evaluate_batch(problem: Problem, config: OptimizerConfig, genomes: list[Genome]) -> list[Evaluation]:
    """Evaluate genomes (the task sent to executors): all at once on the batched solver where it
    applies (:func:`evaluate_genomes`), else one by one with this process's cached single-design
    evaluator (:func:`cr_design.optimize.fitness.evaluate_each`)."""
    out = evaluate_genomes(problem, config, [tuple(int(v) for v in g) for g in genomes])
    return out if out is not None else evaluate_each(problem, config, genomes)
