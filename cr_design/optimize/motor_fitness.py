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

`refine` is the same search for the run's best genome after the GA (a stage of the pipeline for
several motors), followed by its route polish (`route_polish`: every side and end disc of each
tendon on the GA's best three segmentations, each body's windings from a coarse scan and the
search, the best bodies' poses confirmed as ``simulate`` solves them). A failed solve is counted
and given the penalty; it never raises.

With the default model, a body that the batched several-tendon solver covers
(`cr_design.models.batch.several_solver.applies`: frictionless, thin discs, no gravity) is solved
by it (about a millisecond per equilibrium against about a second): the search's moves continue
from the state of the point they move from, the cold solves from the straight rod. The same
equilibria as the reduced model's to its tolerance where the equilibrium is unique; a cold solve
on which the batch's Newton fails is solved by the reduced model (which may still find it with
IPOPT); one past the reach (a tendon piece reversed) fails as the reduced model's does, at once.
Two opposing taut tendons can have several equilibria, and the batched cold solve may find one
that the reduced model's (``simulate``'s) does not: the GA ranks by the batched solve, `refine`
confirms its choice with ``simulate`` (`MotorEvaluator.confirm`).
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
        self.confirmed = 0
        """Solves by `confirm` (as ``simulate``)."""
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

    def confirm(self, body: Body, index: tuple[int, ...]) -> NDArray[np.float64]:
        """z per target, shape (T,), of ``body`` at motor-grid ``index`` as ``simulate`` gives it for
        the saved design (`cr_design.models.simulate`, cold, the problem's model options; the
        penalty where it fails): what the run's result recomputes. Opposing taut tendons can have
        several equilibria at one set of windings, and the batched solver's cold solve may find
        another one than this (cr_design.models.batch.several_solver's known limit)."""
        from cr_design.models import simulate

        design = body.design(index)
        self.solves += 1
        self.confirmed += 1
        p = self.problem
        shape = None if design is None else simulate(design, direction=p.direction, **p.model_options)
        if shape is None or not shape.converged:
            self.failed += 1
            return np.full(len(self.target_xy), self.penalty_z_mm2)
        pts = np.asarray(shape.point_at(self.s_m), dtype=float)
        z = np.sum((pts[None, :, :] - self.target_xy) ** 2, axis=(1, 2))
        return np.where(np.isfinite(z), z, self.penalty_z_mm2)

    def confirmed_best(self, body: Body, table: dict[tuple[int, ...], NDArray[np.float64]], bound: float = np.inf,
                       most: int = 4) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
        """Per target, the windings of ``table`` (motor-grid index -> batched z per target) whose
        `confirm`-ed z is least, confirming in ascending order of the batched z until the next
        batched z is no better than the best confirmed one (or ``bound``), at most ``most`` a
        target; the chosen indices, shape (T, K), and their confirmed z, shape (T,) (the penalty
        for a target with nothing confirmed). Exact where a point's confirmed z is never below its
        batched z (the solvers agree, or the batched one found the lower of two equilibria)."""
        keys = list(table)
        zb = np.stack([table[k] for k in keys])  # (G, T)
        done: dict[tuple[int, ...], NDArray[np.float64]] = {}
        n_t = zb.shape[1]
        pick = np.zeros((n_t, self.problem.motors), dtype=np.int64)
        best = np.full(n_t, self.penalty_z_mm2)
        for t in range(n_t):
            for i in np.argsort(zb[:, t], kind="stable")[:most]:
                if zb[i, t] >= min(best[t], bound) or zb[i, t] >= self.penalty_z_mm2:
                    break
                k = keys[int(i)]
                if k not in done:
                    done[k] = self.confirm(body, k)
                if done[k][t] < best[t]:
                    best[t], pick[t] = done[k][t], k
        return pick, best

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

    def scan_stride(self) -> int:
        """The coarse scan's step in motor-grid indices: about five values per motor (every value
        on a motor grid of at most seven)."""
        return max(1, (self.layout.w_max // 2) // 2)

    def scan(self, body: Body, stride: int) -> dict[tuple[int, ...], NDArray[np.float64]]:
        """z per target (shape (T,)) of every K-tuple of the motor-grid indices 0 (no winding) +-
        multiples of ``stride``, each solved cold by the scout (no fallback)."""
        import itertools

        size, mid = self.layout.w_max + 1, self.layout.w_max // 2
        values = sorted({mid + s * m for s in (-1, 1) for m in range(0, size, stride) if 0 <= mid + s * m < size})
        grid = list(itertools.product(values, repeat=self.problem.motors))
        return {idx: self.solve_at(body, idx, scout=True)[0] for idx in grid}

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


def refine(problem, config: FitnessConfig, genome: Genome, ev: Evaluation, cache: dict | None = None,
           segmentations: int = 3) -> tuple[Genome, Evaluation, int, int]:
    """The several-motor pipeline's stage after the GA, from the run's best genome: the coordinate
    search (`MotorEvaluator.search`, from one grid step) of its windings from those of its
    evaluation, then the route polish (`route_polish`) of the best ``segmentations`` distinct
    segmentations (d and crossing genes) of ``cache`` (genome -> evaluation; default the best
    genome's alone), every candidate's poses confirmed as ``simulate`` solves them; the best genome
    found (its windings as w genes) and its evaluation by those confirmed solves (what the result
    recomputes), and the solves and failed solves it took."""
    ev_cfg = replace(config, variant="w-gene")
    me = MotorEvaluator(problem, ev_cfg)
    body = Body(problem, me.layout, genome)
    start = np.asarray(ev.w_index, dtype=np.int64).reshape(-1, problem.motors)
    index = me.search(body, start, first_step=2)
    own = {tuple(int(v) for v in row): me.solve_at(body, tuple(int(v) for v in row))[0]
           for row in np.concatenate([start, index])}
    head = me.layout.n_d + me.layout.n_j
    seeds = {tuple(genome)[:head]: tuple(genome)}
    for g, e in sorted((cache or {}).items(), key=lambda item: item[1].z_mm2):
        if len(seeds) >= segmentations:
            break
        seeds.setdefault(tuple(g)[:head], tuple(g))
    return route_polish(me, list(seeds.values()), {tuple(genome): own})


def with_windings(layout: GeneLayout, genome: Genome, index: NDArray[np.int64]) -> Genome:
    """``genome`` with the motor-grid indices ``index`` (shape (T, K)) as its w genes."""
    g = np.asarray(genome, dtype=np.int64).copy()
    g[layout.n_d + layout.n_j:layout.n_d + layout.n_j + layout.n_w] = np.asarray(index).ravel()
    return tuple(int(v) for v in g)


def route_genomes(problem, layout: GeneLayout, genome: Genome) -> list[Genome]:
    """Every route of ``genome``'s segmentation: each tendon's side and end disc (its crossing genes
    kept), one genome per body up to relabelling of the tendons (motors are interchangeable: a
    body and its tendons permuted, with their windings permuted alike, are one design), in a fixed
    order; ``genome``'s own body first. Shape of the work: (2 N)^K / K! or so genomes (K tendons)."""
    import itertools

    g = np.asarray(genome, dtype=np.int64)
    r0 = layout.routes(g)
    k, n = len(r0) // 2, layout.n_d
    out: dict[tuple, Genome] = {}

    def key(c: Genome) -> tuple:
        b = Body(problem, layout, c)
        return tuple(sorted((t.offset_mm, t.end_disc, t.crossings) for t in b.routes))

    out[key(genome)] = tuple(genome)
    for combo in itertools.product([(s, e) for s in (0, 1) for e in range(1, n + 1)], repeat=k):
        c = g.copy()
        c[layout.n_d + layout.n_j + layout.n_w:] = [v for se in combo for v in se]
        c = tuple(int(v) for v in c)
        out.setdefault(key(c), c)
    return list(out.values())


def route_polish(me: MotorEvaluator, genomes: list[Genome],
                 own: dict[Genome, dict[tuple[int, ...], NDArray[np.float64]]], most_bodies: int = 12) -> tuple[Genome, Evaluation, int, int]:
    """Every route of each of ``genomes``' segmentations (`route_genomes`), each with its windings found
    afresh: a coarse scan of every motor's winding (`MotorEvaluator.scan`), then the coordinate
    search from each target's best for the ``most_bodies`` best scanned; then, in ascending order of
    their batched objective, each body's poses confirmed as ``simulate`` solves them
    (`MotorEvaluator.confirmed_best`) until the next body's batched objective is no better than the
    best confirmed one. ``own``: per genome, windings of its body already solved (index -> batched
    z per target). Returns the best confirmed genome (its windings as w genes), its
    evaluation (z per pose as confirmed), and the solves and failed solves it took.

    Why: on N = 3, d 30..90/30, w 20..60/20, circle and two half circles, the certified grid
    optimum (z = 950 mm^2 by the batched solver) and the GA's best (its mirror twin, the same
    950) both recompute at 34,341 mm^2: at their two-half-circles windings the batched cold solve
    finds an S-shaped equilibrium of two opposing taut tendons that ``simulate`` does not. And two
    tendons that trade end discs or sides are two GA moves apart, each alone worse."""
    stride = me.scan_stride()
    routes = list(dict.fromkeys(r for g in genomes for r in route_genomes(me.problem, me.layout, g)))
    routes, stride = _within(me, routes, route_genomes(me.problem, me.layout, genomes[0]), stride)
    scanned = []
    for g in routes:
        body = Body(me.problem, me.layout, g)
        table = me.scan(body, stride)
        table.update(own.get(g, {}))
        scanned.append((_low(me, table), len(scanned), g, body, table))
    bodies = []
    for _, order, g, body, table in sorted(scanned, key=lambda b: (b[0], b[1]))[:most_bodies]:
        starts = np.array([min(table, key=lambda k: table[k][t]) for t in range(len(me.target_xy))], dtype=np.int64)
        for row in me.search(body, starts, first_step=max(1, stride // 2)):
            key = tuple(int(v) for v in row)
            if key not in table:
                table[key] = me.solve_at(body, key)[0]
        bodies.append((_low(me, table), order, g, body, table))
    best: tuple[float, Genome, NDArray[np.int64], NDArray[np.float64]] | None = None
    for low, _, g, body, table in sorted(bodies, key=lambda b: (b[0], b[1])):
        if best is not None and low >= best[0]:
            break
        pick, z = me.confirmed_best(body, table)
        obj = combine(me.problem, z)
        if best is None or obj < best[0]:
            best = (obj, g, pick, z)
    obj, g, pick, z = best
    ev = Evaluation(obj, tuple(float(v) for v in z), tuple(int(v) for v in pick.ravel()), me.solves, me.failed)
    return with_windings(me.layout, g, pick), ev, me.solves, me.failed


#: Most scan solves of a route polish (about 90 s at about 7 ms a solve).
SCAN_BUDGET = 12_000


def _within(me: MotorEvaluator, routes: list[Genome], first: list[Genome], stride: int) -> tuple[list[Genome], int]:
    """The route genomes and scan stride of a route polish within `SCAN_BUDGET` scan solves: all of
    ``routes`` where they fit, else the first segmentation's (``first``), else those with three
    windings per motor, else the first of those that fit (three or four motors)."""
    def cost(n: int, h: int) -> int:
        values = len({m for m in range(0, me.layout.w_max // 2 + 1, h)}) * 2 - 1
        return n * values ** me.problem.motors

    if cost(len(routes), stride) <= SCAN_BUDGET:
        return routes, stride
    if cost(len(first), stride) <= SCAN_BUDGET:
        return first, stride
    wide = max(stride, me.layout.w_max // 2)
    return first[:max(1, SCAN_BUDGET // cost(1, wide))], wide


def _low(me: MotorEvaluator, table: dict[tuple[int, ...], NDArray[np.float64]]) -> float:
    """The batched objective of a body's best windings per target in ``table``."""
    return combine(me.problem, np.min(np.stack(list(table.values())), axis=0))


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
