"""cr_design.optimize.exhaustive and ``cr-design exhaustive``: every grid point, the certified optimum."""

from __future__ import annotations

import json

import numpy as np
import pytest

from cr_design.cli import main
from cr_design.errors import InputError
from cr_design.optimize import FitnessConfig, study_problem
from cr_design.optimize import exhaustive as ex
from cr_design.optimize.fitness import Evaluator
from cr_design.optimize.grid import Grid

SMALL = dict(d_grid=Grid(10, 50, 10, "d_grid"), w_grid=Grid(5, 75, 10, "w_grid"))
SMALL_ARGS = ["--study", "penetration-2", "--target", "inchworm:b=0.606", "--d-grid", "10:50:10", "--w-grid", "5:75:10"]


@pytest.fixture(scope="module")
def small():
    problem = study_problem("penetration-2", "inchworm:b=0.606", **SMALL)
    results = [ex.evaluate_unit(problem, u) for u in ex.units(problem, chunk=150)]
    return problem, results


def test_compositions_are_every_segmentation():
    ks = ex.compositions(4, 3, 2)
    assert len(ks) == len(set(ks)) == 6  # (0,2,2) (1,1,2) (1,2,1) (2,0,2) (2,1,1) (2,2,0)
    assert all(sum(k) == 4 and max(k) <= 2 for k in ks)
    assert list(ks) == sorted(ks)


def test_every_grid_point_is_evaluated(small):
    problem, results = small
    evaluated, failed, best = ex.merge(results)
    assert evaluated == ex.grid_size(problem) == len(ex.compositions(10, 5, 4)) * 8
    assert 0 <= failed < evaluated
    assert [p.z_mm2 for p in best] == sorted(p.z_mm2 for p in best)


def test_the_best_points_have_the_ga_fitness(small):
    """z of each of the ten best points equals the GA's w-gene fitness of that genome (a cold
    single-design solve), and no sampled grid point is better than the optimum."""
    problem, results = small
    best = ex.merge(results)[2]
    ev = Evaluator(problem, FitnessConfig(variant="w-gene"))
    for p in best:
        assert ev(p.k + (p.w_index,)).z_mm2 == pytest.approx(p.z_mm2, rel=1e-7, abs=1e-9)
    ks = ex.compositions(problem.d_index_sum, problem.n_segments, problem.d_grid.size - 1)
    rng = np.random.default_rng(0)
    for i in rng.choice(len(ks), 8, replace=False):
        assert ev(ks[i] + (int(rng.integers(problem.w_grid.size)),)).z_mm2 >= best[0].z_mm2


def test_free_crossings_enumerate_every_placement():
    problem = study_problem("penetration-1", "sine")
    assert ex.crossing_choices(problem) == [(j,) for j in range(1, 7)]
    with pytest.raises(InputError, match="upto"):
        ex.crossing_choices(study_problem("penetration-1", "sine", crossings="upto", free_crossings=2))


def test_cli_writes_the_optimum_and_resumes(tmp_path, capsys):
    out = tmp_path / "ex"
    assert main(["exhaustive", *SMALL_ARGS, "--workers", "1", "--chunk", "150", "--no-progress", "--out", str(out)]) == 0
    report = json.loads((out / "report.json").read_text())
    design = json.loads((out / "design.json").read_text())
    assert report["evaluated"] == report["grid_points"] == len(ex.compositions(10, 5, 4)) * 8
    assert report["E_recomputed_percent"] == pytest.approx(report["E_percent"], rel=5e-4)
    assert len(report["best"]) == 10 and report["best"][0]["z_mm2"] == report["z_mm2"]
    assert design["segments_mm"] == report["best"][0]["segments_mm"]
    assert (out / "shape.png").stat().st_size > 0
    units = sorted((out / "units").iterdir())
    assert len(units) == report["units"] >= 2
    units[0].unlink()  # as if the run had been killed before its first unit finished
    (out / "report.json").unlink()
    capsys.readouterr()
    assert main(["exhaustive", "--resume", str(out), "--no-progress", "--workers", "1"]) == 0
    again = json.loads((out / "report.json").read_text())
    assert again["units_run"] == 1
    assert again["z_mm2"] == report["z_mm2"] and again["evaluated"] == report["evaluated"]


def test_in_one_process_each_unit_is_written_before_the_next_starts(tmp_path, monkeypatch):
    """With --workers 1 the run writes each unit as it is done (the bar moves; a killed run resumes
    from it), not all of them at the end."""
    out = tmp_path / "ex"
    written_before = []
    real = ex.evaluate_unit

    def spy(problem, unit):
        written_before.append(len(list((out / "units").iterdir())))
        return real(problem, unit)

    monkeypatch.setattr(ex, "evaluate_unit", spy)
    assert main(["exhaustive", *SMALL_ARGS, "--workers", "1", "--chunk", "150", "--no-progress", "--out", str(out)]) == 0
    assert len(written_before) >= 2 and written_before == list(range(len(written_before)))


@pytest.mark.parametrize("argv,field", [
    (["exhaustive", "--study", "plain"], "--target"),
    (["exhaustive", "--target", "sine", "--study", "penetration-1", "--crossings", "upto:2"], "--crossings"),
    (["exhaustive", "--target", "circle", "--study", "nope"], "--study"),
    (["exhaustive", "--resume", "/nonexistent/cr-design-run"], "--resume"),
    (["exhaustive", "--target", "circle", "--study", "plain", "--friction", "1.5"], "--friction"),
    (["exhaustive", "--target", "circle", "--study", "plain", "--friction", "0.2", "--direction", "up"], "--direction"),
    (["exhaustive", "--target", "circle", "--study", "plain", "--direction", "release"], "--direction"),
])
def test_cli_bad_input_is_one_line(argv, field, tmp_path, capsys):
    assert main([*argv, "--out", str(tmp_path / "o")] if "--resume" not in argv else argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and field in err[0]


def test_cli_keeps_an_existing_folder(tmp_path, capsys):
    (tmp_path / "keep.txt").write_text("x")
    assert main(["exhaustive", *SMALL_ARGS, "--out", str(tmp_path)]) == 2
    assert (tmp_path / "keep.txt").read_text() == "x"
