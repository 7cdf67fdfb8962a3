"""The robust fitness: a candidate's risk of E over robots as built, the same robots for every candidate.

[`RobustFitness`][cr_design.optimize.robust_fitness.RobustFitness] is a
[`Fitness`][cr_design.optimize.Fitness] like the reduced model's, so the GA, the polish and the
termination run unchanged. For each candidate (d, and j):

1. **Nominal winding.** The nominal robot (the design with the uncertainty's nominal mu) is wound
   through the problem's whole w grid (``w-sweep``) and keeps its grid-best winding, or takes its
   w gene (``w-gene``, where the batched solver does not cover the problem).
2. **Robots as built.** The run's `samples` scenarios (one scrambled Sobol / LHS draw of the
   config's seed: the same unit points for every candidate, common random numbers) are applied
   to the candidate (`cr_design.robustness.scenarios.as_built`): each robot at the design's
   winding, or re-wound to its own best within +- ``retune_mm``.
3. **Risk.** Their E (`cr_design.robustness.run.score`, which solves on the batched solver where it
   covers the robots) goes into the risk measure; the objective is the z of that E (Eq. 6:
   z = M (L E / 100)^2), so the run's history reads in E.

All candidates of a call are solved in one `evaluate` call, so the batched solver sees every
robot of the generation at once. After the run, `rescore` scores the winner on the in-sample
scenarios again and on a fresh, larger sample (another seed) with
[`cr_design.robustness.robustness`][cr_design.robustness.run.robustness], so the optimizer's own
luck on its scenarios is not reported as robustness (``report.json``'s ``"robust"``).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from cr_design.errors import InputError
from cr_design.optimize.config import FitnessConfig
from cr_design.optimize.fitness import (Capabilities, Evaluation, failed_solve_penalty_z, layout_for,
                                        per_process)
from cr_design.optimize.ga import Genome
from cr_design.optimize.problem import Problem
from cr_design.optimize.robust import RobustConfig, RobustScore, RobustSummary


@dataclass(frozen=True)
class RobustFitness:
    """The robust fitness of a [`RobustConfig`][cr_design.optimize.robust.RobustConfig] (module
    docstring); frozen and picklable, so process pools take it."""

    robust: RobustConfig
    """What is minimized."""

    def capabilities(self, problem: Problem) -> Capabilities:
        """Batched, with grid-best nominal windings (so the polish runs), where the batched solver
        covers the problem (`cr_design.optimize.batch_fitness.batched_solver_covers`); it always
        re-scores its winner."""
        from cr_design.optimize.batch_fitness import batched_solver_covers

        check_problem(problem, self.robust)
        covered = batched_solver_covers(problem)
        return Capabilities(batched=covered, grid_best_winding=covered, rescores=True)

    def __call__(self, problem: Problem, config: FitnessConfig, genomes: list[Genome]) -> list[Evaluation]:
        """One `Evaluation` per genome: z of the risk of E over the run's robots as built."""
        if not genomes:
            return []
        ctx = _context(problem, self.robust)
        layout = layout_for(problem, config.variant)
        parts = [layout.split(np.asarray(g, dtype=np.int64)) for g in genomes]
        noms = [ctx.nominal(problem.base_design(d, j)) for d, j, _ in parts]
        if config.variant == "w-gene":
            cols = [int(w[0]) for _, _, w in parts]
            solves = [1] * len(noms)
        else:
            cols, solves = ctx.grid_best(noms)
        e = ctx.scenario_E(noms, cols)
        out = []
        n = self.robust.samples
        pen = failed_solve_penalty_z(problem.length_mm, problem.points, config.penalty_z_mm2)
        for c, col in enumerate(cols):
            if col < 0:  # the nominal robot solves at no winding of the grid: the failed-solve penalty
                out.append(Evaluation(pen, (pen,), (0,), solves[c], solves[c]))
                continue
            ec = e[c]
            risk = self.robust.measure(ec)
            z = z_of_E(risk, problem)
            failed = int(np.sum(~np.isfinite(ec)))
            out.append(Evaluation(z, (z,), (int(col),), solves[c] + n, failed))
        return out

    def rescore(self, result: Any) -> Any:
        """``result`` (an [`OptimizationResult`][cr_design.optimize.OptimizationResult]) with its
        ``robust`` summary: the winner on the optimizer's own scenarios and on a fresh sample."""
        r = self.robust
        inside = score_design(result.design, result.problem, r, r.samples, r.seed)
        fresh = None if r.fresh_samples == 0 else score_design(result.design, result.problem, r, r.fresh_samples,
                                                                 r.rescore_seed)
        return replace(result, robust=RobustSummary(r, inside, fresh))


def check_problem(problem: Problem, robust: RobustConfig) -> None:
    """InputError for a problem that robust optimization does not take: several targets, or a
    d grid whose shortest segment the tolerance could make shorter than the shortest allowed."""
    from cr_design.design import MIN_SEGMENT_MM

    if len(problem.targets) != 1:
        raise InputError(f"--robust: optimizes one target, got {len(problem.targets)}")
    tol = robust.uncertainty.tolerances
    if problem.d_grid.minimum - tol.segment_mm < MIN_SEGMENT_MM:
        raise InputError(f"--tolerance d: must leave the d grid's shortest segment ({problem.d_grid.minimum:g} mm) "
                         f">= {MIN_SEGMENT_MM:g} mm, got {tol.segment_mm:g}")
    tol_r = robust.uncertainty.tolerances.radius_mm
    if tol_r >= problem.radius_mm - problem.rod.diameter_mm / 2:
        raise InputError(f"--tolerance R: must be < R - rod radius = {problem.radius_mm - problem.rod.diameter_mm / 2:g} mm, "
                         f"got {tol_r:g}")


def z_of_E(e_percent: float, problem: Problem) -> float:
    """z (mm^2) whose E (Eq. 6, one pose of M points) is ``e_percent``: M (L E / 100)^2."""
    return float(problem.points * (problem.length_mm * e_percent / 100.0) ** 2)


def score_design(design: Any, problem: Problem, robust: RobustConfig, samples: int, seed: int) -> RobustScore:
    """The risk and statistics of ``design`` (at its winding) on ``samples`` robots of ``seed``,
    with [`cr_design.robustness.robustness`][cr_design.robustness.run.robustness] (no sensitivity
    indices): what ``cr-design robustness`` prints for the same settings."""
    from dataclasses import asdict

    from cr_design.models import get_model
    from cr_design.robustness import robustness
    from cr_design.targets import make_target

    t0, c0 = time.perf_counter(), time.process_time()
    spec = problem.targets[0]
    rep = robustness(design, make_target(spec, problem.length_mm), robust.uncertainty, samples, robust.retune_mm,
                     seed, points=problem.points, model=get_model("reduced", **problem.model_options),
                     method=robust.method, sensitivity_samples=0, step_mm=robust.retune_step_mm, target_spec=spec)
    return RobustScore(samples, seed, robust.measure(rep.E_percent), asdict(rep.statistics),
                       time.perf_counter() - t0, time.process_time() - c0)


def scenario_E(problem: Problem, robust: RobustConfig, d_genes: list[list[int]],
               j_genes: list[list[int]] | None = None) -> tuple[list[Any], np.ndarray]:
    """What [`RobustFitness`][cr_design.optimize.robust_fitness.RobustFitness] sees of each
    candidate: its design (the nominal robot at its grid-best winding; None where none converged)
    and the E of its ``robust.samples`` robots as built, shape (C, samples), % (NaN: failed; all
    NaN for a None design). With ``robust.seed`` another than the run's, the same candidates on
    other robots: a benchmark's bound of the risk the design space allows."""
    ctx = _context(problem, robust)
    js = j_genes if j_genes is not None else [[] for _ in d_genes]
    noms = [ctx.nominal(problem.base_design(d, j)) for d, j in zip(d_genes, js)]
    cols, _ = ctx.grid_best(noms)
    designs = [None if col < 0 else nom.with_winding(problem.winding_mm(nom, problem.w_grid.value(col)))
               for nom, col in zip(noms, cols)]
    return designs, ctx.scenario_E(noms, cols)


class _Context:
    """What a process keeps per (problem, config): the model, the target and the scenarios' unit points."""

    def __init__(self, problem: Problem, robust: RobustConfig):
        from cr_design.models import get_model
        from cr_design.robustness import scenarios
        from cr_design.targets import make_target

        self.problem, self.robust = problem, robust
        self.model = get_model("reduced", **problem.model_options)
        self.target = make_target(problem.targets[0], problem.length_mm)
        probe = self.nominal(problem.base_design([0] * problem.n_segments,
                                                 list(range(1, problem.n_free_crossings + 1))))
        self.units = scenarios.draw(probe, robust.uncertainty, robust.samples, robust.seed, robust.method).unit

    def nominal(self, design: Any) -> Any:
        """The nominal robot of a candidate (the uncertainty's nominal mu)."""
        from cr_design.robustness import scenarios

        return scenarios.nominal(design, self.robust.uncertainty)

    def grid_best(self, noms: list[Any]) -> tuple[list[int], list[int]]:
        """Each nominal robot's grid-best w-grid index (-1 where none converged) and the solves."""
        from cr_design.robustness.evaluation import evaluate

        p = self.problem
        values = p.w_grid.values
        rows, keep = [], []
        for d in noms:
            ws = p.windings_mm(d, values)
            ok = np.flatnonzero(np.abs(ws) < d.tendon_length_mm)
            rows.append(ws[ok])
            keep.append(ok)
        out = evaluate(noms, self.target, p.points, self.model, rows)
        cols = [int(k[b]) if b >= 0 else -1 for k, b in zip(keep, out.best_index)]
        return cols, [len(r) for r in rows]

    def robots(self, design: Any) -> tuple[list[Any], list[tuple[float, float]], Any]:
        """The run's robots as built of ``design`` (at its winding), their winding maps and its re-winding grid."""
        from cr_design.robustness import run, scenarios

        params = scenarios.parameters(design, self.robust.uncertainty)
        robots = [scenarios.as_built(design, params, u) for u in self.units]
        maps = [scenarios.winding_map(params, u) for u in self.units]
        return robots, maps, run.retune_grid(design, self.robust.retune_mm, self.robust.retune_step_mm,
                                                 strict=False)

    def scenario_E(self, noms: list[Any], cols: list[int]) -> np.ndarray:
        """E of each candidate's robots as built, shape (C, samples), % (NaN: failed; a row of
        NaN where ``cols`` is -1: the nominal robot converged at no winding), in one evaluation."""
        p, n = self.problem, self.robust.samples
        robots, maps, grids, rows = [], [], [], []
        for c, (nom, col) in enumerate(zip(noms, cols)):
            if col < 0:
                continue
            r, m, g = self.robots(nom.with_winding(p.winding_mm(nom, p.w_grid.value(col))))
            robots += r
            maps += m
            grids.append(g)
            rows.append(c)
        out = np.full((len(noms), n), np.nan)
        if rows:
            out[rows] = self.score(robots, maps, grids).reshape(len(rows), n)
        return out

    def score(self, robots: list[Any], maps: list[tuple[float, float]], grids: list[Any]) -> np.ndarray:
        """E of every robot (NaN where it failed), all in one evaluation."""
        from cr_design.robustness import run
        from cr_design.robustness.evaluation import evaluate

        if not robots:
            return np.zeros(0)
        n = self.robust.samples
        if self.robust.retune_mm is None:
            return evaluate(robots, self.target, self.problem.points, self.model).E_percent
        windings = []  # run.score's windings, for every candidate's robots at once
        for c, grid in enumerate(grids):
            windings += run.rewinding_rows(robots[c * n:(c + 1) * n], maps[c * n:(c + 1) * n], grid)
        return evaluate(robots, self.target, self.problem.points, self.model, windings).E_percent


_CONTEXTS: dict[tuple, _Context] = {}


def _context(problem: Problem, robust: RobustConfig) -> _Context:
    return per_process(_CONTEXTS, (problem, robust), lambda: _Context(problem, robust))
