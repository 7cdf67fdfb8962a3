"""The fitness of a several-motor genome (`cr_design.optimize.motors`): z (Eq. 5) of the reduced
model's equilibrium of one body at one set of K windings per target.

The windings of each target are K w genes (one motor-grid index per motor). The variants
(``FitnessConfig.variant``):

* ``"w-gene"``: the genes are the windings; one cold solve per target (what ``simulate --pose``
  gives for the saved design).
* ``"w-sweep"``: the genes start a coordinate search per target (`MotorEvaluator.search`): every
  motor's winding is moved by +-h grid steps (h = ``sweep_stride``, then halved down to 1),
  warm-started Newton solves from the current point, the best improving move taken, until no move
  improves at h = 1; each solve scores every target, so the targets share them. The chosen
  windings are then solved cold, as in ``"w-gene"``.

`refine` is the same search for the run's best genome
after the GA (a stage of the pipeline for several motors). A failed solve is counted and given
the penalty; it never raises.

With the default model, a body that the batched several-tendon solver covers
(`cr_design.models.batch.several_solver.applies`: frictionless, thin discs, no gravity) is solved
by it (about a millisecond per equilibrium against about a second): the search's moves continue
from the state of the point they move from, the cold solves from the straight rod. The same
equilibria as the reduced model's to its tolerance; a cold solve on which the batch's Newton fails
is solved by the reduced model (which may still find it with IPOPT), so the evaluations are the
same; one past the reach (a tendon piece reversed) fails as the reduced model's does, at once.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from cr_design.optimize.config import FitnessConfig
from cr_design.optimize.fitness import Evaluation, combine, solver_and_targets
from cr_design.optimize.ga import GeneLayout, Genome
from cr_design.optimize.motors import Body, motor_layout


class MotorEvaluator:
    """Fitness of the genomes of one several-motor problem with the reduced model.

    Args:
        problem: the problem (``motors`` >= 2).
        config: the fitness settings (variant, ``sweep_stride`` as the search's first step).
        model: a model with ``solve(design, initial=None)``; default the reduced model without warm
            starts (every solve without ``initial`` is a cold solve, as ``simulate``).
    """

    def __init__(self, problem, config: FitnessConfig, model: Any = None):
        self.problem, self.config = problem, config
        self.layout: GeneLayout = motor_layout(problem, len(problem.targets))
        self.model, self.scout, self.s_m, self.target_xy, self.penalty_z_mm2 = solver_and_targets(problem, config, model)
        self.solves = self.failed = 0
        self.batch_config = self.model.config if model is None else None
        """The reduced model's settings that the batched solver follows (None: the given model only)."""
        self._chains: dict[tuple, Any] = {}

    def _batched(self, design, initial, scout: bool):
        """(z per target, the batched state or None where it failed) of ``design`` by the batched
        solver, or None where it does not apply or (not ``scout``) its Newton fails."""
        from cr_design.models.batch.several_newton import REVERSED
        from cr_design.models.batch.several_solver import SeveralState, applies, prepare, sweep

        cfg = self.batch_config
        if cfg is None or not applies(design, cfg):
            return None
        key = (design.segments_mm, design.routes)
        chain = self._chains.get(key)
        if chain is None:
            if len(self._chains) > 64:
                self._chains.clear()
            chain = self._chains[key] = prepare(design, cfg)
        start = initial if isinstance(initial, SeveralState) else None
        sw = sweep(chain, [design.windings_mm], start=start)
        if not sw.converged[0]:
            past = sw.status[0] == REVERSED
            return (np.full(len(self.target_xy), self.penalty_z_mm2), None) if scout or past else None
        pts = sw.points_at(self.s_m)[0]
        z = np.sum((pts[None, :, :] - self.target_xy) ** 2, axis=(1, 2))
        return np.where(np.isfinite(z), z, self.penalty_z_mm2), sw.state(0)

    def solve_at(self, body: Body, index: tuple[int, ...], initial=None, scout: bool = False):
        """(z per target, shape (T,), the Shape (or the batched solver's state) or None) of ``body``
        at motor-grid ``index``; ``initial``: the Shape or state of a nearby point to start from."""
        design = body.design(index)
        self.solves += 1
        if design is None:
            self.failed += 1
            return np.full(len(self.target_xy), self.penalty_z_mm2), None
        fast = self._batched(design, initial, scout)
        if fast is not None:
            if fast[1] is None:
                self.failed += 1
            return fast
        p = self.problem
        model = self.scout if scout else self.model
        kw = {"direction": p.direction} if p.friction_coefficient > 0.0 else {}
        shape = model.solve(design, initial=initial, **kw)
        if not shape.converged:
            self.failed += 1
            return np.full(len(self.target_xy), self.penalty_z_mm2), None
        pts = np.asarray(shape.point_at(self.s_m), dtype=float)
        z = np.sum((pts[None, :, :] - self.target_xy) ** 2, axis=(1, 2))
        return np.where(np.isfinite(z), z, self.penalty_z_mm2), shape

    def search(self, body: Body, starts: NDArray[np.int64], first_step: int | None = None) -> NDArray[np.int64]:
        """The coordinate search of every target's windings from ``starts`` (shape (T, K)
        motor-grid indices); the chosen indices, shape (T, K). Solves are shared by the targets."""
        size = self.layout.w_max + 1
        known: dict[tuple[int, ...], tuple[NDArray[np.float64], Any]] = {}

        def at(index: tuple[int, ...], near=None):
            if index not in known:
                known[index] = self.solve_at(body, index, initial=near, scout=near is not None)
            return known[index]

        out = np.array(starts, dtype=np.int64)
        for t in range(out.shape[0]):
            here = tuple(int(v) for v in out[t])
            cands = [tuple(int(v) for v in s) for s in out] + [i for i in known]
            here = min(dict.fromkeys([here, *cands]), key=lambda i: at(i)[0][t])  # the best start seen
            h = max(1, first_step or self.config.sweep_stride)
            while True:
                z_here, shape = at(here)
                moves = []
                for m in range(len(here)):
                    for step in (-h, h):
                        if 0 <= here[m] + step < size:
                            moves.append(here[:m] + (here[m] + step,) + here[m + 1:])
                scored = [(at(i, near=shape)[0][t], i) for i in moves]
                best_z, best = min(scored, default=(np.inf, here))
                if best_z < z_here[t]:
                    here = best
                elif h == 1:
                    break
                else:
                    h //= 2
            out[t] = here
        return out

    def __call__(self, genome: Genome) -> Evaluation:
        """Evaluate one genome (see the module docstring); failures are penalized and counted."""
        self.solves = self.failed = 0
        body = Body(self.problem, self.layout, genome)
        index = body.w_genes
        if self.config.variant == "w-sweep":
            index = self.search(body, index)
        return self.evaluate(body, index)

    def evaluate(self, body: Body, index: NDArray[np.int64]) -> Evaluation:
        """The evaluation of ``body`` at the motor-grid indices ``index`` (shape (T, K)): one cold
        solve per target."""
        pose_z = [float(self.solve_at(body, tuple(int(v) for v in row))[0][t]) for t, row in enumerate(index)]
        return Evaluation(combine(self.problem, pose_z), tuple(pose_z), tuple(int(v) for v in index.ravel()),
                          self.solves, self.failed)


def refine(problem, config: FitnessConfig, genome: Genome, ev: Evaluation
           ) -> tuple[Genome, Evaluation, int, int]:
    """The several-motor pipeline's stage after the GA: the coordinate search
    (`MotorEvaluator.search`, from one grid step) of the best genome's windings from those of its
    evaluation; the genome with the found windings as w genes and its ``"w-gene"`` evaluation (or
    ``genome`` and ``ev`` where nothing better was found), and the solves and failed solves it took."""
    ev_cfg = replace(config, variant="w-gene")
    me = MotorEvaluator(problem, ev_cfg)
    body = Body(problem, me.layout, genome)
    start = np.asarray(ev.w_index, dtype=np.int64).reshape(-1, problem.motors)
    index = me.search(body, start, first_step=2)
    new = me.evaluate(body, index)
    if not new.z_mm2 < ev.z_mm2:
        return genome, ev, me.solves, me.failed
    lay = me.layout
    g = np.asarray(genome, dtype=np.int64).copy()
    g[lay.n_d + lay.n_j:lay.n_d + lay.n_j + lay.n_w] = index.ravel()
    return tuple(int(v) for v in g), new, me.solves, me.failed


_EVALUATORS: dict[tuple, MotorEvaluator] = {}


def evaluate_motors(problem, config: FitnessConfig, genomes: list[Genome]) -> list[Evaluation]:
    """Evaluate several-motor genomes one by one with this process's cached `MotorEvaluator` (one
    per problem and config, so each pool worker builds its solvers once)."""
    key = (problem, config)
    if key not in _EVALUATORS:
        if len(_EVALUATORS) > 8:
            _EVALUATORS.clear()
        _EVALUATORS[key] = MotorEvaluator(problem, config)
    ev = _EVALUATORS[key]
    return [ev(tuple(int(v) for v in g)) for g in genomes]
