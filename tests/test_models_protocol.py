"""Every model follows the Model protocol and declares what it can solve; callers ask the declaration."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from cr_design.design import Design
from cr_design.errors import InputError
from cr_design.models import MODELS, ModelCapabilities, get_model, simulate


@pytest.mark.parametrize("name", MODELS)
def test_each_model_declares_its_capabilities(name):
    model = get_model(name)
    assert model.name == name
    assert isinstance(model.capabilities, ModelCapabilities)
    assert dataclasses.is_dataclass(model.capabilities) and model.capabilities.__dataclass_params__.frozen
    assert callable(getattr(model, "sweep", None)) == model.capabilities.sweep


@pytest.mark.parametrize("name", MODELS)
def test_each_model_solves_on_a_slip_branch_when_it_declares_friction(name):
    d = Design(segments_mm=(30.0, 30.0, 30.0)).with_winding(4.0)
    d = dataclasses.replace(d, tendon=dataclasses.replace(d.tendon, friction_coefficient=0.2))
    model = get_model(name)
    assert model.capabilities.friction
    wind, release = (model.solve(d, direction=k) for k in ("wind", "release"))
    assert wind.converged and release.converged
    # the capstan law: while the tendon is wound in, its tension falls from piece to piece toward
    # the tip; while it is released, it rises
    assert np.all(np.diff(wind.segment_tensions_N) < 0) and np.all(np.diff(release.segment_tensions_N) > 0)


def test_simulate_refuses_an_unknown_direction():
    with pytest.raises(InputError, match="direction"):
        simulate(Design(segments_mm=(30.0, 30.0)).with_winding(2.0), direction="sideways")


def test_the_reduced_sweep_sticks_after_a_reversal():
    d = Design(segments_mm=(30.0, 30.0, 30.0))
    d = dataclasses.replace(d, tendon=dataclasses.replace(d.tendon, friction_coefficient=0.2))
    model = get_model("reduced")
    assert model.capabilities.hysteresis
    shapes = model.sweep(d, [2.0, 4.0, 3.9])
    assert all(s.converged for s in shapes)
    assert shapes[-1].info["stuck_guides"]  # right after the reversal the tendon sticks
    np.testing.assert_allclose(shapes[-1].winding_mm, 3.9)
