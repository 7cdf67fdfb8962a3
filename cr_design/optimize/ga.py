"""A genetic algorithm over integer genomes with a sum constraint, with ask / tell.

Genome layout ([`GeneLayout`][cr_design.optimize.ga.GeneLayout]): ``[k_1..k_N | j_1..j_c | w_1..w_T | r]``
(``r``, the route genes, only with several motors: `cr_design.optimize.motors`).

* d genes ``k_n`` in ``0..k_max`` with ``sum k_n = k_sum`` exactly (so ``sum d_n = L``). Every
  operator keeps the sum: crossover is followed by a repair that moves single grid steps between
  segments, mutation moves grid steps from one segment to another or swaps two segments.
* j genes: distinct segment indices in ``1..N`` (free crossings); duplicates are repaired. With
  ``j_optional`` a gene may also be 0 (an unused crossing; any number of genes may be 0).
* w genes: indices into the w grid in ``0..w_max``; sorted when the gait must be monotone.
* route genes (several tendons): per tendon its side (0: +y, 1: -y) and the disc it ends at
  (``1..N``); the j genes are then ``j_block`` per tendon, distinct within each tendon.

The algorithm is generational with elitism: the ``elite`` best individuals survive unchanged,
up to ``local_search`` children are not-yet-evaluated one-step neighbours of the best genome (a
steepest-descent move inside the GA, which polishes the best design on the grid), and the rest
are children of tournament-selected parents. All randomness comes from one
``numpy.random.Generator``; its state is part of [`GeneticAlgorithm.state_dict`][cr_design.optimize.ga.GeneticAlgorithm.state_dict], so a run
restored from a checkpoint continues exactly as the uninterrupted run would.
"""

from __future__ import annotations

from collections.abc import Container
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from cr_design.optimize.config import GAConfig

Genome = tuple[int, ...]


@dataclass(frozen=True)
class GeneLayout:
    """Sizes and bounds of the three gene groups."""

    n_d: int
    """N, the number of d genes."""
    k_max: int
    """Largest d gene (grid index of d_max)."""
    k_sum: int
    """Required sum of the d genes."""
    n_j: int = 0
    """Number of free crossing genes."""
    j_optional: bool = False
    """A crossing gene may be 0 (no crossing): up to ``n_j`` crossings."""
    n_w: int = 0
    """Number of w genes."""
    w_max: int = 0
    """Largest w gene (grid index of w_max)."""
    monotone: bool = False
    """Keep the w genes sorted (non-decreasing)."""
    # -- several tendons (cr_design.optimize.motors); the defaults are the single tendon's layout
    j_block: int = 0
    """Crossing genes per tendon (0: the ``n_j`` genes are one tendon's)."""
    n_r: int = 0
    """Route genes: (side, end disc) per tendon, ``2 x tendons`` (0: one tendon, no route genes)."""
    w_start: int | None = None
    """The w gene of the first generation's even individual (None: ``w_max // 3``)."""

    @property
    def size(self) -> int:
        """Genome length."""
        return self.n_d + self.n_j + self.n_w + self.n_r

    def split(self, g: NDArray[np.int64]) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.int64]]:
        """(d, j, w) views of one genome (the route genes are `routes`)."""
        a, b = self.n_d, self.n_d + self.n_j
        return g[:a], g[a:b], g[b:b + self.n_w]

    def routes(self, g: NDArray[np.int64]) -> NDArray[np.int64]:
        """The route genes of one genome, shape (n_r,): side and end disc of each tendon in turn."""
        return g[self.n_d + self.n_j + self.n_w:]

    @property
    def j_blocks(self) -> list[slice]:
        """The j genes of each tendon (one block when ``j_block`` is 0)."""
        if not self.j_block:
            return [slice(0, self.n_j)]
        return [slice(b, b + self.j_block) for b in range(0, self.n_j, self.j_block)]

    def is_valid(self, genome: Genome) -> bool:
        """True if the genome satisfies every constraint."""
        g = np.asarray(genome, dtype=np.int64)
        if g.shape != (self.size,):
            return False
        d, j, w = self.split(g)
        ok = bool(np.all((d >= 0) & (d <= self.k_max)) and d.sum() == self.k_sum)
        for block in self.j_blocks:
            used = j[block][j[block] != 0] if self.j_optional else j[block]
            ok &= bool(np.all((used >= 1) & (used <= self.n_d)) and len(set(used.tolist())) == len(used))
        ok &= bool(np.all((w >= 0) & (w <= self.w_max)))
        r = self.routes(g)
        ok &= bool(np.all((r[0::2] >= 0) & (r[0::2] <= 1)) and np.all((r[1::2] >= 1) & (r[1::2] <= self.n_d)))
        if self.monotone:
            ok &= bool(np.all(np.diff(w) >= 0))
        return ok


def repair_sum(k: NDArray[np.int64], k_max: int, k_sum: int, rng: np.random.Generator) -> NDArray[np.int64]:
    """Clip to ``0..k_max`` and move single steps at random segments until ``sum k == k_sum``.

    Args:
        k: d genes, shape (N,). Not modified.
    Returns:
        The repaired genes, shape (N,).
    """
    k = np.clip(np.asarray(k, dtype=np.int64), 0, k_max).copy()
    diff = int(k_sum - k.sum())
    while diff != 0:
        room = np.flatnonzero(k < k_max) if diff > 0 else np.flatnonzero(k > 0)
        i = int(rng.choice(room))
        step = 1 if diff > 0 else -1
        k[i] += step
        diff -= step
    return k


class GeneticAlgorithm:
    """Ask / tell GA: ``ask()`` gives genomes to evaluate, ``tell()`` gives back their fitness.

    Args:
        layout: the genome layout.
        config: population, elitism, operator rates.
        rng: the only source of randomness.
    """

    def __init__(self, layout: GeneLayout, config: GAConfig, rng: np.random.Generator):
        self.layout = layout
        self.config = config
        self.rng = rng
        self.generation = 0
        """Completed generations (populations evaluated)."""
        self.population: list[Genome] = []
        self.fitness: NDArray[np.float64] = np.zeros(0)

    # -- random genomes and operators -----------------------------------------------------------
    def random_genome(self) -> Genome:
        """A uniformly spread random valid genome."""
        lay, rng = self.layout, self.rng
        x = rng.dirichlet(np.ones(lay.n_d)) * lay.k_sum
        d = repair_sum(np.floor(x + rng.random(lay.n_d)).astype(np.int64), lay.k_max, lay.k_sum, rng)
        size = lay.j_block or lay.n_j
        j = (np.concatenate([rng.choice(np.arange(1, lay.n_d + 1), size=size, replace=False) for _ in lay.j_blocks])
             if lay.n_j else np.zeros(0, np.int64))
        if lay.j_optional and lay.n_j:  # each crossing unused with probability 1/2
            j = np.where(rng.random(lay.n_j) < 0.5, 0, j)
        w = rng.integers(0, lay.w_max + 1, size=lay.n_w)
        r = None
        if lay.n_r:  # a random side and end disc per tendon
            r = np.column_stack([rng.integers(0, 2, lay.n_r // 2), rng.integers(1, lay.n_d + 1, lay.n_r // 2)]).ravel()
        return self._finish(d, np.asarray(j, np.int64), w, r)

    def _finish(self, d: NDArray[np.int64], j: NDArray[np.int64], w: NDArray[np.int64],
                r: NDArray[np.int64] | None = None) -> Genome:
        lay = self.layout
        if lay.n_j:
            j = np.asarray(j, np.int64).copy()
            for block in lay.j_blocks:
                jb = j[block]  # a view: repaired in place
                seen: set[int] = set()
                for i in range(len(jb)):
                    if lay.j_optional and jb[i] == 0:
                        continue
                    if jb[i] in seen or not 1 <= jb[i] <= lay.n_d:
                        free = [v for v in range(1, lay.n_d + 1) if v not in seen and v not in jb[i + 1:]]
                        jb[i] = int(self.rng.choice(free))
                    seen.add(int(jb[i]))
                j[block] = np.sort(jb)
        w = np.clip(np.asarray(w, np.int64), 0, lay.w_max)
        if lay.monotone:
            w = np.sort(w)
        parts = [d, j, w]
        if lay.n_r:
            r = np.asarray(r, np.int64).copy()
            r[0::2] = np.clip(r[0::2], 0, 1)
            r[1::2] = np.clip(r[1::2], 1, lay.n_d)
            parts.append(r)
        return tuple(int(v) for v in np.concatenate(parts))

    def crossover(self, a: Genome, b: Genome) -> Genome:
        """Uniform crossover of each gene group, then repair of the sum and the crossings."""
        lay, rng = self.layout, self.rng
        ga, gb = np.asarray(a, np.int64), np.asarray(b, np.int64)
        mask = rng.random(lay.size) < 0.5
        child = np.where(mask, ga, gb)
        d, j, w = lay.split(child)
        d = repair_sum(d, lay.k_max, lay.k_sum, rng)
        if lay.n_w:  # windings: blend the parents' values (mean, rounded at random)
            wa, wb = lay.split(ga)[2], lay.split(gb)[2]
            u = rng.random(lay.n_w)
            w = np.where(rng.random(lay.n_w) < 0.5, w, np.floor(u * wa + (1 - u) * wb + rng.random(lay.n_w)))
        return self._finish(d, j, w.astype(np.int64), lay.routes(child))

    def mutate(self, genome: Genome) -> Genome:
        """Move grid steps between two segments or swap two segments; reset a crossing; nudge w."""
        lay, rng = self.layout, self.rng
        d, j, w = (x.copy() for x in lay.split(np.asarray(genome, np.int64)))
        r = lay.routes(np.asarray(genome, np.int64)).copy()
        if lay.n_d > 1:
            if rng.random() < 0.2:
                p, q = rng.choice(lay.n_d, size=2, replace=False)
                d[p], d[q] = d[q], d[p]
            else:
                for _ in range(1 + int(rng.integers(0, 2))):
                    p, q = rng.choice(lay.n_d, size=2, replace=False)
                    amount = 1 + int(abs(rng.normal(0.0, max(1.0, lay.k_max / 6))))
                    amount = min(amount, int(d[p]), int(lay.k_max - d[q]))
                    d[p] -= amount
                    d[q] += amount
        if lay.n_j and rng.random() < 0.3:
            i = int(rng.integers(0, lay.n_j))
            j[i] = int(rng.integers(0 if lay.j_optional else 1, lay.n_d + 1))
        if lay.n_w:
            if rng.random() < 0.5:  # a wide step on some genes
                sigma = max(1.0, 0.05 * lay.w_max)
                w = w + np.round(rng.normal(0.0, sigma, lay.n_w) * (rng.random(lay.n_w) < 0.6)).astype(np.int64)
            else:  # a creep step of one grid value on one gene
                w[int(rng.integers(0, lay.n_w))] += 1 if rng.random() < 0.5 else -1
        if lay.n_r and rng.random() < 0.3:  # one tendon's side flipped or its end disc moved anywhere
            i = int(rng.integers(0, lay.n_r))
            r[i] = 1 - r[i] if i % 2 == 0 else int(rng.integers(1, lay.n_d + 1))
        return self._finish(d, j, w, r)

    def neighbours(self, genome: Genome) -> list[Genome]:
        """The one-step neighbourhood: one grid step moved between two segments, two adjacent
        segments swapped, one crossing moved to another segment, one winding +-1 or +-2 (several
        tendons: one side flipped, one end disc +-1)."""
        lay = self.layout
        g = np.asarray(genome, np.int64)
        d, j, w = lay.split(g)
        r = lay.routes(g)
        out: list[Genome] = []
        for p in range(lay.n_d):
            for q in range(lay.n_d):
                if p != q and d[p] > 0 and d[q] < lay.k_max:
                    e = d.copy()
                    e[p] -= 1
                    e[q] += 1
                    out.append(self._finish(e, j, w, r))
        for p in range(lay.n_d - 1):
            if d[p] != d[p + 1]:
                e = d.copy()
                e[p], e[p + 1] = e[p + 1], e[p]
                out.append(self._finish(e, j, w, r))
        for block in lay.j_blocks:
            for i in range(block.start, block.stop):
                for v in range(0 if lay.j_optional else 1, lay.n_d + 1):
                    if v not in j[block] or (v == 0 and j[i] != 0):
                        e = j.copy()
                        e[i] = v
                        out.append(self._finish(d, e, w, r))
        for i in range(lay.n_w):
            for step in (-2, -1, 1, 2):
                e = w.copy()
                e[i] += step
                if 0 <= e[i] <= lay.w_max:
                    out.append(self._finish(d, j, e, r))
        for i in range(lay.n_r):
            for v in ((1 - r[i],) if i % 2 == 0 else (r[i] - 1, r[i] + 1)):
                if 0 <= v <= (1 if i % 2 == 0 else lay.n_d) and (i % 2 == 0 or v >= 1):
                    e = r.copy()
                    e[i] = v
                    out.append(self._finish(d, j, w, e))
        return [n for n in dict.fromkeys(out) if n != tuple(genome) and lay.is_valid(n)]

    # -- ask / tell ---------------------------------------------------------------------------------
    def ask(self, known: Container[Genome] = frozenset()) -> list[Genome]:
        """The genomes of the next generation that need a fitness (all of them, elites included).

        Args:
            known: genomes whose fitness is already known (the run's cache). Up to
                ``config.local_search`` children are unknown one-step neighbours of the best
                genome (a steepest-descent step inside the GA); the rest come from selection,
                crossover and mutation.
        """
        cfg, rng = self.config, self.rng
        if self.generation == 0:
            pop: list[Genome] = []
            if self.layout.n_d:  # an even split of L is a sensible individual to start from
                even = np.full(self.layout.n_d, self.layout.k_sum // self.layout.n_d, np.int64)
                even = repair_sum(even, self.layout.k_max, self.layout.k_sum, rng)
                lay = self.layout
                j0 = np.concatenate([np.arange(1, b.stop - b.start + 1) for b in lay.j_blocks]) if lay.n_j else ()
                w0 = lay.w_max // 3 if lay.w_start is None else lay.w_start
                r0 = np.array([(t % 2, lay.n_d) for t in range(lay.n_r // 2)], np.int64).ravel()  # sides alternate
                pop.append(self._finish(even, np.asarray(j0, np.int64), np.full(lay.n_w, w0), r0))
            tries = 0
            while len(pop) < cfg.population:
                g = self.random_genome()
                tries += 1
                if g not in pop or tries > 50 * cfg.population:
                    pop.append(g)
            return pop
        order = np.argsort(self.fitness, kind="stable")
        nxt = [self.population[i] for i in order[: cfg.elite]]
        seen = set(nxt) | set(self.population)
        if cfg.local_search and cfg.population >= 4:
            fresh = [n for n in self.neighbours(self.best[0]) if n not in known and n not in seen]
            if fresh:
                n_local = min(cfg.local_search, cfg.population // 4, len(fresh))
                pick = rng.choice(len(fresh), size=n_local, replace=False)
                for i in sorted(int(v) for v in pick):
                    nxt.append(fresh[i])
                    seen.add(fresh[i])
        while len(nxt) < cfg.population:
            child: Genome | None = None
            for _ in range(10):  # prefer children not seen in this or the last generation
                a = self._select()
                child = self.crossover(a, self._select()) if rng.random() < cfg.crossover_rate else a
                if rng.random() < cfg.mutation_rate or child in seen:
                    child = self.mutate(child)
                if child not in seen:
                    break
            seen.add(child)
            nxt.append(child)
        return nxt

    def _select(self) -> Genome:
        idx = self.rng.integers(0, len(self.population), size=self.config.tournament)
        best = idx[np.argmin(self.fitness[idx])]
        return self.population[int(best)]

    def tell(self, genomes: list[Genome], fitness: NDArray[np.float64] | list[float]) -> None:
        """Set the population to ``genomes`` with their fitness (lower is better)."""
        f = np.asarray(fitness, dtype=float)
        if len(genomes) != len(f):
            raise ValueError("tell: genomes and fitness differ in length")
        self.population = [tuple(int(v) for v in g) for g in genomes]
        self.fitness = f
        self.generation += 1

    @property
    def best(self) -> tuple[Genome, float]:
        """The best genome so far (the elite keeps it in the population) and its fitness."""
        i = int(np.argmin(self.fitness))
        return self.population[i], float(self.fitness[i])

    # -- state ------------------------------------------------------------------------------------
    def state_dict(self) -> dict:
        """JSON-serializable state: generation, population, fitness and the RNG state."""
        return {
            "generation": self.generation,
            "population": [list(g) for g in self.population],
            "fitness": [float(v) for v in self.fitness],
            "rng": self.rng.bit_generator.state,
        }

    def load_state_dict(self, state: dict) -> None:
        """Restore [`state_dict`][cr_design.optimize.ga.GeneticAlgorithm.state_dict] (the RNG continues where it stopped)."""
        self.generation = int(state["generation"])
        self.population = [tuple(int(v) for v in g) for g in state["population"]]
        self.fitness = np.asarray(state["fitness"], dtype=float)
        self.rng.bit_generator.state = state["rng"]
