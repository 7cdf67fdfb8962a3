"""The sim-to-real study's re-winding: wound up, or wound past the winding and released to it."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from cr_design.design import Tendon
from cr_design.io import load_design
from cr_design.models import ReducedModel
from cr_design.shape_measures import centreline_distance
from cr_design.studies.sim_to_real.rewind import rewind
from cr_design.targets import make_target
from tests.conftest import DESIGNS


def test_release_approach_is_chosen_where_it_fits_better_and_the_path_reproduces_it():
    """The lemniscate curls toward its tip: with friction its release branch (tension growing toward
    the tip) fits better than winding up. Whatever rewind chose, winding 0 -> top -> w in other
    steps (as the prototype does) reproduces its shape."""
    design = replace(load_design(DESIGNS / "table2_lemniscate.json"), tendon=Tendon(friction_coefficient=0.25))
    design = replace(design, discs=replace(design.discs, rigid=True))
    target = make_target("lemniscate", design.length_mm)
    grid = np.arange(40.0, 90.0, 2.0)
    wound, e_wind, _, top_wind = rewind(design, target, 6, grid, tops=0)
    chosen, e, shape, top = rewind(design, target, 6, grid)
    assert top_wind is None and top is not None and top > chosen.winding_mm
    assert e < e_wind - 1.0
    path = np.concatenate([np.arange(0.0, top + 1e-9, 3.0), [top], np.arange(top, chosen.winding_mm - 1e-9, -2.5),
                           [chosen.winding_mm]])
    replay = ReducedModel().sweep(design.with_winding(0.0), path)[-1]
    assert replay.converged and replay.info["direction"] == "release"
    assert float(np.max(centreline_distance(replay, shape)[1])) < 1e-6 * design.length_mm


def test_a_path_that_fails_at_an_end_of_the_interval_is_not_chosen():
    """Near its reach a design's best release path can fail at a slightly larger mu: scored over the
    calibration's interval, rewind keeps away from it."""
    design = load_design(DESIGNS / "table4_b03.json")
    design = replace(design, segments_mm=(15.0, 50.0, 40.0, 30.0, 15.0), tendon=Tendon(friction_coefficient=0.2296),
                     discs=replace(design.discs, rigid=True))
    target = make_target("inchworm:b=0.3", design.length_mm)
    grid = np.arange(56.0, 69.0, 1.0)
    _, _, _, top = rewind(design, target, 6, grid)
    _, e_robust, shape, top_robust = rewind(design, target, 6, grid, mus=(0.2167, 0.2425))
    assert top == 68.0 and (top_robust is None or top_robust < 68.0)
    hi = replace(design, tendon=Tendon(friction_coefficient=0.2425)).with_winding(0.0)
    assert not ReducedModel().sweep(hi, np.arange(1.0, 69.0))[-1].converged  # 68 mm is past the reach at mu = 0.2425
    assert shape.converged and np.isfinite(e_robust)


def test_a_design_the_prototype_cannot_reach_measures_inf_and_the_study_goes_on():
    """The certified optimum of inchworm b = 0.3 (frictionless) wound to its 78 mm is past what its
    prototype (friction, rigid 3 mm discs) reaches: its measured E is inf with no points, not an
    error that ends the whole reproduction; a winding it reaches measures a finite E."""
    import math

    from cr_design.hardware.synthetic_prototype import Prototype, TruthSettings
    from cr_design.io import data_path
    from cr_design.optimize import study_problem
    from cr_design.reading import read_json
    from cr_design.studies.sim_to_real.measurement import measured_E
    from cr_design.studies.sim_to_real.study import MU_RANGE

    o = read_json(data_path("grid_optima.json"), "grid_optima.json")["optima"]["table4_b03"]
    problem = study_problem(o["study"], o["target"])
    design = problem.base_design([problem.d_grid.index_of(v) for v in o["segments_mm"]]).with_winding(o["winding_mm"])
    proto = Prototype(design, TruthSettings(friction_coefficient=float(np.mean(MU_RANGE)), seed=8))
    target = make_target(o["target"], design.length_mm)
    e, pts = measured_E(proto, design.winding_mm, target, 6)
    assert e == math.inf and pts.shape == (0, 2)
    e, pts = measured_E(proto, 0.5 * design.winding_mm, target, 6)
    assert math.isfinite(e) and pts.shape == (6, 2)


@pytest.fixture(scope="module")
def quick_study(tmp_path_factory):
    """The study's quick run (the circle), structural differences on by default: (StudyOutput, folder)."""
    from cr_design.studies.sim_to_real import run

    out = tmp_path_factory.mktemp("sim_to_real")
    return run(out, quick=True), out


def test_quick_study_runs_with_the_structural_differences_on(quick_study):
    import json
    import math

    from cr_design.hardware.synthetic_prototype import STRUCTURAL
    from cr_design.studies.sim_to_real.study import prototype

    result, out = quick_study
    assert result.data["structural"] is True and any("Structural differences of the truth on" in n for n in result.notes)
    assert prototype(load_design(DESIGNS / "table2_circle.json"), 0.2, 0, True).settings.guide_friction_spread == \
        STRUCTURAL["guide_friction_spread"]
    assert not prototype(load_design(DESIGNS / "table2_circle.json"), 0.2, 0, False).settings.structural
    row = json.loads((out / "tables" / "sim_to_real_robust.json").read_text())
    assert len(row["rows"]) == 1
    circle = result.data["targets"]["circle"]
    assert math.isfinite(circle["E_meas_robust"]) and 0 < circle["E_sim_robust_median"] <= circle["E_sim_robust_p95"]
    assert circle["E_meas_robust"] < 0.5 * circle["E_meas_frictionless"]


def test_the_truth_stays_hidden_from_the_designs_and_the_calibration(quick_study):
    """The written designs are the drawings (nominal d_n and R, the calibrated mu, an inextensible
    tendon), and neither they nor the calibration name a structural difference or its drawn values."""
    from cr_design.calibration import ModelCalibration
    from cr_design.hardware.synthetic_prototype import STRUCTURAL, TruthSettings, structure
    from cr_design.studies.sim_to_real.study import certified

    result, out = quick_study
    drawing = certified("table2_circle")
    truth = structure(drawing, TruthSettings(seed=0, **STRUCTURAL))
    hidden = [*truth["hole_friction_factors"].values(), truth["tendon_stiffness_N_mm"], *truth["disc_clearance_mm"]]
    cal = ModelCalibration.load(out / "sim_to_real_calibration.json")
    files = [*(out / "designs").glob("*.json"), out / "sim_to_real_calibration.json"]
    assert len(files) == 3
    for path in files:
        text = path.read_text()
        assert not any(word in text for word in ("spring", "guide_friction", "clearance", "stiffness")), path
        assert not any(repr(v)[:8] in text for v in hidden), path
    for path in (out / "designs").glob("*.json"):
        design = load_design(path)
        # nominal, not as built: the drawing's L and R, every d_n on the study's 5 mm grid (a re-design
        # may move them; a tolerance would put them off the grid)
        assert sum(design.segments_mm) == sum(drawing.segments_mm) and design.discs.radius_mm == drawing.discs.radius_mm
        assert all(v % 5.0 == 0.0 for v in design.segments_mm), design.segments_mm
        assert design.tendon.friction_coefficient == cal.friction_coefficient != result.data["mu_true"]
