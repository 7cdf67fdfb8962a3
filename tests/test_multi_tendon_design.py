"""Several tendons and motors: the data model (TendonRoute, Design.tendons, routes, windings) and the design file."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from cr_design import Design, InputError
from cr_design.design import Pose, Tendon, TendonRoute
from cr_design.io import design_from_dict, design_to_dict, load_design, save_design
from cr_design.tendons import route_length_mm, route_sides

DESIGN_FILES = sorted((Path(__file__).resolve().parents[1] / "data" / "designs").glob("*.json"))
SEGS = (30.0, 30.0, 30.0, 30.0, 30.0, 30.0)


def _two() -> dict:
    return {
        "segments_mm": list(SEGS),
        "tendons": [
            {"offset_mm": 10.0, "crossings": [3], "motor": 0},
            {"offset_mm": -8.0, "end_disc": 4, "friction_coefficient": 0.2, "motor": 1},
        ],
        "windings_mm": [20.0, 5.0],
        "poses": [{"target": "circle", "windings_mm": [37.0, 0.0]}, {"target": "sine", "windings_mm": [3.0, 9.5]}],
    }


@pytest.mark.parametrize("path", DESIGN_FILES, ids=lambda p: p.stem)
def test_todays_files_load_unchanged(path):
    raw = json.loads(path.read_text())
    d = load_design(path)
    assert d.tendons == () and d.n_motors == 1 and d.windings_mm == (d.winding_mm,)
    assert d.routes == (TendonRoute(d.discs.radius_mm, d.crossings, d.n_segments, d.tendon.friction_coefficient, 0),)
    out = design_to_dict(d)
    assert "tendons" not in out and "windings_mm" not in out
    assert out == {**raw, "winding_mm": out["winding_mm"]} and out["winding_mm"] == pytest.approx(raw["winding_mm"])
    assert route_length_mm(d.segments_mm, d.routes[0]) == d.tendon_length_mm  # the same arithmetic: bit-identical
    assert route_sides(d.routes[0]).tolist() == d.tendon_sides().tolist()


def test_two_tendon_round_trip(tmp_path):
    d = design_from_dict(_two())
    assert d.n_motors == 2 and d.windings_mm == (20.0, 5.0) and d.winding_mm == 20.0
    r0, r1 = d.routes
    assert r0 == TendonRoute(10.0, (3,), 6, 0.0, 0)
    assert r1 == TendonRoute(-8.0, (), 4, 0.2, 1)
    assert d.poses[1].windings_mm == (3.0, 9.5) and d.poses[1].winding_mm == 3.0
    save_design(tmp_path / "d.json", d)
    again = load_design(tmp_path / "d.json")
    assert again == d and design_to_dict(again) == design_to_dict(d)
    assert d.at_pose(2).windings_mm == (3.0, 9.5)


def test_defaults_resolved_in_routes_not_in_tendons():
    d = Design(SEGS, tendons=(TendonRoute(), TendonRoute(motor=1)), tendon=Tendon(0.1), windings_mm=(1.0, 2.0))
    assert d.tendons[0].offset_mm is None and d.tendons[0].end_disc is None
    assert d.routes[0] == TendonRoute(10.0, (), 6, 0.1, 0)
    assert design_to_dict(d)["tendons"] == [{"crossings": [], "motor": 0}, {"crossings": [], "motor": 1}]
    # a change of the design's friction reaches the tendons that did not state their own
    assert Design(SEGS, tendons=d.tendons, tendon=Tendon(0.3), windings_mm=(1.0, 2.0)).routes[1].friction_coefficient == 0.3


def test_one_motor_keeps_winding_mm_as_key():
    d = Design(SEGS, tendons=(TendonRoute(10.0, (2,)), TendonRoute(-10.0, (4,))), winding_mm=7.0)
    assert d.n_motors == 1 and d.windings_mm == (7.0,)
    out = design_to_dict(d)
    assert out["winding_mm"] == 7 and "windings_mm" not in out and "crossings" not in out
    assert design_from_dict(out) == d
    assert d.with_winding(3.0).windings_mm == (3.0,) and d.with_windings((4.0,)).winding_mm == 4.0


def test_several_motors_windings_are_the_key():
    d = design_from_dict(_two())
    assert d.with_windings((1.0, 2.0)).winding_mm == 1.0
    with pytest.raises(InputError, match=r"^winding_mm: this design has 2 motors"):
        d.with_winding(1.0)
    assert Design(SEGS, tendons=d.tendons).windings_mm == (0.0, 0.0)


def test_route_geometry_closed_form():
    d = design_from_dict(_two())
    r0, r1 = d.routes
    assert route_sides(r0).tolist() == [1, 1, 1, -1, -1, -1, -1]
    assert route_sides(r1).tolist() == [-1, -1, -1, -1, -1]
    assert route_length_mm(d.segments_mm, r0) == pytest.approx(150.0 + math.hypot(30.0, 20.0))
    assert route_length_mm(d.segments_mm, r1) == pytest.approx(120.0)


def test_mirrored_several_tendons_flips_the_offsets():
    m = design_from_dict(_two()).mirrored()
    assert [r.offset_mm for r in m.routes] == [-10.0, 8.0] and m.windings_mm == (20.0, 5.0)


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (lambda o: o["tendons"][1].update(end_disc=9), r"^tendons\[1\]\.end_disc: must be in 1\.\.6, got 9$"),
        (lambda o: o["tendons"][1].update(end_disc=0), r"^tendons\[1\]\.end_disc: expected an integer >= 1"),
        (lambda o: o["tendons"][0].update(offset_mm=1.5), r"^tendons\[0\]\.offset_mm: \|offset\| must be > rod radius 2"),
        (lambda o: o["tendons"][0].update(offset_mm=0), r"^tendons\[0\]\.offset_mm: must be nonzero"),
        (lambda o: o["tendons"][1].update(crossings=[5]), r"^tendons\[1\]\.crossings: index 5 outside 1\.\.4"),
        (lambda o: o["tendons"][0].update(crossings=[2, 2]), r"^tendons\[0\]\.crossings: duplicate"),
        (lambda o: o["tendons"][1].update(motor=2), r"^tendons\[1\]\.motor: the motors used must be 0\.\.K-1"),
        (lambda o: o["tendons"][1].update(motor=-1), r"^tendons\[1\]\.motor: expected an integer >= 0"),
        (lambda o: o["tendons"][1].update(friction_coefficient=1.5), r"^tendons\[1\]\.friction_coefficient: must be in 0\.\.1"),
        (lambda o: o["tendons"][0].update(pulley=1), r"^tendons\[0\]\.pulley: unknown field"),
        (lambda o: o.update(tendons=[{}] * 5), r"^tendons: at most 4 tendons, got 5$"),
        (lambda o: o.update(tendons={}), r"^tendons: expected a list"),
        (lambda o: o.update(crossings=[2]), r"^crossings: with tendons given"),
        (lambda o: o.update(windings_mm=[1.0]), r"^windings_mm: expected 2 windings \(one per motor\), got 1$"),
        (lambda o: o.update(windings_mm=[1.0, 500.0]), r"^windings_mm\[1\]: \|w\| must be < its tendons' path length"),
        (lambda o: o.update(winding_mm=3.0), r"^winding_mm: this design has several motors"),
        (lambda o: o["poses"][0].update(windings_mm=[1.0, 2.0, 3.0]), r"^poses\[0\]\.windings_mm: expected 2 windings"),
        (lambda o: o["poses"][1].pop("windings_mm"), r"^poses\[1\]: expected an object with exactly 'target' and 'windings_mm'"),
    ],
)
def test_bad_fields_are_one_line_errors_naming_the_field(edit, message):
    obj = _two()
    edit(obj)
    with pytest.raises(InputError, match=message) as info:
        design_from_dict(obj)
    assert "\n" not in str(info.value)


def test_one_motor_file_refuses_windings_mm():
    with pytest.raises(InputError, match=r"^windings_mm: this design has one motor; give winding_mm$"):
        design_from_dict({"segments_mm": list(SEGS), "windings_mm": [1.0]})


def test_legacy_pose_is_one_motor():
    p = Pose("circle", 5.0)
    assert p.windings_mm == (5.0,)
    assert Pose("circle", windings_mm=(1.0, 2.0)).winding_mm == 1.0


def test_batched_solver_refuses_several_tendons():
    from cr_design.models.batch.chain import prepare

    with pytest.raises(InputError, match=r"^designs\[0\]: the batched solver covers one tendon"):
        prepare([design_from_dict(_two())])
