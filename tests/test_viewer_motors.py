"""``cr-design view`` of a design of several motors: one slider per motor over a grid of windings
(the data, and the page in a real headless Chromium); a one-motor design keeps its one slider."""

from __future__ import annotations

import dataclasses
import json
import re

import numpy as np
import pytest

from cr_design.design import Design
from cr_design.io import design_from_dict, load_design
from cr_design.models import get_model
from cr_design.targets import make_target
from cr_design.viewer import default_motor_grid, grid_windings, motors_view_data, motors_view_page, view_page
from tests._browser import Browser
from tests.conftest import DESIGNS
from tests.test_viewer import chromium  # noqa: F401 - the fixture

TWO = {
    "schema_version": 1, "segments_mm": [30.0] * 6,
    "tendons": [{"offset_mm": 10.0, "crossings": [3], "motor": 0},
                {"offset_mm": -10.0, "end_disc": 4, "motor": 1}],
    "windings_mm": [20.0, 5.0],
    "poses": [{"target": "circle", "windings_mm": [37.0, 0.0]}, {"target": "sine", "windings_mm": [12.0, 9.5]}],
}
GRID = ([0.0, 20.0, 37.0], [0.0, 5.0])


def _page_data(text: str) -> dict:
    m = re.search(r'<script id="view-data" type="application/json">(.*?)</script>', text, re.S)
    return json.loads(m.group(1))


@pytest.fixture(scope="module")
def two_grid():
    design = design_from_dict(TWO)
    model = get_model("reduced", resolution_mm=5.0)
    shapes = [model.solve(design.with_windings(ws)) for ws in grid_windings(GRID)]
    assert all(s.converged for s in shapes)
    return design, shapes


def test_the_default_grid_holds_each_motor_s_windings_within_its_limit():
    d = design_from_dict(TWO)
    g0, g1 = default_motor_grid(d, 9)
    assert g0[0] == g1[0] == 0.0 and np.all(np.diff(g0) > 0) and np.all(np.diff(g1) > 0)
    assert {20.0, 37.0, 12.0} <= set(g0) and {5.0, 9.5} <= set(g1)
    assert g0[-1] == pytest.approx(1.25 * 37.0) and g1[-1] == pytest.approx(1.25 * 9.5)
    assert g1[-1] < 0.98 * 120.0  # motor 1's tendon ends at disc 4: l0 = 120 mm


def test_frames_follow_the_grid_row_major(two_grid):
    design, shapes = two_grid
    target = make_target("circle", design.length_mm)
    data = motors_view_data(design, shapes, GRID, target, title="two")
    assert [m["windings"] for m in data["motors"]] == [list(g) for g in GRID]
    assert [f["ws"] for f in data["frames"]] == [[a, b] for a in GRID[0] for b in GRID[1]]
    assert data["frames"][data["start"]]["ws"] == [20.0, 5.0]  # the design's windings
    for f, s in zip(data["frames"], shapes):
        assert len(f["tendons"]) == 2 and f["Ts"] == pytest.approx(list(s.tensions_N), abs=1e-6)
        assert np.allclose(f["tendons"][1], s.tendon_vertices_mm[1], atol=5e-4)
    # each frame is its own combination: winding motor 1 from 0 to 5 mm (motor 0 at 20) pulls its tendon harder
    assert [f["ws"] for f in data["frames"]] == [list(s.design.windings_mm) for s in shapes]
    assert data["frames"][3]["Ts"][1] > data["frames"][2]["Ts"][1]


def test_a_failed_combination_is_a_null_frame_and_bad_grids_are_refused(two_grid):
    design, shapes = two_grid
    failed = dataclasses.replace(shapes[1], converged=False, message="no")
    data = motors_view_data(design, [shapes[0], failed, *shapes[2:]], GRID)
    assert data["frames"][1] is None and data["frames"][0] is not None
    with pytest.raises(ValueError, match="expected 2 non-empty lists"):
        motors_view_data(design, shapes, GRID[:1])
    with pytest.raises(ValueError, match="expected 6 \\(one per grid combination\\), got 5"):
        motors_view_data(design, shapes[:5], GRID)


def test_the_sliders_in_headless_chromium(chromium, two_grid, tmp_path):  # noqa: F811 - the fixture
    design, shapes = two_grid
    failed = dataclasses.replace(shapes[4], converged=False, message="no")
    page = tmp_path / "two.html"
    page.write_text(motors_view_page(design, [*shapes[:4], failed, shapes[5]], GRID,
                                     make_target("circle", design.length_mm), title="two"))
    data = _page_data(page.read_text())
    with Browser(chromium, tmp_path / "profile") as b:
        b.open(page.as_uri())
        assert b.problems() == []
        assert b.evaluate("document.querySelectorAll('#motors input[type=range]').length") == 2
        assert b.evaluate("document.getElementById('winding').hidden") is True
        assert [float(b.evaluate(f"document.getElementById('w{k}').textContent")) for k in (0, 1)] == [20.0, 5.0]

        def move(k: int, i: int) -> None:
            b.evaluate(f"(() => {{ const s = document.getElementById('motor{k}'); s.value = '{i}';"
                       " s.dispatchEvent(new Event('input')); })()")

        move(0, 2)
        move(1, 0)  # (37, 0): frame 4, which did not converge
        assert b.evaluate("document.getElementById('failed').hidden") is False
        move(1, 1)  # (37, 5): frame 5
        assert b.evaluate("document.getElementById('failed').hidden") is True
        assert float(b.evaluate("document.getElementById('w0').textContent")) == 37.0
        drawn = b.evaluate("document.getElementById('tendon1').getAttribute('points')")
        expected = " ".join(f"{x:.3f},{y:.3f}" for x, y in data["frames"][5]["tendons"][1])
        assert drawn == expected
        shown_E = b.evaluate("document.getElementById('E').textContent")
        assert shown_E == f"{data['frames'][5]['E']:.3f} %"
        assert b.problems() == []


def test_a_one_motor_page_keeps_its_one_slider(chromium, tmp_path):  # noqa: F811 - the fixture
    design = load_design(DESIGNS / "table2_circle.json")
    shapes = get_model("reduced", resolution_mm=5.0).sweep(design, [0.0, 20.0, 37.0])
    page = tmp_path / "one.html"
    page.write_text(view_page(design, shapes, title="one"))
    assert "motors" not in _page_data(page.read_text())
    with Browser(chromium, tmp_path / "profile") as b:
        b.open(page.as_uri())
        assert b.problems() == []
        assert b.evaluate("document.getElementById('motors').hidden") is True
        assert b.evaluate("document.getElementById('winding').hidden") is False
        assert float(b.evaluate("document.getElementById('w').textContent")) == 37.0


def test_view_cli_of_a_two_motor_design_refuses_a_sweep(tmp_path, capsys):
    from cr_design.cli import main

    path = tmp_path / "two.json"
    path.write_text(json.dumps(TWO))
    assert main(["view", str(path), "--out", str(tmp_path / "v.html"), "--sweep", "0:10:5"]) == 2
    assert "--sweep: one motor's windings; this design has 2 motors" in capsys.readouterr().err
    assert isinstance(design_from_dict(TWO), Design)
