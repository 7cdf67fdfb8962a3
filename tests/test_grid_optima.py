"""data/grid_optima.json: every certified grid optimum is a design of its study's grid, and its E
recomputes with an independent cold solve of the single-design reduced model."""

from __future__ import annotations

import pytest

from cr_design.io import data_path, load_design
from cr_design.metrics import target_error
from cr_design.models import ReducedConfig, ReducedModel
from cr_design.optimize import study_problem
from cr_design.reading import read_json
from cr_design.targets import make_target

OPTIMA = read_json(data_path("grid_optima.json"), "grid_optima.json")["optima"]
PUBLISHED = {d["design"]: d for d in read_json(data_path("published.json"), "published.json")["designs"]}


def test_every_published_problem_has_its_certified_optimum_and_command():
    assert set(OPTIMA) == set(PUBLISHED)  # all nine paper problems
    for key, entry in OPTIMA.items():
        assert (entry["target"], entry["study"]) == (PUBLISHED[key]["target"], PUBLISHED[key]["study"])
        assert entry["command"].startswith(f"cr-design exhaustive --target {entry['target']} --study {entry['study']}")
        assert entry["failed"] >= 0 and entry["evaluated"] > 100_000


@pytest.mark.parametrize("key", sorted(OPTIMA))
def test_the_optimum_is_on_the_grid_and_its_E_recomputes(key):
    entry = OPTIMA[key]
    problem = study_problem(entry["study"], entry["target"])
    d = problem.base_design([problem.d_grid.index_of(v) for v in entry["segments_mm"]],
                            [] if problem.crossings != "free" else entry["crossings"])
    if problem.crossings != "free":
        assert tuple(entry["crossings"]) == d.crossings
    assert sum(entry["segments_mm"]) == pytest.approx(problem.length_mm)
    assert problem.w_grid.minimum <= entry["w_grid_value"] <= problem.w_grid.maximum
    assert entry["winding_mm"] == pytest.approx(problem.winding_mm(d, entry["w_grid_value"]), rel=1e-12)
    shape = ReducedModel(ReducedConfig(warm_start=False)).solve(d.with_winding(entry["winding_mm"]))
    assert shape.converged, shape.message
    err = target_error(shape, make_target(entry["target"], problem.length_mm), problem.points)
    assert err.E_percent == pytest.approx(entry["E_percent"], rel=5e-4)  # the 0.05 %


FRICTION_OPTIMA = read_json(data_path("grid_optima.json"), "grid_optima.json").get("friction_optima", {})


@pytest.mark.parametrize("key", sorted(FRICTION_OPTIMA))
def test_a_friction_optimum_recomputes_by_a_cold_single_design_friction_solve(key):
    entry = FRICTION_OPTIMA[key]
    hardware = {}
    if "base_design" in entry:  # the rod, discs and tendon of a design file (exhaustive --base-design)
        base = load_design(data_path(entry["base_design"]))
        hardware = {"rod": base.rod, "disc_template": base.discs, "tendon": base.tendon,
                    "radius_mm": base.discs.radius_mm}
    problem = study_problem(entry["study"], entry["target"], friction_coefficient=entry["friction_coefficient"],
                            direction=entry["direction"], **hardware)
    d = problem.base_design([problem.d_grid.index_of(v) for v in entry["segments_mm"]],
                            [] if problem.crossings != "free" else entry["crossings"])
    assert d.tendon.friction_coefficient == entry["friction_coefficient"]
    assert entry["discs"] == (f"rigid {d.discs.thickness_mm:g} mm" if d.discs.rigid else "thin")
    assert entry["evaluated"] > 100_000 and entry["failed"] >= 0
    shape = ReducedModel(ReducedConfig(warm_start=False)).solve(d.with_winding(entry["winding_mm"]),
                                                                direction=entry["direction"])
    assert shape.converged, shape.message
    err = target_error(shape, make_target(entry["target"], problem.length_mm), problem.points)
    assert err.E_percent == pytest.approx(entry["E_percent"], rel=1e-6)
