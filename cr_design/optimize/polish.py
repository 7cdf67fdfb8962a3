"""The local search after the GA: steepest descents on the grid, then an iterated local search.

Every candidate is a segmentation (d, and the free crossings j) at its grid-best winding(s),
evaluated by a fitness that declares ``grid_best_winding``
([`cr_design.optimize.fitness.Capabilities`][cr_design.optimize.Capabilities]; the reduced model's on the batched solver,
where a candidate costs one march through the whole w grid), in its w-sweep variant.
`polish` is the search; `polish_stage` is the pipeline's stage after the GA.

1. **Descents.** From each start (the GA's best distinct designs), every move of one d-grid step
   from one segment to another (and of a free crossing to a neighbouring segment) is evaluated and
   the best improving move taken, until none improves: each start ends at a local optimum of that
   neighbourhood.
2. **Kicks** (an iterated local search, Lourenco, Martin and Stuetzle 2003). The grids' landscapes
   are rugged (from 60 random starts on the plain circle the descents end at 44 different local
   optima, none of them the grid's), and their good optima differ by a rearrangement of the
   segments rather than by one step: a kick reverses a block of consecutive segments, or swaps two
   segments of different length and moves one or two d-grid steps at random (and, with free
   crossings, may move one crossing anywhere), a descent
   follows, and the result replaces the best design if it is better. After every eight kicks
   without an improvement the kicks get stronger (more swaps and steps, up to four swaps), as in
   variable neighbourhood search. Kicks go on until ``patience`` of them in a row find nothing
   better, or the budget is spent. On the plain circle,
   from three local optima (E 0.094-0.128 %) and six seeds each, the kicks reach the grid optimum
   (0.0844 %) in 17 of 18 runs within 2,000 candidates, against 15 of 18 with the first strength
   only (measured before the block reversals, which `kick` quantifies).
3. **The w ceiling.** A move changes a design's best winding by a few grid steps, so the polish
   marches its candidates up to `w_ceiling` of its starts' best windings only (``w_top``, about
   half of the plain circle's w grid), and `polish_stage` solves its best once more over the whole
   grid, so that the design it returns is at its grid-best winding.

All randomness comes from the ``numpy.random.Generator`` passed in, so a run is repeatable.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from dataclasses import replace

from cr_design.optimize.config import FitnessConfig, PolishConfig
from cr_design.optimize.fitness import Evaluation, layout_for
from cr_design.optimize.ga import GeneLayout, Genome
from cr_design.optimize.problem import Problem
from cr_design.optimize.state import RunState, objective_E_percent

Point = tuple[tuple[int, ...], tuple[int, ...]]
"""A candidate: (d-grid indices, free crossings)."""

KICKS_PER_LEVEL = 8
"""Kicks without an improvement before the kick gets stronger (one more swap, one more step)."""
MAX_STRENGTH = 4
"""The strongest kick: four swaps and up to five steps."""


def neighbours(problem: Problem, k: tuple[int, ...], j: tuple[int, ...]) -> list[Point]:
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
            if _crossings_ok(problem, jj):
                out.append((k, tuple(jj)))
    return out


def _crossings_ok(problem: Problem, j: list[int]) -> bool:
    return all(1 <= v <= problem.n_segments for v in j) and len(set(j)) == len(j)


def kick(problem: Problem, k: tuple[int, ...], j: tuple[int, ...], rng: np.random.Generator,
         strength: int = 1) -> Point:
    """A random perturbation of (k, j) larger than one `neighbours` step. Half of the time a
    random block of consecutive segments is reversed (one that this moves by more than one
    `neighbours` step; then, from strength 2 on, a `shuffle` of
    ``strength`` - 1 follows); else a `shuffle` of ``strength``. Keeps sum k and the grid bounds.

    The reversal moves a part of the rod's stiffness profile end to end, which neither swaps nor
    steps do in few moves: on the plain circle with rigid 3 mm discs at mu 0.2 (seed 0) the kicks
    then reach the certified grid optimum (E 0.1298 %, d = 20 30 40 55 30 5) after 1,519 candidates
    rather than ending at 0.1478 %, and on the frictionless plain circle they reach the grid
    optimum (0.0844 %) after 1,381 candidates rather than 2,830 (the GA's end state of seed 0, the
    whole w grid per candidate)."""
    n = len(k)
    blocks = [(a, c) for a in range(n) for c in range(a + 2, n + 1)  # reversals that are not one step
              if sum(abs(x - y) for x, y in zip(k[a:c], k[a:c][::-1])) > 2]
    if blocks and rng.random() < 0.5:
        a, c = blocks[int(rng.integers(len(blocks)))]
        kk = k[:a] + k[a:c][::-1] + k[c:]
        return shuffle(problem, kk, j, rng, strength - 1) if strength > 1 else (kk, j)
    return shuffle(problem, k, j, rng, strength)


def shuffle(problem: Problem, k: tuple[int, ...], j: tuple[int, ...], rng: np.random.Generator,
            strength: int = 1) -> Point:
    """``strength`` times two segments of different length swapped, then 1 to ``strength`` + 1
    d-grid steps moved between random segments; with free crossings, one crossing moved to a
    random free segment half of the time. Keeps sum k and the grid bounds."""
    top = problem.d_grid.size - 1
    kk, jj = list(k), list(j)
    n = len(kk)
    if n > 1:
        for _ in range(strength):
            pairs = [(a, b) for a in range(n) for b in range(a + 1, n) if kk[a] != kk[b]]
            if pairs:
                a, b = pairs[int(rng.integers(len(pairs)))]
                kk[a], kk[b] = kk[b], kk[a]
        for _ in range(1 + int(rng.integers(strength + 1))):
            a, b = (int(v) for v in rng.choice(n, size=2, replace=False))
            if kk[a] > 0 and kk[b] < top:
                kk[a] -= 1
                kk[b] += 1
    if jj and rng.random() < 0.5:
        i = int(rng.integers(len(jj)))
        free = [v for v in range(1, problem.n_segments + 1) if v not in jj]
        if free:
            jj[i] = free[int(rng.integers(len(free)))]
            jj.sort()
    return tuple(kk), tuple(jj)


def polish(problem: Problem, config: FitnessConfig, starts: Genome | list[Genome], max_starts: int | None = None,
           max_candidates: int | None = None, deadline: float | None = None, max_rounds: int = 50,
           patience: int = 0, rng: np.random.Generator | None = None,
           evaluate_many: Callable[[list[Genome]], list[Evaluation]] | None = None
           ) -> tuple[Genome, Evaluation, int]:
    """Descents from each start, then kicks from the best design (module docstring) until ``patience``
    kicks in a row find nothing better or the budget is spent.

    Args:
        config: the run's fitness settings: its variant gives the genomes' layout (and the form of
            the genome returned), its penalty the candidates'.
        starts: one genome or several, best first (e.g. the run's genomes by fitness).
        max_starts: descend from at most this many distinct designs (d and j; w genes aside).
        max_candidates: stop once this many designs have been evaluated (each at its whole w grid).
        deadline: stop at this ``time.perf_counter()`` value. Either stop takes the best so far.
        max_rounds: steps of one descent at most.
        patience: kicks in a row without an improvement that end the polish (0: descents only).
        rng: the kicks' randomness (required when ``patience`` > 0).
        evaluate_many: evaluates a list of w-sweep genomes (d genes, then crossings) with
            `sweep_settings` of ``config`` (e.g. spread over a process pool); default
            `cr_design.optimize.batch_fitness.evaluate_genomes` in this process (the
            problem must be one the batched solver covers). The result does not depend on how
            the list is split.

    Returns (the best genome found, its evaluation, candidates evaluated).
    """
    if patience and rng is None:
        raise ValueError("polish: kicks need an rng")
    if evaluate_many is None:
        from cr_design.optimize.batch_fitness import evaluate_genomes

        cfg = sweep_settings(config)
        evaluate_many = lambda genomes: evaluate_genomes(problem, cfg, genomes)  # noqa: E731
    layout: GeneLayout = layout_for(problem, config.variant)
    memo: dict[Point, Evaluation] = {}

    def evaluate(cands: list[Point]) -> list[Evaluation]:
        todo = [c for c in dict.fromkeys(cands) if c not in memo]
        for c, ev in zip(todo, evaluate_many([c[0] + c[1] for c in todo]) if todo else []):
            memo[c] = ev
        return [memo[c] for c in cands]

    firsts: list[Point] = []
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

    found: list[tuple[Point, Evaluation]] = []  # where each descent ended
    for here in firsts:
        if found and spent():
            break
        found.append(_descend(problem, here, evaluate, spent, max_rounds))
    best = min(found, key=lambda f: f[1].z_mm2)
    failures = 0  # kicks since the last improvement: every KICKS_PER_LEVEL of them, a stronger kick
    while failures < patience and not spent():
        strength = 1 + min(failures // KICKS_PER_LEVEL, MAX_STRENGTH - 1)
        end = _descend(problem, kick(problem, *best[0], rng, strength), evaluate, spent, max_rounds)
        failures += 1
        if end[1].z_mm2 < best[1].z_mm2:
            best, failures = end, 0
    (k, jj), ev = best
    g = k + jj + (tuple(ev.w_index) if config.variant == "w-gene" else ())
    return g, ev, len(memo)


def sweep_settings(config: FitnessConfig) -> FitnessConfig:
    """The fitness settings the polish evaluates its candidates with: ``config`` in its w-sweep
    variant (each candidate at its grid-best winding)."""
    return replace(config, variant="w-sweep")


def _descend(problem: Problem, here: Point, evaluate: Callable[[list[Point]], list[Evaluation]],
             spent: Callable[[], bool], max_rounds: int) -> tuple[Point, Evaluation]:
    """Steepest descent over `neighbours` from ``here``; where it ended and its evaluation."""
    best = evaluate([here])[0]
    for _ in range(max_rounds):
        cand = neighbours(problem, *here)
        if not cand or spent():
            break
        evs = evaluate(cand)
        i = int(np.argmin([e.z_mm2 for e in evs]))
        if not evs[i].z_mm2 < best.z_mm2:
            break
        here, best = cand[i], evs[i]
    return here, best


def w_ceiling(problem: Problem, w_index: int) -> int:
    """The last w-grid index the polish marches its candidates to, from the largest best winding
    ``w_index`` of its starts: half of it more, at least 10 grid steps (a move of the polish changes a
    design's best winding by a few steps; the polish's best is checked on the whole grid)."""
    return min(problem.w_grid.size - 1, w_index + max(10, w_index // 2))


def polish_stage(problem: Problem, config: FitnessConfig, settings: PolishConfig, seed: int, genome: Genome,
                 state: RunState, deadline: float | None,
                 evaluate: Callable[[FitnessConfig, list[Genome]], list[Evaluation]]) -> Genome:
    """The pipeline's stage after the GA: the best genome after `polish` from the run's
    ``settings.starts`` best distinct genomes, then kicks until ``settings.patience`` in a row find
    nothing better (``genome`` itself where all that finds nothing better, or where the problem's
    crossings are optional: their genes may be 0).

    The polish costs at most ``settings.solve_factor`` times as many equilibrium solves as the GA
    did, and ends at
    ``deadline`` (a ``time.perf_counter()`` value); its kicks draw from their own generator,
    seeded by ``seed``. ``evaluate(settings, genomes)`` evaluates w-sweep genomes (by a fitness
    with ``grid_best_winding``): the candidates with `sweep_settings` marched up to the
    `w_ceiling` of the starts' best windings (``w_top``), the polish's best on the whole grid.
    ``state`` counts the polish's evaluations and solves, and its last generation's best E
    includes the polish."""
    if problem.optional_crossings or not settings.starts:
        return genome
    ranked = sorted(state.cache, key=lambda g: state.cache[g].z_mm2)
    starts = [genome] + ranked[:settings.starts]
    full = sweep_settings(config)
    part = replace(full, w_top=w_ceiling(problem, max(max(state.cache[g].w_index) for g in starts)))
    g, ev, count = polish(problem, config, [genome] + ranked, max_starts=settings.starts,
                          max_candidates=max(1, settings.solve_factor * state.solves // (part.w_top + 1)), deadline=deadline,
                          patience=settings.patience, rng=np.random.default_rng([seed, 1]),
                          evaluate_many=lambda genomes: evaluate(part, genomes))
    state.evaluations += count + 1
    state.solves += count * (part.w_top + 1) + problem.w_grid.size
    n = problem.n_segments + problem.n_free_crossings
    ev = evaluate(full, [g[:n]])[0]  # the polish's best at its grid-best winding
    g = g[:n] + (tuple(ev.w_index) if config.variant == "w-gene" else ())
    if not ev.z_mm2 < state.cache[genome].z_mm2:
        return genome
    state.cache[g] = ev
    if state.history:  # the last generation's best now includes the polish
        state.history[-1] = objective_E_percent(problem, ev.z_mm2)
    return g
