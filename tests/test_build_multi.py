"""The build sheet and the printed parts of a design of several tendons: each tendon's holes per disc,
where it ends, its crossings, its cut length and its motor's pulley and windings; one tendon unchanged."""

from __future__ import annotations

import math

import pytest

from cr_design.buildsheet import build_sheet, to_markdown
from cr_design.buildsheet.drawing import layout, to_svg
from cr_design.buildsheet.routing import tendon_rows
from cr_design.cad.holes import crossing_positions_mm, crossing_segments, guide_holes, tip_anchors
from cr_design.hardware.pulley import Calibration
from cr_design.io import design_from_dict, load_design
from cr_design.tendons import route_length_mm
from tests.conftest import DESIGNS

TWO = {
    "schema_version": 1, "segments_mm": [30.0] * 6,
    "tendons": [{"offset_mm": 10.0, "crossings": [3], "motor": 0},
                {"offset_mm": -10.0, "end_disc": 4, "motor": 1},
                {"offset_mm": 12.0, "crossings": [2, 5], "motor": 1}],
    "windings_mm": [20.0, 5.0],
    "poses": [{"target": "circle", "windings_mm": [37.0, -4.0]}, {"target": "sine", "windings_mm": [12.0, 9.5]}],
}


@pytest.fixture
def two():
    return design_from_dict(TWO)


def test_each_disc_has_a_hole_per_tendon_that_reaches_it(two):
    holes = guide_holes(two)
    # t0 +10 until its crossing in segment 3, then -10; t1 -10 up to disc 4; t2 +12, -12 after 2, +12 after 5
    assert holes == ((12.0, 10.0, -10.0), (12.0, 10.0, -10.0), (10.0, -10.0, -12.0), (-10.0, -12.0),
                     (-10.0, -12.0), (12.0, -10.0), (12.0, -10.0))
    assert crossing_segments(two) == (2, 3, 5) and crossing_positions_mm(two) == [45.0, 75.0, 135.0]
    assert tip_anchors(two) == (12.0, -10.0)  # t1 ends at disc 4, not at the tip
    circle = load_design(DESIGNS / "table2_circle.json")
    R = circle.discs.radius_mm
    assert set(guide_holes(circle)) == {(R, -R)} and tip_anchors(circle) == (R, -R)


def test_the_sheet_routes_each_tendon(two):
    sheet = build_sheet(two, "two")
    md = to_markdown(sheet)
    assert "| 4 | 120.0 | -10, -12 | -10: t0, t1 (ends); -12: t2 |" in md
    assert "| 6 (tip) | 180.0 | +12, -10 | +12: t2 (ends); -10: t0 (ends) |" in md
    assert "| 2 | 1 and 2 | 45.0 | t2 |" in md and "| 3 | 2 and 3 | 75.0 | t0 |" in md
    rows = tendon_rows(sheet)
    for t, r in zip(rows, two.routes):
        assert t.l0_mm == pytest.approx(route_length_mm(two.segments_mm, r))
    # motor 1 pays out 4 mm at pose 1: its tendons start with that wound on its pulley
    assert rows[0].cut_mm == pytest.approx(rows[0].l0_mm + sheet.margin_mm)
    assert rows[1].cut_mm == pytest.approx(rows[1].l0_mm + sheet.margin_mm + 4.0)
    assert rows[1].l0_mm == pytest.approx(120.0) and "| t1 | 1 | -10 | none | disc 4 (knot behind its hole) |" in md
    assert "| 1 | t1, t2 |" in md  # motor 1 winds two tendons on its pulley
    counts = Calibration().mm_to_counts(-4.0)
    assert f"|  |  | 1 | -4.000 | {-4.0 / (2 * math.pi * 5.0):.4f} | {counts} |" in md
    assert "MOTORS=2" in md and "antagonist" not in md


def test_the_drawing_has_every_hole_and_tendon(two):
    svg = to_svg(layout(build_sheet(two, "two")))
    assert svg.count('class="guide-hole"') == sum(len(h) for h in guide_holes(two))
    assert svg.count('class="crossing-hole"') == 3
    assert all(f'class="tendon-{i}"' in svg for i in range(3)) and "tendon-main" not in svg


def test_a_one_tendon_sheet_keeps_its_antagonist():
    md = to_markdown(build_sheet(load_design(DESIGNS / "table2_circle.json"), "circle"))
    assert "| main (wound for w > 0) | +y |" in md and "## Motor\n" in md and "## Motors" not in md


def test_the_discs_are_one_part_per_distinct_set_of_holes(two):
    pytest.importorskip("build123d")
    from cr_design.cad.parts import disc_solid, make_parts

    parts = {p.name: p for p in make_parts(two)}
    discs = {name: p for name, p in parts.items() if name.startswith("disc")}
    assert sorted(discs) == ["disc", "disc_b", "disc_c", "disc_d"]
    assert sum(p.quantity for p in discs.values()) == 7
    assert [discs[n].quantity for n in sorted(discs)] == [2, 1, 2, 2]
    hole = math.pi * (two.build.tendon_hole_mm / 2) ** 2 * two.discs.thickness_mm
    full, one_less = disc_solid(two, (12.0, 10.0, -10.0)), disc_solid(two, (12.0, 10.0))
    assert one_less.volume - full.volume == pytest.approx(hole, rel=2e-3)
