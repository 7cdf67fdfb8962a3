"""The Exudyn model reports failures instead of returning them as success, each message beginning
with its kind; it judges no distance to the reduced shape (``verify`` does); its options are
validated; the slack/taut logic of the tendons; ``simulate --model exudyn``."""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest

from cr_design.cli import main
from cr_design.errors import InputError
from cr_design.io import load_design
from cr_design.models import get_model
from cr_design.models.exudyn.model import ExudynConfig, ExudynModel
from cr_design.failures import failure_kind
from cr_design.verify import compare_shapes
from tests.conftest import DESIGNS


@pytest.mark.parametrize("name", ["table2_circle", "table3_sine", "table4_b0606"])
def test_a_blind_single_load_step_is_reported_as_not_converged(name):
    d = load_design(DESIGNS / f"{name}.json")
    shape = ExudynModel(start="straight", first_load_step=1.0, load_steps=1).solve(d)
    assert not shape.converged
    assert shape.message.startswith("solver failure: not converged")
    assert failure_kind(shape) == "solver failure"
    assert shape.tension_N == 0.0 and shape.iterations > 0
    assert shape.x_mm.shape == shape.s_mm.shape and np.all(np.isfinite(shape.xy_mm))


def test_an_equilibrium_far_from_the_given_shape_is_reported_with_its_distance_not_rejected():
    """Given the shape of another winding, the Exudyn model still finds the equilibrium at this
    winding and reports it as converged; the distance to the given shape and both potential
    energies are noted in info (the verdict on them is verify's)."""
    d = load_design(DESIGNS / "table2_lemniscate.json")
    model = ExudynModel()
    wrong = model.reduced_shape(d.with_winding(d.winding_mm / 3))
    shape = model.solve(d, initial=wrong)
    assert shape.converged, shape.message
    assert shape.info["distance_to_reference_percent"] > 10.0
    assert shape.info["energy_Nmm"] > shape.info["reference_energy_Nmm"]  # the wound rod stores more energy
    right = model.solve(d)
    assert right.converged and compare_shapes(right, shape).max_distance_percent < 0.01
    assert right.info["distance_to_reference_percent"] < 0.1


def test_without_a_reference_it_ramps_from_the_straight_rod():
    d = load_design(DESIGNS / "table2_clothoid.json")
    good = ExudynModel().solve(d)
    failed_reference = replace(good, converged=False, message="pretend failure")
    cold = ExudynModel().solve(d, initial=failed_reference)
    assert cold.converged and cold.info["start"] == "straight" and cold.info["reference"] == "none"
    assert cold.info["load_steps"] > good.info["load_steps"]
    assert compare_shapes(good, cold).max_distance_percent < 1e-4


def test_straight_at_zero_winding_and_gravity_makes_the_upper_tendon_taut():
    """At w = 0 without gravity nothing pulls; with gravity the rod sags toward -y, which would
    stretch the +y tendon: the active set picks it up (as the reduced model does)."""
    d = load_design(DESIGNS / "table2_circle.json").with_winding(0.0)
    free = ExudynModel().solve(d)
    assert free.converged and free.tension_N == 0.0 and free.antagonist_tension_N == 0.0
    np.testing.assert_allclose(free.y_mm, 0.0, atol=1e-9)
    model = ExudynModel(gravity=True)
    reduced = model.reduced_shape(d)
    sag = model.solve(d, initial=reduced)
    assert sag.converged, sag.message
    assert sag.tension_N > 0.0 and sag.antagonist_tension_N == 0.0
    assert sag.tension_N == pytest.approx(reduced.tension_N, rel=0.02)
    assert compare_shapes(reduced, sag).max_distance_percent < 0.2


@pytest.mark.parametrize("kwargs, field", [
    ({"element_length_mm": 0.0}, "element_length_mm"),
    ({"elements_per_segment": 0}, "elements_per_segment"),
    ({"gravity": "yes"}, "gravity"),
    ({"tendon": "rubber"}, "tendon"),
    ({"tol": 0.5}, "tol"),
    ({"first_load_step": 2.0}, "first_load_step"),
    ({"load_steps": 0}, "load_steps"),
    ({"reduced_integration": 3}, "reduced_integration"),
    ({"start": "bent"}, "start"),
    ({"elemnt_length_mm": 5.0}, "elemnt_length_mm"),
])
def test_bad_options_are_refused_naming_the_field(kwargs, field):
    with pytest.raises(InputError, match=field):
        ExudynModel(**kwargs)


def test_get_model_maps_the_reduced_models_options():
    m = get_model("exudyn", resolution_mm=2.5, solver="ipopt", gravity=True)
    assert isinstance(m, ExudynModel) and m.name == "exudyn"
    assert m.config == ExudynConfig(element_length_mm=2.5, gravity=True)
    assert m.config.gravity_mm_s2 == pytest.approx((0.0, -9810.0), abs=1e-9)


def test_simulate_cli_with_the_exudyn_model(capsys):
    code = main(["simulate", str(DESIGNS / "table4_b0912.json"), "--model", "exudyn", "--json", "-"])
    doc = json.loads(capsys.readouterr().out)
    assert code == 0
    assert doc["model"] == "exudyn" and doc["converged"] is True and doc["tension_N"] > 0
    assert len(doc["s_mm"]) == len(doc["x_mm"]) == len(doc["y_mm"])
    assert len(doc["disc_x_mm"]) == 6 and doc["iterations"] > 0 and doc["solve_ms"] > 0
