"""Checkpoints: a run killed at any point and resumed ends exactly as the uninterrupted run."""

from __future__ import annotations

import json

import numpy as np
import pytest

from cr_design.errors import InputError
from cr_design.optimize import OptimizerConfig, optimize, study_problem
from cr_design.optimize.checkpoint import checkpoint_path, load_run
from cr_design.optimize.fitness import Evaluation, FunctionFitness, layout_for

PROBLEM = study_problem("penetration-2", "inchworm:b=0.606")
CONFIG = OptimizerConfig.from_settings(population=8, generations=9, variant="w-gene", workers=1, min_generations=0,
                                       stop_z_mm2=0.0)
OPTIMUM = np.array([4, 4, 8, 6, 3, 54], dtype=float)  # d = 25 25 45 35 20, w = 55 (Table 4)


def stand_in(problem, config, genomes):
    """A quadratic in the genes (minimum 0 at OPTIMUM): a cheap, deterministic fitness."""
    assert layout_for(problem, config.variant).size == len(OPTIMUM)
    out = []
    for g in genomes:
        z = float(np.sum((np.asarray(g, float) - OPTIMUM) ** 2))
        out.append(Evaluation(z, (z,), (int(g[-1]),), 1, 0))
    return out


STAND_IN = FunctionFitness(stand_in)


class Killed(Exception):
    pass


def killing_after(calls: int):
    count = {"n": 0}

    def f(problem, config, genomes):
        count["n"] += 1
        if count["n"] > calls:
            raise Killed
        return stand_in(problem, config, genomes)

    return f


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory):
    return optimize(PROBLEM, CONFIG, seed=4, progress=False, checkpoint_dir=tmp_path_factory.mktemp("a"),
                    fitness=STAND_IN)


@pytest.mark.parametrize("calls", [1, 4, 7, 12])
def test_killed_and_resumed_equals_uninterrupted(tmp_path, uninterrupted, calls):
    with pytest.raises(Killed):
        optimize(PROBLEM, CONFIG, seed=4, progress=False, checkpoint_dir=tmp_path, 
                 fitness=FunctionFitness(killing_after(calls)))
    resumed = optimize(PROBLEM, CONFIG, seed=4, progress=False, checkpoint_dir=tmp_path, resume=True,
                       fitness=STAND_IN)
    a, b = uninterrupted, resumed
    assert b.history == a.history
    assert b.design == a.design
    assert (b.generations, b.evaluations, b.solves) == (a.generations, a.evaluations, a.solves)
    assert json.loads(checkpoint_path(tmp_path).read_text())["finished"] is True


def test_checkpoint_holds_the_run(tmp_path, uninterrupted):
    r = optimize(PROBLEM, CONFIG, seed=4, progress=False, checkpoint_dir=tmp_path, fitness=STAND_IN)
    problem, config, seed = load_run(tmp_path)
    assert problem == PROBLEM and config == CONFIG and seed == 4
    assert r.history == uninterrupted.history
    # a finished run resumed returns the same result without evaluating anything
    again = optimize(PROBLEM, CONFIG, seed=4, progress=False, checkpoint_dir=tmp_path, resume=True,
                     fitness=FunctionFitness(killing_after(0)))
    assert again.design == r.design and again.evaluations == r.evaluations


def test_resume_refuses_other_runs(tmp_path):
    with pytest.raises(InputError, match="not an optimization run"):
        load_run(tmp_path)
    (tmp_path / "checkpoint.json").write_text('{"kind": "something else"}')
    with pytest.raises(InputError, match="not a cr-design optimize checkpoint"):
        load_run(tmp_path)
    (tmp_path / "checkpoint.json").write_text("{not json")
    with pytest.raises(InputError, match="cannot read"):
        load_run(tmp_path)
    optimize(PROBLEM, CONFIG, seed=4, progress=False, checkpoint_dir=tmp_path, fitness=STAND_IN)
    with pytest.raises(InputError, match="another problem or seed"):
        optimize(PROBLEM, CONFIG, seed=5, progress=False, checkpoint_dir=tmp_path, resume=True, fitness=STAND_IN)


def test_resume_refuses_other_ga_settings(tmp_path):
    optimize(PROBLEM, CONFIG, seed=4, progress=False, checkpoint_dir=tmp_path, fitness=STAND_IN)
    with pytest.raises(InputError, match="other GA settings"):
        optimize(PROBLEM, CONFIG.with_settings(population=10), seed=4, progress=False, checkpoint_dir=tmp_path,
                 resume=True, fitness=STAND_IN)
    longer = optimize(PROBLEM, CONFIG.with_settings(generations=11), seed=4, progress=False, checkpoint_dir=tmp_path,
                      resume=True, fitness=STAND_IN)
    assert longer.generations == 11


def test_checkpoint_state_reads_back_as_written(tmp_path):
    """The cache, encoded entry by entry across checkpoints, reads back as the state itself; a
    replaced evaluation is written anew."""
    from cr_design.io import dumps
    from cr_design.optimize.checkpoint import CacheText, save_checkpoint
    from cr_design.optimize.state import RunState

    state = RunState(history=[1.5], history_s=[0.25], evaluations=2, solves=9, failed_solves=1, elapsed_s=0.25)
    state.cache[(1, 2, 3)] = Evaluation(0.5, (0.5,), (7,), 4, 0)
    state.cache[(2, 2, 2)] = Evaluation(1.25, (1.25,), (9,), 5, 1)
    text = CacheText()
    for step in range(2):
        save_checkpoint(tmp_path, {"p": "x"}, {"c": 1}, 4, {"generation": step}, state, cache_text=text)
        ck = json.loads(checkpoint_path(tmp_path).read_text())
        assert ck["state"] == json.loads(dumps(state.to_dict()))
        assert RunState.from_dict(ck["state"]) == state and ck["ga"] == {"generation": step}
        state.cache[(3, 1, 2)] = Evaluation(2.0, (2.0,), (1,), 3, 0)
        state.cache[(1, 2, 3)] = Evaluation(0.25, (0.25,), (6,), 4, 0)
