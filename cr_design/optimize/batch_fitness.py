"""The GA's fitness for a whole batch of genomes at once, on the batched solver, and a final polish.

:func:`evaluate_genomes` gives exactly the fitness of :class:`cr_design.optimize.fitness.Evaluator`
(z of the reduced model's equilibrium, Eq. 5) for every genome of a generation in one call of
:func:`cr_design.models.batch.solver.sweep` per topology class: each segmentation is wound from
straight through the w grid (``w-gene``: up to its genes' windings; ``w-sweep``: the whole grid,
so that the chosen windings are the grid's best, not a coarse sweep's). It returns None where the
batched solver does not apply (then the single-design evaluator runs).

:func:`polish` is the local search after the GA: from the best genome, every move of one d-grid
step from one segment to another (and of a free crossing to a neighbouring segment) is evaluated
with its whole w grid, and the best improving move is taken until none improves.
"""

from __future__ import annotations

import time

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
    from cr_design.models.config import ReducedConfig

    if not covers(ReducedConfig(**problem.model_options)):
        return False
    d = problem.base_design([0] * problem.n_segments, list(range(1, problem.n_free_crossings + 1)))
    return d.tendon.friction_coefficient == 0.0 and not d.discs.rigid


def _tables(problem: Problem, bases: list, n_w: int) -> tuple[np.ndarray, np.ndarray]:
    """z per design, target and w-grid index 0..n_w-1, shape (B, T, n_w) (inf where failed), and the
    failures per design."""
    from cr_design.metrics import representative_arclengths
    from cr_design.models.batch.solver import sweep
    from cr_design.models.grid import intervals_per_segment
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


def _neighbours(problem: Problem, k: tuple[int, ...], j: tuple[int, ...]) -> list[tuple[tuple[int, ...], tuple[int, ...]]]:
    """One d-grid step moved between two segments, or one free crossing moved to a neighbouring segment."""
    top = problem.d_grid.size - 1
    out = []
    for a in range(len(k)):
        for b in range(len(k)):
            if a != b and k[a] > 0 and k[b] < top:
                kk = list(k)
                kk[a] -= 1
                kk[b] += 1
                out.append((tuple(kk), j))
    for i in range(len(j)):
        for step in (-1, 1):
            jj = list(j)
            jj[i] += step
            if 1 <= jj[i] <= problem.n_segments and len(set(jj)) == len(jj) and (0 not in jj):
                out.append((k, tuple(jj)))
    return out


def polish(problem: Problem, config: OptimizerConfig, starts: Genome | list[Genome], max_starts: int | None = None,
           max_candidates: int | None = None, deadline: float | None = None, max_rounds: int = 50
           ) -> tuple[Genome, Evaluation, int] | None:
    """Steepest descent over :func:`_neighbours` from each start, every candidate at its grid-best
    windings; the descents share their evaluations.

    Args:
        starts: one genome or several, best first (e.g. the run's genomes by fitness); a landscape
            with several local optima is descended from each.
        max_starts: descend from at most this many distinct designs (d and j; w genes aside).
        max_candidates: stop once this many designs have been evaluated (each at its whole w grid).
        deadline: stop at this ``time.perf_counter()`` value. Either stop takes the best so far.

    Returns (the best genome found, its evaluation, candidates evaluated), or None where the batch
    does not apply (or the problem has optional crossings, whose genes may be 0).
    """
    if not applies(problem) or problem.optional_crossings:
        return None
    sweep_cfg = OptimizerConfig(variant="w-sweep", penalty_z_mm2=config.penalty_z_mm2)
    layout = layout_for(problem, config.variant)
    memo: dict[tuple, Evaluation] = {}

    def evaluate(cands: list[tuple]) -> list[Evaluation]:
        todo = [c for c in dict.fromkeys(cands) if c not in memo]
        for c, ev in zip(todo, evaluate_genomes(problem, sweep_cfg, [c[0] + c[1] for c in todo]) or []):
            memo[c] = ev
        return [memo[c] for c in cands]

    firsts: list[tuple] = []
    for start in [starts] if isinstance(starts, tuple) else starts:
        d, j, _ = layout.split(np.asarray(start, dtype=np.int64))
        here = (tuple(int(v) for v in d), tuple(int(v) for v in j))
        if here not in firsts:
            firsts.append(here)
        if max_starts is not None and len(firsts) >= max_starts:
            break

    def spent() -> bool:
        return ((max_candidates is not None and len(memo) >= max_candidates)
                or (deadline is not None and time.perf_counter() >= deadline))

    found: list[tuple[tuple, Evaluation]] = []  # where each descent ended
    for here in firsts:
        if found and spent():
            break
        best = evaluate([here])[0]
        for _ in range(max_rounds):
            cand = _neighbours(problem, *here)
            if not cand or spent():
                break
            evs = evaluate(cand)
            i = int(np.argmin([e.z_mm2 for e in evs]))
            if not evs[i].z_mm2 < best.z_mm2:
                break
            here, best = cand[i], evs[i]
        found.append((here, best))
    (k, jj), best = min(found, key=lambda f: f[1].z_mm2)
    g = k + jj + (tuple(best.w_index) if config.variant == "w-gene" else ())
    return g, best, len(memo)
