"""Design problems, study presets and optimizer settings: values, derived sizes, bad inputs."""

from __future__ import annotations

import json

import numpy as np
import pytest

from cr_design.errors import InputError
from cr_design.optimize import DesignProblem, FitnessConfig, Grid, MultiTargetProblem, OptimizerConfig, study_problem
from cr_design.optimize.problem import problem_from_dict


@pytest.mark.parametrize("study,n,m,length,d,w,crossings,free", [
    ("plain", 6, 6, 180, (5, 90, 5), (1, 125, 1), (), 0),
    ("penetration-1", 6, 9, 180, (5, 50, 5), (1, 75, 1), "free", 1),
    ("penetration-2", 5, 6, 150, (5, 50, 5), (1, 75, 1), (2, 4), 0),
])
def test_study_presets_match_the_paper(study, n, m, length, d, w, crossings, free):
    p = study_problem(study, "circle")
    assert (p.n_segments, p.points, p.length_mm) == (n, m, length)
    assert (p.d_grid.minimum, p.d_grid.maximum, p.d_grid.step) == d
    assert (p.w_grid.minimum, p.w_grid.maximum, p.w_grid.step) == w
    assert p.crossings == crossings and p.n_free_crossings == free
    assert p.study == study
    # sum of the d genes that gives L exactly
    assert n * d[0] + p.d_index_sum * d[2] == length


@pytest.mark.parametrize("design_name,study", [("table2_lemniscate", "plain"), ("table3_hf", "penetration-1"),
                                               ("table4_b03", "penetration-2")])
def test_published_designs_lie_on_their_study_grid(design_name, study):
    from cr_design.io import data_path, load_design
    from cr_design.reading import read_json

    d = load_design(data_path("designs", f"{design_name}.json"))
    entry = next(e for e in read_json(data_path("published.json"))["designs"] if e["design"] == design_name)
    p = study_problem(study, entry["target"])
    k = [p.d_grid.index_of(v) for v in d.segments_mm]
    assert sum(k) == p.d_index_sum
    base = p.base_design(k, list(d.crossings))
    wi = p.w_grid.index_of(entry["winding_paper_mm"])  # the paper's w is on the w grid
    assert p.winding_mm(base, p.w_grid.value(wi)) == pytest.approx(d.winding_mm, abs=1e-3)


def test_winding_scales():
    p = study_problem("penetration-2", "inchworm:b=0.3")
    base = p.base_design([6, 1, 8, 7, 3], [])
    assert p.winding_mm(base, 40.0) == pytest.approx(40.0 * base.tendon_length_mm / 150.0)
    q = study_problem("penetration-2", "inchworm:b=0.3", winding_scale="tendon")
    assert q.winding_mm(base, 40.0) == 40.0


@pytest.mark.parametrize("kwargs,match", [
    (dict(n_segments=0), "n_segments"),
    (dict(points=0), "points"),
    (dict(length_mm=181.0), "cannot sum to L"),
    (dict(length_mm=600.0), "cannot sum to L"),
    (dict(n_segments=37), "cannot sum to L"),  # 37 x 5 mm > 180 mm
    (dict(d_grid=Grid(7, 91, 7)), "cannot sum to L"),  # 6 x 7 + 7 k = 180 has no integer k
    (dict(crossings=(0,)), r"outside 1\.\.6"),
    (dict(crossings=(7,)), r"outside 1\.\.6"),
    (dict(crossings=(2, 2)), "duplicate"),
    (dict(crossings="some"), "crossings"),
    (dict(crossings="free", free_crossings=7), "free_crossings"),
    (dict(w_grid=Grid(1, 200, 1)), "w_grid: maximum must be < L"),
    (dict(radius_mm=1.0), "radius_mm"),
    (dict(winding_scale="x"), "winding_scale"),
    (dict(colour="red"), "unknown setting"),
])
def test_bad_problem_settings(kwargs, match):
    with pytest.raises(InputError, match=match):
        study_problem("plain", "circle", **kwargs)


@pytest.mark.parametrize("grid,match", [((0, 10, 1), "minimum"), ((5, 4, 1), "maximum"), ((5, 10, 0), "step"),
                                        ((5, 10, 2), "integer")])
def test_bad_grids(grid, match):
    with pytest.raises(InputError, match=match):
        Grid(*grid, name="d_grid")


@pytest.mark.parametrize("study,target,match", [("plains", "circle", "unknown study"),
                                                ("plain", "circel", "circel"), ("plain", [], "at least one")])
def test_unknown_study_or_target(study, target, match):
    with pytest.raises(InputError, match=match):
        study_problem(study, target)


@pytest.mark.parametrize("kwargs,match", [
    (dict(population=1), "population"), (dict(generations=0), "generations"), (dict(budget_s=0), "budget_s"),
    (dict(budget_s=-3.0), "budget_s"), (dict(variant="both"), "variant"), (dict(workers=0), "workers"),
    (dict(elite=30), "elite"), (dict(mutation_rate=1.5), "mutation_rate"),
])
def test_bad_config(kwargs, match):
    with pytest.raises(InputError, match=match):
        OptimizerConfig.from_settings(**kwargs)


@pytest.mark.parametrize("problem", [
    study_problem("plain", "clothoid"),
    study_problem("penetration-1", "sine", radius_mm=12.0),
    study_problem("penetration-2", ["inchworm:b=0.912", "inchworm:b=0.3"], monotone=True, objective="max"),
])
def test_problem_round_trip(problem):
    obj = json.loads(json.dumps(problem.to_dict()))
    back = problem_from_dict(obj)
    assert back == problem
    assert type(back) is type(problem)


def test_multi_target_problem():
    p = study_problem("penetration-2", ["inchworm:b=0.912", "inchworm:b=0.606", "inchworm:b=0.3"], monotone=True)
    assert isinstance(p, MultiTargetProblem) and p.targets[1] == "inchworm:b=0.606"
    assert p.monotone and p.objective == "sum"
    single = study_problem("penetration-2", "inchworm:b=0.606")
    assert isinstance(single, DesignProblem) and single.targets == ("inchworm:b=0.606",)
    with pytest.raises(InputError, match="objective"):
        study_problem("penetration-2", ["circle", "sine"], objective="mean")


def test_segments_and_design_from_genes():
    p = study_problem("penetration-1", "sine")
    d = p.base_design(np.array([8, 1, 3, 9, 5, 4]), [4])
    assert d.segments_mm == (45.0, 10.0, 20.0, 50.0, 30.0, 25.0) and d.crossings == (4,)
    assert d.length_mm == 180.0 and d.discs.radius_mm == 10.0


@pytest.mark.parametrize("n,batched,variant", [(1, True, "w-sweep"), (3, True, "w-sweep"), (1, False, "w-gene"),
                                               (3, False, "w-sweep")])
def test_auto_variant(n, batched, variant):
    assert OptimizerConfig().resolved(n, batched).fitness.variant == variant
    assert FitnessConfig(variant="w-gene").resolved(1, True).variant == "w-gene"


def test_upto_crossings_decode_unused_genes():
    p = study_problem("penetration-1", "hf", crossings="upto", free_crossings=2)
    assert p.n_free_crossings == 2 and p.optional_crossings
    assert p.crossings_of([0, 4]) == (4,) and p.crossings_of([0, 0]) == () and p.crossings_of([5, 2]) == (2, 5)
    assert p.base_design([6] * 6, [0, 3]).crossings == (3,)
    assert not study_problem("penetration-1", "hf").optional_crossings
    with pytest.raises(InputError, match="crossings: expected 'none', 'free', 'upto'"):
        study_problem("penetration-1", "hf", crossings="some")


@pytest.mark.parametrize("study", ["plain", "penetration-1", "penetration-2"])
def test_windings_of_a_whole_grid_are_the_single_windings(study):
    p = study_problem(study, "circle")
    for k in ([0] * p.n_segments, list(range(p.n_segments))):
        d = p.base_design(k, list(range(1, p.n_free_crossings + 1)))
        assert p.windings_mm(d, p.w_grid.values).tolist() == [p.winding_mm(d, v) for v in p.w_grid.values]
