"""Stated size limits (segments, stations, sweeps, GA budget), the large-topology fast path,
the failed-solve penalty and exit codes of results that rest on a failed solve."""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest

from cr_design.cli import main
from cr_design.design import MAX_SEGMENTS, MIN_SEGMENT_MM, Design
from cr_design.errors import InputError
from cr_design.models import ReducedConfig, ReducedModel
from cr_design.models.reduced.grid import MAX_STATIONS
from cr_design.optimize import FitnessConfig, OptimizerConfig, study_problem
from cr_design.optimize.config import MAX_EVALUATIONS
from cr_design.optimize.fitness import Evaluator, failed_solve_penalty_z


def test_segment_count_and_length_limits():
    Design(segments_mm=(4.0,) * MAX_SEGMENTS)
    with pytest.raises(InputError, match=f"segments_mm: expected 1 to {MAX_SEGMENTS} segments, got {MAX_SEGMENTS + 1}"):
        Design(segments_mm=(4.0,) * (MAX_SEGMENTS + 1))
    with pytest.raises(InputError, match=r"segments_mm\[1\]: must be >= 1 mm"):
        Design(segments_mm=(50.0, MIN_SEGMENT_MM / 2))


def test_station_limit_names_the_resolution_and_a_spacing_that_fits():
    d = Design(segments_mm=(100.0,) * 6)  # L = 600 mm: 481 stations at 1.25 mm
    with pytest.raises(InputError, match=r"resolution_mm \(--resolution\): .* needs 481 stations") as exc:
        ReducedModel().solve(d.with_winding(10.0))
    spacing = float(str(exc.value).split("a spacing of ")[-1].split(" mm")[0])
    shape = ReducedModel(ReducedConfig(resolution_mm=spacing)).solve(d.with_winding(10.0))
    assert shape.converged and shape.info["stations"] <= MAX_STATIONS


@pytest.mark.parametrize("argv,words", [
    (["simulate", "{big}"], "needs 481 stations"),
    (["simulate", "{circle}", "--sweep", "0:60:0.01"], "at most 1000 windings"),
    (["simulate", "{circle}", "--sweep", "0:60:0.5", "--model", "exudyn"], "at most 100 windings"),
    (["optimize", "--target", "circle", "--population", "10000", "--generations", "1000"], "population x generations"),
    (["optimize", "--target", "circle", "--segments", "51", "--length", "255", "--d-grid", "5:5:5"], "at most 50"),
    (["optimize", "--target", "circle", "--points", "5000"], "points (M): at most 1000"),
    (["optimize", "--target", "circle", "--w-grid", "0.01:170:0.01"], "w_grid: at most 2000 values"),
])
def test_absurd_sizes_get_one_line_and_exit_2(argv, words, tmp_path, capsys):
    big = tmp_path / "big.json"
    big.write_text(json.dumps({"segments_mm": [100] * 6, "winding_mm": 10}))
    from tests.conftest import DESIGNS

    argv = [a.format(big=big, circle=DESIGNS / "table2_circle.json") for a in argv]
    argv += ["--out", str(tmp_path / "o")] if argv[0] == "optimize" else []
    try:
        code = main(argv)
    except SystemExit as exc:  # argparse's usage errors
        code = exc.code
    assert code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and words in err, err


def test_optimizer_budget_limit():
    OptimizerConfig.from_settings(population=1000, generations=MAX_EVALUATIONS // 1000)
    with pytest.raises(InputError, match="population x generations"):
        OptimizerConfig.from_settings(population=1000, generations=MAX_EVALUATIONS // 1000 + 1)


def test_fifty_segments_solve_with_the_numerical_jacobian():
    """A topology above the symbolic-Jacobian bound (forward differences) converges to a valid equilibrium."""
    from cr_design.models.reduced import shooting
    from cr_design.models.reduced.problem import Prepared as _Problem

    d = Design(segments_mm=(4.0,) * 50, crossings=(10, 30), winding_mm=20.0)
    prob = _Problem(d, ReducedConfig())
    resid, jac, _ = prob.comp.shooting()
    assert jac.__class__.__name__ == "ForwardDifferenceJacobian"
    sh = ReducedModel().solve(d)
    assert sh.converged, sh.message
    path = float(np.linalg.norm(np.diff(sh.tendon_xy_mm, axis=0), axis=1).sum())
    assert path == pytest.approx(d.tendon_length_mm - 20.0, abs=1e-6 * d.length_mm)
    assert sh.tension_N > 0
    assert prob.topology.n_vertices * 0 + len(shooting.vertex_rows(prob.topology)) == 53


def test_numerical_jacobian_matches_the_symbolic_one():
    from cr_design.models.reduced import shooting
    from cr_design.models.reduced.codegen import ForwardDifferenceJacobian
    from cr_design.models.reduced.problem import Prepared as _Problem

    d = Design(segments_mm=(30.0, 40.0, 50.0), crossings=(2,), winding_mm=15.0)
    prob = _Problem(d, ReducedConfig(resolution_mm=5.0))
    resid, jac, _ = shooting.build(prob.topology, prob.comp.readout)
    assert jac is not None
    sh = ReducedModel(ReducedConfig(resolution_mm=5.0)).solve(d)
    z = shooting.start_from_vertices(sh.info["theta_rad"][1], sh.tension_N / prob.force_scale, prob.radius,
                                     sh.tendon_xy_mm / prob.L)
    exact = np.asarray(jac(z, prob.pd, prob.pw))
    fd = ForwardDifferenceJacobian(lambda *a: np.asarray(resid(*a)).ravel())(z, prob.pd, prob.pw)
    assert np.allclose(fd, exact, atol=1e-5 * np.abs(exact).max())


@pytest.mark.parametrize("length,points", [(180.0, 6), (150.0, 9), (2.0, 1), (1000.0, 50)])
def test_penalty_is_worse_than_any_converged_shape(length, points):
    """The largest z two curves of length L from the clamp can have: every point diametrically opposite."""
    s = length * np.arange(1, points + 1) / (points + 1)
    z_worst = float(np.sum((2 * s) ** 2))
    assert failed_solve_penalty_z(length, points) > z_worst
    assert failed_solve_penalty_z(length, points, 1.0) == failed_solve_penalty_z(length, points)
    assert failed_solve_penalty_z(length, points, 1e30) == 1e30


def test_evaluator_penalizes_a_failed_pose_with_the_scaled_penalty():
    problem = study_problem("plain", "circle")
    ev = Evaluator(problem, FitnessConfig())
    failed = replace(ReducedModel().solve(Design(segments_mm=(30.0,) * 6)), converged=False)
    assert ev._pose_z(failed)[0] == 4 * 6 * 180.0**2


def test_optimize_exits_1_when_the_best_design_does_not_solve(tmp_path, capsys, monkeypatch):
    import cr_design.models as models

    real = models.simulate

    def failing(design, model="reduced", **kw):
        return replace(real(design, model, **kw), converged=False, message="forced failure (test)")

    monkeypatch.setattr(models, "simulate", failing)
    code = main(["optimize", "--target", "circle", "--study", "plain", "--out", str(tmp_path / "run"),
                 "--generations", "1", "--population", "4", "--workers", "1", "--no-progress"])
    err = capsys.readouterr().err
    assert code == 1
    assert "does not solve at pose 1 (circle" in err and "forced failure (test)" in err
    assert json.loads((tmp_path / "run" / "report.json").read_text())["E_percent"] is None
