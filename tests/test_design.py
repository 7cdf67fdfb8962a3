"""Design dataclasses: validation, derived quantities, JSON round trips."""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cr_design import Design, Discs, InputError, Rod
from cr_design.design import Groove, Pose
from cr_design.io import design_from_dict, design_to_dict, load_design, save_design
from tests.conftest import DESIGNS, PUBLISHED


def test_defaults_follow_notes():
    d = Design(segments_mm=(50, 15, 20, 25, 30, 40))
    assert d.rod.diameter_mm == 4.0 and d.rod.youngs_modulus_MPa == 26.0 and d.rod.density_g_cm3 == 1.22
    assert d.discs.radius_mm == 10.0 and d.discs.thickness_mm == 3.0
    assert d.length_mm == 180.0 and d.n_segments == 6
    assert d.disc_positions_mm.tolist() == [0, 50, 65, 85, 110, 140, 180]
    assert d.winding_mm == 0.0 and d.crossings == ()


def test_section_properties_closed_form():
    rod = Rod()
    assert rod.area_mm2 == pytest.approx(math.pi * 4.0)
    assert rod.second_moment_mm4 == pytest.approx(math.pi * 2.0**4 / 4.0)
    assert rod.bending_stiffness_Nmm2 == pytest.approx(26.0 * math.pi * 4.0)
    grooved = Rod(groove=Groove())
    assert grooved.area_mm2 == pytest.approx(math.pi * 4.0 - 1.3 * 0.4)
    # the groove removes material far from the axis: I drops by more than the area fraction
    assert grooved.second_moment_mm4 < rod.second_moment_mm4 * (grooved.area_mm2 / rod.area_mm2)
    assert rod.weight_per_length_N_mm == pytest.approx(1.22e-6 * math.pi * 4.0 * 9.81)


def test_tendon_length_plain_and_crossing():
    plain = Design(segments_mm=(50, 15, 20, 25, 30, 40))
    assert plain.tendon_length_mm == pytest.approx(180.0)
    cross = Design(segments_mm=(45, 15, 20, 30, 20, 50), crossings=(4,))
    assert cross.tendon_length_mm == pytest.approx(180.0 - 30.0 + math.hypot(30.0, 20.0))
    assert cross.tendon_sides().tolist() == [1, 1, 1, 1, -1, -1, -1]
    two = Design(segments_mm=(35, 15, 45, 35, 20), crossings=(4, 2))
    assert two.crossings == (2, 4)
    assert two.tendon_sides().tolist() == [1, 1, -1, -1, 1, 1]
    assert two.crossing_positions_mm.tolist() == [42.5, 112.5]


@pytest.mark.parametrize(
    "kwargs, field",
    [
        ({"segments_mm": ()}, "segments_mm"),
        ({"segments_mm": (10, -5)}, "segments_mm[1]"),
        ({"segments_mm": (10, float("nan"))}, "segments_mm[1]"),
        ({"segments_mm": (10, float("inf"))}, "segments_mm[1]"),
        ({"segments_mm": (10, "a")}, "segments_mm[1]"),
        ({"segments_mm": (10, 10), "crossings": (3,)}, "crossings"),
        ({"segments_mm": (10, 10), "crossings": (0,)}, "crossings"),
        ({"segments_mm": (10, 10), "crossings": (1, 1)}, "crossings"),
        ({"segments_mm": (10, 10), "crossings": (1.5,)}, "crossings"),
        ({"segments_mm": (10, 10), "winding_mm": 20.0}, "winding_mm"),
        ({"segments_mm": (10, 10), "winding_mm": -25.0}, "winding_mm"),
        ({"segments_mm": (10, 10), "discs": Discs(radius_mm=1.5)}, "discs.radius_mm"),
    ],
)
def test_bad_design_names_field(kwargs, field):
    with pytest.raises(InputError) as exc:
        Design(**kwargs)
    assert str(exc.value).startswith(field)
    assert "\n" not in str(exc.value)


@pytest.mark.parametrize(
    "cls, kwargs, field",
    [
        (Rod, {"diameter_mm": 0}, "rod.diameter_mm"),
        (Rod, {"youngs_modulus_MPa": -1}, "rod.youngs_modulus_MPa"),
        (Rod, {"density_g_cm3": float("nan")}, "rod.density_g_cm3"),
        (Rod, {"groove": Groove(width_mm=5.0)}, "rod.groove.width_mm"),
        (Discs, {"radius_mm": 0}, "discs.radius_mm"),
        (Discs, {"thickness_mm": -3}, "discs.thickness_mm"),
        (Discs, {"mass_g": -0.1}, "discs.mass_g"),
    ],
)
def test_bad_parts_name_field(cls, kwargs, field):
    with pytest.raises(InputError, match=f"^{field}"):
        cls(**kwargs)


def test_winding_limit_is_tendon_path_length():
    d = Design(segments_mm=(45, 15, 20, 30, 20, 50), crossings=(4,))
    l0 = d.tendon_length_mm
    d.with_winding(l0 - 1e-6)
    with pytest.raises(InputError, match="winding_mm"):
        d.with_winding(l0)


@pytest.mark.parametrize("name", PUBLISHED)
def test_published_design_round_trip(name, tmp_path):
    d = load_design(DESIGNS / f"{name}.json")
    p = tmp_path / "d.json"
    save_design(p, d)
    assert load_design(p) == d
    assert design_from_dict(design_to_dict(d)) == d


@settings(max_examples=60, deadline=None)
@given(
    segs=st.lists(st.integers(1, 40).map(lambda k: 2.5 * k), min_size=1, max_size=12),
    r=st.floats(2.5, 15.0),
    frac=st.floats(-0.95, 0.95),
    data=st.data(),
)
def test_round_trip_property(segs, r, frac, data):
    n = len(segs)
    cross = data.draw(st.lists(st.integers(1, n), unique=True, max_size=min(3, n)))
    base = Design(segments_mm=tuple(segs), crossings=tuple(cross), discs=Discs(radius_mm=r))
    d = base.with_winding(frac * base.tendon_length_mm)
    assert design_from_dict(design_to_dict(d)) == d
    assert d.tendon_length_mm >= d.length_mm


def test_poses_and_mirror():
    d = Design(segments_mm=(35, 15, 45, 35, 20), crossings=(2, 4), winding_mm=10,
               poses=(Pose("inchworm:b=0.912", 10), Pose("inchworm:b=0.3", 60)))
    assert d.at_pose(2).winding_mm == 60
    with pytest.raises(InputError, match="--pose"):
        d.at_pose(3)
    assert d.mirrored().winding_mm == -10
    obj = design_to_dict(d)
    assert obj["poses"][1] == {"target": "inchworm:b=0.3", "winding_mm": 60}
    assert design_from_dict(obj) == d
    del obj["winding_mm"]
    assert design_from_dict(obj).winding_mm == 10  # defaults to the first pose


# -- friction and rigid discs: the design-file interface ------------------------------------
@pytest.mark.parametrize("mu", [-0.1, 1.5, float("nan"), "0.2", True])
def test_tendon_friction_rejects_bad_values(mu):
    from cr_design.design import Tendon

    with pytest.raises(InputError, match="tendon.friction_coefficient"):
        Tendon(friction_coefficient=mu)


def test_friction_and_rigid_round_trip_and_defaults():
    from cr_design.design import Tendon
    from cr_design.io import design_from_dict, design_to_dict

    plain = design_from_dict({"segments_mm": [50, 50], "crossings": [2]})
    assert plain.tendon.friction_coefficient == 0.0 and plain.discs.rigid is False
    assert "tendon" not in design_to_dict(plain) and "rigid" not in design_to_dict(plain)["discs"]
    assert plain.n_tendon_pieces == 3
    obj = {"segments_mm": [50, 50], "tendon": {"friction_coefficient": 0.2}, "discs": {"rigid": True}}
    d = design_from_dict(obj)
    assert d.tendon == Tendon(0.2) and d.discs.rigid is True
    assert design_from_dict(design_to_dict(d)) == d
    with pytest.raises(InputError, match="tendon.mu"):
        design_from_dict({"segments_mm": [50], "tendon": {"mu": 0.2}})
    with pytest.raises(InputError, match="discs.rigid"):
        design_from_dict({"segments_mm": [50], "discs": {"rigid": "yes"}})


def test_direction_check():
    from cr_design.design import check_direction

    assert check_direction("release") == "release"
    with pytest.raises(InputError, match="direction: expected one of wind, release"):
        check_direction("up")
