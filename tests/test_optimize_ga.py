"""The GA: operators keep every constraint, it is reproducible, and it finds a known optimum."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from cr_design.optimize.config import GAConfig
from cr_design.optimize.fitness import choose_windings, layout_for
from cr_design.optimize.ga import GeneLayout, GeneticAlgorithm, repair_sum
from cr_design.optimize.studies import study_problem

LAYOUTS = {
    "plain": GeneLayout(n_d=6, k_max=17, k_sum=30),
    "free-j": GeneLayout(n_d=6, k_max=9, k_sum=30, n_j=1),
    "two-j": GeneLayout(n_d=5, k_max=9, k_sum=25, n_j=2),
    "upto-j": GeneLayout(n_d=5, k_max=9, k_sum=25, n_j=3, j_optional=True),
    "w-genes": GeneLayout(n_d=5, k_max=9, k_sum=25, n_w=3, w_max=74, monotone=True),
    "tight": GeneLayout(n_d=4, k_max=3, k_sum=11),
}


def _stand_in(layout: GeneLayout, optimum: tuple[int, ...]):
    """A quadratic in the genes with its minimum 0 at ``optimum``."""
    opt = np.asarray(optimum, dtype=float)

    def f(genomes):
        return [float(np.sum((np.asarray(g, float) - opt) ** 2)) for g in genomes]

    assert layout.is_valid(optimum)
    return f


@pytest.mark.parametrize("name", sorted(LAYOUTS))
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_operators_keep_constraints(name, seed):
    layout = LAYOUTS[name]
    ga = GeneticAlgorithm(layout, GAConfig(population=12), np.random.default_rng(seed))
    pop = ga.ask()
    assert len(pop) == 12 and all(layout.is_valid(g) for g in pop)
    for _ in range(200):
        a, b = pop[int(ga.rng.integers(12))], pop[int(ga.rng.integers(12))]
        child = ga.crossover(a, b)
        assert layout.is_valid(child), child
        assert layout.is_valid(ga.mutate(child))


@pytest.mark.parametrize("seed", [0, 7])
def test_repair_hits_the_sum_within_bounds(seed):
    rng = np.random.default_rng(seed)
    for _ in range(100):
        k = rng.integers(-5, 25, size=6)
        r = repair_sum(k, 17, 30, rng)
        assert r.sum() == 30 and r.min() >= 0 and r.max() <= 17


@pytest.mark.parametrize("name,optimum", [
    ("plain", (9, 1, 2, 3, 5, 10)),
    ("free-j", (8, 1, 3, 9, 5, 4, 4)),
    ("upto-j", (9, 1, 3, 8, 4, 0, 0, 2)),
    ("w-genes", (6, 2, 8, 6, 3, 20, 45, 70)),
])
def test_finds_a_known_optimum(name, optimum):
    layout = LAYOUTS[name]
    f = _stand_in(layout, optimum)
    ga = GeneticAlgorithm(layout, GAConfig(population=24), np.random.default_rng(3))
    for _ in range(120):
        pop = ga.ask()
        ga.tell(pop, f(pop))
        if ga.best[1] == 0.0:
            break
    assert ga.best[0] == optimum


def _run(layout, seed, gens, optimum):
    f = _stand_in(layout, optimum)
    ga = GeneticAlgorithm(layout, GAConfig(population=10), np.random.default_rng(seed))
    best = []
    for _ in range(gens):
        pop = ga.ask()
        ga.tell(pop, f(pop))
        best.append(ga.best)
    return ga, best


def test_same_seed_same_run_and_state_restores():
    layout, opt = LAYOUTS["free-j"], (8, 1, 3, 9, 5, 4, 4)
    _, a = _run(layout, 5, 15, opt)
    ga_b, b = _run(layout, 5, 15, opt)
    assert a == b
    _, c = _run(layout, 6, 15, opt)
    assert a != c
    # restore the state of generation 8 into a fresh GA and continue: identical to the end
    ga_half, _ = _run(layout, 5, 8, opt)
    import json

    state = json.loads(json.dumps(ga_half.state_dict()))
    ga2 = GeneticAlgorithm(layout, GAConfig(population=10), np.random.default_rng(999))
    ga2.load_state_dict(state)
    f = _stand_in(layout, opt)
    for _ in range(7):
        pop = ga2.ask()
        ga2.tell(pop, f(pop))
    assert ga2.best == b[-1] and ga2.population == ga_b.population


def test_elitism_never_loses_the_best():
    layout, opt = LAYOUTS["plain"], (9, 1, 2, 3, 5, 10)
    _, best = _run(layout, 11, 30, opt)
    values = [v for _, v in best]
    assert all(b <= a for a, b in zip(values, values[1:]))


def _brute(table, monotone, objective):
    t, c = table.shape
    best, arg = np.inf, None
    for cols in itertools.product(range(c), repeat=t):
        if monotone and any(b < a for a, b in zip(cols, cols[1:])):
            continue
        v = table[list(range(t)), list(cols)]
        v = v.max() if objective == "max" else v.sum()
        if v < best:
            best, arg = v, cols
    return best


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
@pytest.mark.parametrize("monotone", [False, True])
@pytest.mark.parametrize("objective", ["sum", "max"])
def test_choose_windings_is_optimal(seed, monotone, objective):
    table = np.random.default_rng(seed).random((3, 7))
    cols = choose_windings(table, monotone, objective)
    v = table[[0, 1, 2], cols]
    got = v.max() if objective == "max" else v.sum()
    if monotone:
        assert np.all(np.diff(cols) >= 0)
    assert got == pytest.approx(_brute(table, monotone, objective), abs=1e-12)


@pytest.mark.parametrize("study,variant,size", [
    ("plain", "w-sweep", 6), ("plain", "w-gene", 7), ("penetration-1", "w-sweep", 7), ("penetration-2", "w-gene", 6),
])
def test_layout_of_studies(study, variant, size):
    layout = layout_for(study_problem(study, "inchworm:b=0.606" if study == "penetration-2" else "circle"), variant)
    assert layout.size == size


@pytest.mark.parametrize("name", sorted(LAYOUTS))
def test_neighbours_are_valid_one_step_moves(name):
    layout = LAYOUTS[name]
    ga = GeneticAlgorithm(layout, GAConfig(population=8), np.random.default_rng(0))
    for g in ga.ask():
        nb = ga.neighbours(g)
        assert nb and len(set(nb)) == len(nb) and g not in nb
        for n in nb:
            assert layout.is_valid(n)
            diff = np.abs(np.asarray(n) - np.asarray(g))
            d_diff = diff[: layout.n_d]
            # a one-step transfer, an adjacent swap, or a change in the j or w genes only
            assert d_diff.sum() in (0, 2) or np.count_nonzero(d_diff) == 2


def test_local_search_children_are_unknown_neighbours_of_the_best():
    layout = LAYOUTS["plain"]
    opt = (9, 1, 2, 3, 5, 10)
    f = _stand_in(layout, opt)
    ga = GeneticAlgorithm(layout, GAConfig(population=24, local_search=6), np.random.default_rng(1))
    pop = ga.ask()
    ga.tell(pop, f(pop))
    known = set(pop)
    nxt = ga.ask(known)
    nb = set(ga.neighbours(ga.best[0]))
    local = [g for g in nxt[2:8]]
    assert all(g in nb and g not in known for g in local)


def test_optional_crossings_validity():
    """With j_optional, 0 is an unused crossing (any number of them); used crossings stay distinct."""
    lay, strict = LAYOUTS["upto-j"], GeneLayout(n_d=5, k_max=9, k_sum=25, n_j=3)
    assert lay.is_valid((9, 1, 3, 8, 4, 0, 0, 0)) and lay.is_valid((9, 1, 3, 8, 4, 0, 2, 5))
    assert not lay.is_valid((9, 1, 3, 8, 4, 0, 2, 2)) and not lay.is_valid((9, 1, 3, 8, 4, 0, 0, 6))
    assert not strict.is_valid((9, 1, 3, 8, 4, 0, 2, 5))
    ga = GeneticAlgorithm(lay, GAConfig(population=40), np.random.default_rng(0))
    counts = {sum(v != 0 for v in g[5:]) for g in ga.ask()}
    assert counts == {0, 1, 2, 3}  # the initial population spans every number of crossings
    nb = ga.neighbours((9, 1, 3, 8, 4, 0, 2, 5))
    assert (9, 1, 3, 8, 4, 0, 0, 5) in nb and (9, 1, 3, 8, 4, 0, 0, 2) in nb  # a crossing can be dropped
    assert (9, 1, 3, 8, 4, 1, 2, 5) in nb  # and added
