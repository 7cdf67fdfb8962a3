"""The optimizer core hands each generation to its callbacks; the progress bar and the checkpoints
are such observers; results are immutable."""

from __future__ import annotations

import io
import math
import pickle
from dataclasses import FrozenInstanceError

import numpy as np
import pytest

from cr_design.design import Design
from cr_design.optimize import Generation, OptimizerConfig, minimize, optimize, study_problem
from cr_design.optimize.checkpoint import load_checkpoint, resume_point
from cr_design.optimize.fitness import Evaluation, FunctionFitness
from cr_design.optimize.observers import Checkpointer, ProgressBar
from cr_design.shape import Shape, WarmStart

PROBLEM = study_problem("penetration-2", "inchworm:b=0.606")
CONFIG = OptimizerConfig.from_settings(population=8, generations=6, variant="w-gene", workers=1, min_generations=0,
                                       stop_z_mm2=0.0)
OPTIMUM = np.array([4, 4, 8, 6, 3, 54], dtype=float)


def stand_in(problem, config, genomes):
    """A quadratic in the genes (minimum 0 at OPTIMUM): a cheap, deterministic fitness."""
    out = []
    for g in genomes:
        z = float(np.sum((np.asarray(g, float) - OPTIMUM) ** 2))
        out.append(Evaluation(z, (z,), (int(g[-1]),), 1, 0))
    return out


STAND_IN = FunctionFitness(stand_in)


class Recorder:
    def __init__(self) -> None:
        self.seen: list[tuple[int, bool, float, str | None, int]] = []

    def __call__(self, g: Generation) -> None:
        self.seen.append((g.generation, g.started, g.best_E_percent, g.stop_reason, len(g.state.history)))


@pytest.fixture(scope="module")
def recorded():
    rec = Recorder()
    result = minimize(PROBLEM, CONFIG, seed=3, fitness=STAND_IN, callbacks=[rec])
    return rec, result


def test_callbacks_see_every_generation_in_order(recorded):
    rec, result = recorded
    gens = [s[0] for s in rec.seen]
    assert gens == list(range(0, CONFIG.termination.generations + 1))
    assert rec.seen[0][1] and all(not s[1] for s in rec.seen[1:])  # started only before the first
    assert math.isnan(rec.seen[0][2])
    assert [s[4] for s in rec.seen] == gens  # the history grows by one per generation
    assert [s[3] for s in rec.seen] == [None] * CONFIG.termination.generations + ["generations"]
    best = [s[2] for s in rec.seen[1:]]
    assert best == sorted(best, reverse=True) and best == list(result.history)


def test_minimize_is_optimize_without_observers(recorded):
    _, result = recorded
    again = optimize(PROBLEM, CONFIG, seed=3, progress=False, fitness=STAND_IN)
    assert again.history == result.history and again.design == result.design
    assert result.problem == PROBLEM and result.config == CONFIG.resolved(1, False)


def test_progress_bar_draws_each_generation():
    stream = io.StringIO()
    with ProgressBar(CONFIG.termination.generations, stream=stream) as bar:
        minimize(PROBLEM, CONFIG, seed=3, fitness=STAND_IN, callbacks=[bar])
    text = stream.getvalue()
    assert f"gen {CONFIG.termination.generations} best E" in text and "eval/s" in text
    silent = io.StringIO()
    with ProgressBar(CONFIG.termination.generations, enabled=False, stream=silent) as bar:
        minimize(PROBLEM, CONFIG, seed=3, fitness=STAND_IN, callbacks=[bar])
    assert silent.getvalue() == ""


def test_checkpointer_writes_a_resumable_run(tmp_path, recorded):
    _, result = recorded
    minimize(PROBLEM, CONFIG, seed=3, fitness=STAND_IN, callbacks=[Checkpointer(tmp_path)])
    ck = load_checkpoint(tmp_path)
    assert ck["finished"] and ck["seed"] == 3
    start = resume_point(tmp_path, PROBLEM, CONFIG.resolved(1, False), 3)
    assert tuple(start.state.history) == result.history
    longer = minimize(PROBLEM, CONFIG.with_settings(generations=8), seed=3,
                      fitness=STAND_IN, resume=start)
    assert longer.generations == 8 and longer.history[:6] == result.history


def _shape() -> Shape:
    d = Design((50.0, 50.0))
    s = np.linspace(0, 100, 5)
    return Shape("reduced", d, True, "ok", s, s, 0 * s, np.zeros((3, 2)), np.zeros(3), np.zeros((3, 2)), 0.0,
                 info={"solver": "newton"}, warm_start=WarmStart(np.zeros(5), np.zeros(0)))


def test_shape_info_is_read_only_and_pickles():
    sh = _shape()
    with pytest.raises(TypeError, match="read-only"):
        sh.info["solver"] = "ipopt"
    with pytest.raises(TypeError):
        sh.info.update(x=1)
    with pytest.raises(FrozenInstanceError):
        sh.converged = False
    back = pickle.loads(pickle.dumps(sh))
    assert dict(back.info) == {"solver": "newton"} and back.warm_start.theta_rad.shape == (5,)
    with pytest.raises(ValueError):
        sh.warm_start.theta_rad[0] = 1.0
