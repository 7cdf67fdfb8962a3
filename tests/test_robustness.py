"""``cr-design robustness`` (issue 24): its statistics against an independent plain Monte Carlo, the
closed forms (every robot nominal; E without gravity independent of the modulus; re-winding takes
out a winding offset), and one-line errors for bad input.

Costs (this machine, 2 cores shared): the Monte Carlo check about 20-30 s (256 + 320 robots in the
command, 256 cold solves in the test); every other test under 3 s (a few robots at resolution 2.5 mm,
or no solve at all).
"""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest

import cr_design as cr
from cr_design.cli import main
from cr_design.robustness import FrictionRange, Tolerances, Uncertainty
from cr_design.robustness.analysis import quantile_interval, statistics
from tests.conftest import DESIGNS

CIRCLE = DESIGNS / "table2_circle.json"


def _exit_code(argv: list[str]) -> int:
    """main's exit code, also for argparse's own errors (which exit through SystemExit)."""
    try:
        return main(argv)
    except SystemExit as exc:
        return int(exc.code)


def _run(capsys, *args) -> dict:
    assert main(["robustness", str(CIRCLE), "--target", "circle", "--no-progress", "--json", "-", *args]) == 0
    return json.loads(capsys.readouterr().out)


def test_done_when_statistics_agree_with_an_independent_monte_carlo(capsys):
    """The issue's command; its median and P95 against plain MC (numpy uniform draws, a cold
    ``cr_design.models.simulate`` per robot): the two 95 % order-statistic intervals overlap."""
    from cr_design.metrics import target_error
    from cr_design.models import simulate

    report = _run(capsys, "--samples", "256")
    st = report["statistics"]
    assert st["robots"] == 256 and st["converged"] == 256
    assert {s["name"] for s in report["sensitivity"]["indices"]} == {"d", "R", "E"}
    assert report["scenarios"]["samples"] == 256 and report["uncertainty"]["tolerances"]["d_mm"] == 0.3
    design = cr.load_design(CIRCLE)
    target = cr.make_target("circle", design.length_mm)
    rng = np.random.default_rng(12345)
    e = []
    for _ in range(256):  # the same distributions, written out here: d_n +-0.3, R +-0.2 mm, E +-10 %
        robot = replace(design, segments_mm=tuple(d + rng.uniform(-0.3, 0.3) for d in design.segments_mm),
                        discs=replace(design.discs, radius_mm=10.0 + rng.uniform(-0.2, 0.2)),
                        rod=replace(design.rod, youngs_modulus_MPa=26.0 * (1 + rng.uniform(-0.1, 0.1))))
        e.append(target_error(simulate(robot), target, 6).E_percent)
    e = np.sort(e)
    for p, key in ((0.5, "median"), (0.95, "p95")):
        lo, hi = quantile_interval(e, p)
        rlo, rhi = st[f"{key}_ci95"]
        assert rlo <= st[key] <= rhi
        assert lo <= rhi and rlo <= hi, f"{key}: report {st[key]:.3f} ({rlo:.3f}..{rhi:.3f}), MC {np.quantile(e, p):.3f} ({lo:.3f}..{hi:.3f})"
        assert abs(st[key] - np.quantile(e, p)) < 0.5  # % of L; the spread itself is about 2 %


@pytest.mark.parametrize("friction", [[], ["--friction-range", "0.2:0.2"]])
def test_exact_robots_are_all_nominal(capsys, friction):
    """Every tolerance zero and mu fixed: every statistic is the nominal E, no indices (and it says so)."""
    report = _run(capsys, "--samples", "4", "--tolerance", "d=0", "--resolution", "2.5", *friction)
    st, nominal = report["statistics"], report["nominal"]["E_percent"]
    for key in ("median", "p90", "p95", "cvar95", "worst", "mean"):
        assert st[key] == pytest.approx(nominal, abs=1e-9), key
    assert report["parameters"] == [] and report["sensitivity"]["indices"] == []
    assert "undefined" in report["sensitivity"]["note"]
    assert nominal > (8.0 if friction else 5.0)  # mu = 0.2 bends the circle less than mu = 0 (5.57 %)


@pytest.mark.parametrize("gravity", [False, True])
def test_modulus_matters_only_with_gravity(gravity):
    """NOTES.md: without gravity the shape does not depend on E, so its indices are ~0; with gravity
    (the rod's weight) they are not."""
    design = cr.load_design(CIRCLE)
    unc = Uncertainty(tolerances=Tolerances(radius_mm=0.2, modulus_fraction=0.3))
    report = cr.robustness_report(design, "circle", unc, samples=4, sensitivity_samples=16, resolution_mm=2.5,
                                  gravity=gravity)
    index = {s.name: s for s in report.sensitivities}
    assert index["R"].total_order > 0.05
    if gravity:
        assert index["E"].total_order > 1e-3
    else:
        assert abs(index["E"].total_order) < 1e-6 and abs(index["E"].first_order) < 1e-6


def test_retune_takes_out_a_winding_offset():
    """A robot whose winding is off by up to +-3 mm, re-wound within +-10 mm, is as good as the
    nominal robot re-wound (to the 0.5 mm grid), and much better than at the commanded winding."""
    design = cr.load_design(CIRCLE)
    unc = Uncertainty(tolerances=Tolerances(winding_offset_mm=3.0))
    plain = cr.robustness_report(design, "circle", unc, samples=8, sensitivity_samples=0, resolution_mm=2.5)
    tuned = cr.robustness_report(design, "circle", unc, samples=8, retune=10.0, sensitivity_samples=0, resolution_mm=2.5)
    assert tuned.nominal_E_percent < plain.nominal_E_percent  # the published circle is not at its best winding
    assert tuned.statistics.worst < tuned.nominal_E_percent + 0.2
    assert plain.statistics.worst > tuned.statistics.worst + 0.5
    assert np.all(np.abs(tuned.winding_mm - tuned.nominal_winding_mm) <= 0.5)  # each re-wound to within a step of the same w
    from cr_design.robustness.scenarios import draw, parameters, winding_map

    offsets = [winding_map(parameters(design, unc), u)[0] for u in draw(design, unc, 8, seed=0).unit]
    commanded = tuned.winding_mm - np.array(offsets)  # what the motor was told: on the 0.5 mm grid around 37 mm
    assert np.allclose((commanded - 37.0) / 0.5, np.round((commanded - 37.0) / 0.5), atol=1e-9)
    assert np.ptp(offsets) > 3.0 and np.all(np.abs(commanded - 37.0) <= 10.0)


def test_same_seed_same_robots_and_common_random_numbers():
    from cr_design.robustness.scenarios import draw, parameters, robots

    design = cr.load_design(CIRCLE)
    other = replace(design, segments_mm=(30.0, 30.0, 30.0, 30.0, 30.0, 30.0))
    unc = Uncertainty(FrictionRange(0.1, 0.3), Tolerances(segment_mm=0.3, radius_mm=0.2))
    a, b = draw(design, unc, 16, seed=3), draw(design, unc, 16, seed=3)
    assert np.array_equal(a.unit, b.unit) and not np.array_equal(a.unit, draw(design, unc, 16, seed=4).unit)
    mine, theirs = robots(design, unc, a), robots(other, unc, a)
    for r, s in zip(mine, theirs):  # the same deviations from each design's own nominal values
        assert np.allclose(np.subtract(r.segments_mm, design.segments_mm), np.subtract(s.segments_mm, other.segments_mm))
        assert r.discs.radius_mm == s.discs.radius_mm and r.tendon.friction_coefficient == s.tendon.friction_coefficient
    mus = [r.tendon.friction_coefficient for r in mine]
    assert 0.1 <= min(mus) and max(mus) <= 0.3 and np.ptp(mus) > 0.15
    assert [p.name for p in parameters(design, unc)] == ["mu", "d_1", "d_2", "d_3", "d_4", "d_5", "d_6", "R"]


def test_winding_map_and_discs_of_the_robot_as_built():
    from cr_design.robustness.scenarios import as_built, parameters

    design = replace(cr.load_design(CIRCLE), discs=replace(cr.load_design(CIRCLE).discs, rigid=True))
    unc = Uncertainty(tolerances=Tolerances(winding_offset_mm=2.0, winding_scale_fraction=0.1, thickness_mm=0.5,
                                            mass_fraction=0.5))
    params = parameters(design, unc)
    robot = as_built(design, params, np.array([1.0 if p.name in ("offset", "scale") else 0.0 for p in params]))
    assert robot.winding_mm == pytest.approx(2.0 + 1.1 * 37.0)  # offset + scale * w
    assert robot.discs.thickness_mm == pytest.approx(2.5) and robot.discs.mass_g == pytest.approx(0.15)
    assert robot.discs.rigid  # a property of the design, never sampled


def test_statistics_count_failures_and_leave_them_out():
    e = np.array([1.0, 2.0, np.nan, 3.0, np.nan] + [4.0] * 15)
    kinds = ("ok", "ok", "beyond reach", "ok", "solver failure") + ("ok",) * 15
    st = statistics(e, kinds)
    assert (st.robots, st.converged, st.beyond_reach, st.failed) == (20, 18, 1, 1)
    assert st.worst == 4.0 and st.cvar95 == 4.0 and st.median == 4.0
    assert statistics(np.arange(1.0, 101.0), ("ok",) * 100).cvar95 == pytest.approx(98.0)  # mean of 96..100
    lo, hi = quantile_interval(np.arange(1.0, 101.0), 0.5)
    assert lo < 50.5 < hi and hi - lo < 25


def test_uncertainty_file_round_trip_and_calibration(tmp_path):
    unc = Uncertainty(FrictionRange(0.1, 0.3), Tolerances(segment_mm=0.3, radius_mm=0.2, modulus_fraction=0.1))
    path = tmp_path / "u.json"
    path.write_text(json.dumps(unc.to_dict()))
    assert Uncertainty.load(path) == unc
    cal = {"schema_version": 1, "kind": "model_calibration", "friction_coefficient": 0.21,
           "friction_coefficient_ci95": [0.19, 0.23]}
    (tmp_path / "cal.json").write_text(json.dumps(cal))
    path.write_text(json.dumps({"schema_version": 1, "friction": {"calibration": "cal.json"}}))
    f = Uncertainty.load(path).friction
    assert (f.low, f.high, f.centre) == (0.19, 0.23, 0.21)


@pytest.mark.parametrize("args, message", [
    (["--friction-range", "0.3:0.2"], "--friction-range: friction: LO must be <= HI"),
    (["--friction-range", "0.1"], "--friction-range: expected LO:HI"),
    (["--friction-range", "0.1:1.5"], "must be in 0..1"),
    (["--tolerance", "d=-0.1"], "--tolerance: tolerance d: must be >= 0"),
    (["--tolerance", "E=1.5"], "tolerance E: must be in 0..1"),
    (["--tolerance", "q=1"], "--tolerance: expected KEY=VALUE with KEY one of d, R, E"),
    (["--tolerance", "d=x"], "--tolerance: d: expected a number"),
    (["--tolerance", "d=20"], "tolerance d: must leave every segment >= 1 mm"),
    (["--samples", "1"], "--samples: must be >= 2"),
    (["--sensitivity-samples", "12"], "--sensitivity-samples: must be 0 (none) or a power of 2"),
    (["--retune", "0"], "--retune must be a finite number > 0"),
    (["--sampling", "grid"], "--sampling: expected one of sobol, lhs"),
])
def test_bad_input_is_one_line_and_exit_2(capsys, args, message):
    assert _exit_code(["robustness", str(CIRCLE), "--target", "circle", *args]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1, err


@pytest.mark.parametrize("text, message", [
    ("{", "uncertainty"),
    ('{"schema_version": 2}', "schema_version must be 1"),
    ('{"schema_version": 1, "tolerances": {"d": 0.3}}', "tolerances: d: unknown field"),
    ('{"schema_version": 1, "tolerances": {"R_mm": -1}}', "tolerance R: must be >= 0"),
    ('{"schema_version": 1, "friction": {"low": 0.3}}', "friction: expected the fields low and high"),
    ('{"schema_version": 1, "friction": [0.1, 0.2]}', "friction: expected"),
    ('{"schema_version": 1, "seed": 3}', "seed: unknown field"),
])
def test_malformed_uncertainty_file_is_one_line_and_exit_2(tmp_path, capsys, text, message):
    path = tmp_path / "u.json"
    path.write_text(text)
    assert main(["robustness", str(CIRCLE), "--target", "circle", "--uncertainty", str(path)]) == 2
    err = capsys.readouterr().err
    assert message in err and str(path) in err and err.count("\n") == 1, err


def test_table_and_figure(tmp_path, capsys):
    png = tmp_path / "r.png"
    assert main(["robustness", str(CIRCLE), "--target", "circle", "--samples", "8", "--sensitivity-samples", "8",
                 "--tolerance", "R=0.2,d=0.3", "--resolution", "2.5", "--plot", str(png), "--no-progress"]) == 0
    out = capsys.readouterr().out
    assert "median" in out and "P95" in out and "sensitivity" in out and "R +-0.2 mm" in out
    assert png.stat().st_size > 10_000
