"""Robust optimization (issue 24): the risk measures against direct computation, the same scenarios
for every candidate (common random numbers), the winner re-scored in-sample exactly as the GA scored
it and on a fresh sample of another seed, the re-winding span, and one-line errors for bad flags.

Costs (this machine, 2 cores shared, Numba's cache warm): the two small runs about 5-10 s each, the
rest under 3 s (no solve, or a few candidates on the batched solver).
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from cr_design.cli import main
from cr_design.errors import InputError
from cr_design.optimize import FitnessConfig, OptimizerConfig, optimize, study_problem
from cr_design.optimize.robust import FAILED_E_PERCENT, RiskMeasure, RobustConfig
from cr_design.optimize.robust_fitness import RobustFitness, _context
from cr_design.robustness import FrictionRange, Tolerances, Uncertainty
from cr_design.robustness.run import retune_grid

UNC = Uncertainty(FrictionRange(0.1, 0.3), Tolerances(segment_mm=0.3, radius_mm=0.2, modulus_fraction=0.1))
SWEEP = FitnessConfig(variant="w-sweep")


def _problem():
    return study_problem("plain", "circle", friction_coefficient=0.2)


# -- the risk measures ---------------------------------------------------------------------------
E = np.array([0.3, 1.2, 0.7, np.nan, 0.9, 2.5, 0.4, 0.8, 1.1, 0.6])  # one failed robot
FILLED = np.where(np.isfinite(E), E, FAILED_E_PERCENT)


@pytest.mark.parametrize("text, expected", [
    ("mean", FILLED.sum() / 10),
    ("worst", FAILED_E_PERCENT),
    ("p90", np.sort(FILLED)[8] + 0.1 * (np.sort(FILLED)[9] - np.sort(FILLED)[8])),  # linear, (n - 1) p = 8.1
    ("p50", 0.5 * (0.8 + 0.9)),
    ("cvar:0.95", FAILED_E_PERCENT),  # ceil(0.05 * 10) = 1 robot: the worst
    ("cvar:0.8", 0.5 * (FAILED_E_PERCENT + 2.5)),  # the worst 2
])
def test_risk_measures_against_direct_computation(text, expected):
    m = RiskMeasure.parse(text)
    assert m(E) == pytest.approx(expected, rel=1e-12)
    assert RiskMeasure.parse(m.name) == m
    rows = m(np.stack([E, E[::-1]]))  # row-wise: the same value for the same robots in another order
    np.testing.assert_allclose(rows, [expected, expected], rtol=1e-12)


@pytest.mark.parametrize("text", ["median", "p0", "p100", "cvar:1", "cvar:0", "cvar:x", "p9x", ""])
def test_bad_risk_measure_names_the_flag(text):
    with pytest.raises(InputError, match="^--robust: expected mean, pXX"):
        RiskMeasure.parse(text)


# -- common random numbers -------------------------------------------------------------------------
GENOMES = [(3, 0, 1, 2, 3, 9), (6, 2, 0, 4, 1, 5)]  # two segmentations of the plain circle (d-grid indices)


def test_every_candidate_gets_the_same_scenarios():
    """Two candidates' robots deviate from their designs by the same amounts (the same unit points),
    and a candidate's z does not depend on which other candidates share its call."""
    problem, robust = _problem(), RobustConfig(UNC, "cvar:0.95", samples=8)
    ctx = _context(problem, robust)
    devs = []
    for g in GENOMES:
        design = ctx.nominal(problem.base_design(list(g))).with_winding(30.0)
        robots, _, _ = ctx.robots(design)
        devs.append(np.array([[r.tendon.friction_coefficient, r.discs.radius_mm - 10.0,
                               *np.subtract(r.segments_mm, design.segments_mm)] for r in robots]))
    np.testing.assert_allclose(devs[0], devs[1], rtol=0, atol=1e-12)
    assert np.ptp(devs[0][:, 0]) > 0.05  # the robots do differ from each other
    fit = RobustFitness(robust)
    alone = fit(problem, SWEEP, [GENOMES[0]])[0]
    together = fit(problem, SWEEP, GENOMES)
    assert together[0].z_mm2 == pytest.approx(alone.z_mm2, rel=1e-9)
    assert together[0].z_mm2 != pytest.approx(together[1].z_mm2, rel=1e-3)


def test_another_scenario_seed_gives_other_robots():
    problem = _problem()
    a = _context(problem, RobustConfig(UNC, samples=8, seed=0)).units
    b = _context(problem, RobustConfig(UNC, samples=8, seed=1)).units
    assert a.shape == b.shape and not np.allclose(a, b)


# -- the run: in-sample as the GA scored it, fresh on another seed ---------------------------------
def test_run_reports_in_sample_as_scored_and_a_fresh_sample_of_another_seed():
    """The report's in-sample risk is the GA's own objective of the winner (the same robots); the
    fresh sample has its own seed and size, and a different value."""
    robust = RobustConfig(UNC, "cvar:0.95", samples=8, retune_mm=10.0, fresh_samples=32)
    config = OptimizerConfig.from_settings(population=6, generations=2, polish_starts=0, workers=1)
    result = optimize(_problem(), config, seed=0, fitness=RobustFitness(robust), progress=False)
    r = result.robust
    assert r.in_sample.seed == 0 and r.in_sample.samples == 8
    assert r.fresh.seed != r.in_sample.seed and r.fresh.samples == 32
    assert r.in_sample.risk_percent == pytest.approx(result.history[-1], rel=1e-9)
    assert r.fresh.risk_percent != pytest.approx(r.in_sample.risk_percent, rel=1e-6)
    assert result.design.tendon.friction_coefficient == 0.2  # the range's midpoint: the nominal robot
    report = result.to_report_dict()
    assert report["robust"]["fresh"]["seed"] == r.fresh.seed and report["robust"]["config"]["measure"] == "cvar:0.95"
    back = type(result).from_report_dict(json.loads(json.dumps(report)))
    assert back.robust.fresh.risk_percent == r.fresh.risk_percent


def test_the_fresh_seed_is_never_the_optimizers():
    with pytest.raises(InputError, match="fresh_seed"):
        RobustConfig(UNC, seed=5, fresh_seed=5)
    assert RobustConfig(UNC, seed=5).rescore_seed != 5


# -- the re-winding span ----------------------------------------------------------------------------
@pytest.mark.parametrize("span", [2.0, 10.0])
def test_robots_are_rewound_within_the_span(span):
    """Every robot's best winding lies within +- span of the design's (no winding offset or scale),
    and the span is used: some robot's best winding is not the design's."""
    from cr_design.optimize.robust_fitness import score_design

    problem = _problem()
    robust = RobustConfig(UNC, samples=8, retune_mm=span)
    design = _context(problem, robust).nominal(problem.base_design([9, 2, 3, 5, 4, 3])).with_winding(33.0)
    grid = retune_grid(design, span, 0.5)
    assert grid[0] == pytest.approx(33.0 - span) and grid[-1] == pytest.approx(33.0 + span) and len(grid) == 4 * span + 1
    from cr_design.models import get_model
    from cr_design.robustness import robustness
    from cr_design.targets import make_target

    rep = robustness(design, make_target("circle", 180.0), UNC, 8, span, 0, model=get_model("reduced"),
                     sensitivity_samples=0)
    w = rep.winding_mm[np.isfinite(rep.winding_mm)]
    assert len(w) == 8 and np.all(np.abs(w - 33.0) <= span + 1e-9)
    assert np.any(np.abs(w - 33.0) > 0.25)
    assert score_design(design, problem, robust, 8, 0).risk_percent == pytest.approx(robust.measure(rep.E_percent))


def test_retune_grid_keeps_to_the_winding_side_and_below_l0():
    problem = _problem()
    design = problem.base_design([9, 2, 3, 5, 4, 3])
    near_zero = retune_grid(design.with_winding(3.0), 10.0, 0.5)
    assert near_zero.min() > 0 and near_zero.max() == pytest.approx(13.0)
    top = design.tendon_length_mm - 2.0
    with pytest.raises(InputError, match="--retune"):
        retune_grid(design.with_winding(top), 10.0, 0.5)
    assert retune_grid(design.with_winding(top), 10.0, 0.5, strict=False).max() < design.tendon_length_mm


# -- the command line --------------------------------------------------------------------------------
BASE = ["optimize", "--target", "circle", "--no-progress", "--workers", "1", "--generations", "1", "--population", "4"]


@pytest.mark.parametrize("extra, flag", [
    (["--robust", "median"], "--robust"),
    (["--robust", "cvar:1.5"], "--robust"),
    (["--samples", "8"], "--samples"),  # without --robust
    (["--retune"], "--retune"),
    (["--robust", "mean", "--samples", "1"], "--samples"),
    (["--robust", "mean", "--retune", "-1"], "--retune"),
    (["--robust", "mean", "--friction-range", "0.3:0.1"], "--friction-range"),
    (["--robust", "mean", "--friction-range", "0.1:0.3", "--friction", "0.2"], "--friction-range"),
    (["--robust", "mean", "--tolerance", "q=1"], "--tolerance"),
    (["--robust", "mean", "--tolerance", "d=5"], "--tolerance d"),
    (["--robust", "mean", "--uncertainty", "missing.json"], "uncertainty"),
    (["--robust", "mean", "--target", "clothoid"], "--robust"),  # two targets
    (["--robust", "mean", "--scenario-seed", "-1"], "--scenario-seed"),
])
def test_bad_flags_exit_2_with_one_line_naming_the_flag(tmp_path, capsys, extra, flag):
    assert main([*BASE, "--out", str(tmp_path / "o"), *extra]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and flag in err, err
    assert not (tmp_path / "o" / "report.json").exists()


def test_cli_writes_in_sample_and_fresh_risk(tmp_path, capsys):
    out = tmp_path / "o"
    assert main([*BASE, "--generations", "2", "--out", str(out), "--robust", "p90", "--samples", "8",
                 "--friction-range", "0.15:0.25", "--tolerance", "d=0.3,R=0.2", "--retune", "5"]) == 0
    report = json.loads((out / "report.json").read_text())
    r = report["robust"]
    assert r["config"]["measure"] == "p90" and r["config"]["retune_mm"] == 5.0
    assert r["in_sample"]["samples"] == 8 and r["fresh"]["samples"] == 256 and r["fresh"]["seed"] != 0
    assert math.isfinite(r["fresh"]["risk_percent"]) and r["fresh"]["statistics"]["converged"] > 200
    assert report["design"]["tendon"]["friction_coefficient"] == pytest.approx(0.2)
    assert "robust p90 of E: in-sample" in capsys.readouterr().out


# -- what the benchmark's bound scores: the fitness's own view of a candidate ----------------------
def test_scenario_E_is_what_the_fitness_minimizes_and_what_the_fresh_rescore_sees():
    """`scenario_E` gives each candidate's grid-best design and its robots' E: their risk is the
    fitness's z, and on the fresh seed their P95 is `score_design`'s (the benchmark's bound and the
    runs' comparison score the same robots the same way)."""
    from cr_design.optimize.robust_fitness import score_design, scenario_E, z_of_E

    problem = _problem()
    robust = RobustConfig(UNC, "cvar:0.95", samples=8, retune_mm=10.0)
    designs, e = scenario_E(problem, robust, [list(g) for g in GENOMES])
    assert e.shape == (2, 8) and np.all(np.isfinite(e))
    z = [ev.z_mm2 for ev in RobustFitness(robust)(problem, SWEEP, GENOMES)]
    np.testing.assert_allclose(z, [z_of_E(robust.measure(row), problem) for row in e], rtol=1e-9)
    fresh = RobustConfig(UNC, "cvar:0.95", samples=16, retune_mm=10.0, seed=robust.rescore_seed)
    designs, e16 = scenario_E(problem, fresh, [list(GENOMES[0])])
    s = score_design(designs[0], problem, robust, 16, robust.rescore_seed)
    assert designs[0].winding_mm > 0 and s.statistics["p95"] == pytest.approx(np.quantile(e16[0], 0.95), rel=1e-9)


def test_robust_runs_default_to_descents_only_unless_the_patience_is_given():
    """A robust run's polish has no kicks (robust.ROBUST_POLISH_PATIENCE), from the CLI as from
    ``robust_settings``; a given ``polish_patience`` stays, and a run without --robust keeps the default."""
    import argparse

    from cr_design.cli import optimize as cli_optimize
    from cr_design.optimize.robust import ROBUST_POLISH_PATIENCE, robust_settings

    assert robust_settings({})["polish_patience"] == ROBUST_POLISH_PATIENCE == 0
    assert robust_settings({"polish_patience": 7, "population": 6}) == {"polish_patience": 7, "population": 6}
    sub = argparse.ArgumentParser().add_subparsers(dest="command")
    cli_optimize.register(sub)
    parse = sub.choices["optimize"].parse_args
    _, robust = cli_optimize._build(parse(["--target", "circle", "--robust", "cvar:0.95"]))
    _, plain = cli_optimize._build(parse(["--target", "circle"]))
    assert robust.polish.patience == 0 and plain.polish.patience == OptimizerConfig().polish.patience > 0
