"""``cr-design view``: the sweep's data, the self-contained page, the command line, and the page
in a real headless Chromium (loads without errors or network, the slider redraws, E matches
``cr-design simulate --target``)."""

from __future__ import annotations

import json
import os
import re

import numpy as np
import pytest

from cr_design.cli import main
from cr_design.design import Design, Pose
from cr_design.io import load_design
from cr_design.metrics import target_error
from cr_design.models import get_model
from cr_design.targets import make_target
from cr_design.viewer import default_windings, view_data, view_page
from tests._browser import Browser, chromium_executable
from tests.conftest import DESIGNS

CIRCLE = DESIGNS / "table2_circle.json"


def _page_data(text: str) -> dict:
    m = re.search(r'<script id="view-data" type="application/json">(.*?)</script>', text, re.S)
    assert m, "the page has no inline data"
    return json.loads(m.group(1))


@pytest.mark.parametrize(("w", "poses"), [(37.0, ()), (-20.0, ()), (0.0, ()), (24.0, (Pose("circle", 55.5),))])
def test_default_windings_start_at_zero_and_hold_the_design_winding(w, poses):
    d = Design((35, 15, 45, 35, 20), crossings=(2, 4), winding_mm=w, poses=poses)
    ws = default_windings(d)
    assert ws[0] == 0.0 and np.all(np.diff(np.abs(ws)) > 0)
    assert np.all(np.abs(ws) < d.tendon_length_mm)
    for target_w in [w, *(p.winding_mm for p in poses)]:
        assert np.min(np.abs(ws - target_w)) < 1e-9
    largest = max([abs(w), *(abs(p.winding_mm) for p in poses)]) or 0.25 * d.length_mm
    assert abs(ws[-1]) == pytest.approx(1.25 * largest, abs=2.0)
    assert 10 <= len(ws) <= 70


@pytest.fixture(scope="module")
def circle_sweep():
    design = load_design(CIRCLE)
    target = make_target("circle", design.length_mm)
    shapes = get_model("reduced", resolution_mm=2.5).sweep(design, [0.0, 10.0, 20.0, 30.0, 37.0, 40.0])
    return design, target, shapes


def test_frames_hold_each_shape_and_its_error(circle_sweep):
    design, target, shapes = circle_sweep
    data = view_data(design, list(reversed(shapes)), target, points=6, title="circle")
    assert [f["w"] for f in data["frames"]] == [0.0, 10.0, 20.0, 30.0, 37.0, 40.0]  # sorted by w
    assert data["frames"][data["start"]]["w"] == 37.0  # opens at the design's winding
    for f, s in zip(data["frames"], shapes):
        assert f["E"] == pytest.approx(target_error(s, target, 6).E_percent, rel=1e-12)
        assert f["T"] == pytest.approx(s.tension_N, abs=1e-6)
        assert len(f["discs"]) == design.n_segments + 1 and len(f["rep"]) == 6
        assert np.allclose(f["rod"], s.xy_mm, atol=1e-3)
    assert data["frames"][0]["T"] == pytest.approx(0.0, abs=1e-9)  # straight rod, slack tendon
    x0, y0, x1, y1 = data["bounds"]
    every = np.concatenate([np.asarray(f["rod"]) for f in data["frames"]] + [np.asarray(data["target"]["xy"])])
    assert x0 < every[:, 0].min() and every[:, 0].max() < x1 and y0 < every[:, 1].min() and every[:, 1].max() < y1


def test_failed_shapes_are_left_out_and_none_is_an_error(circle_sweep):
    design, target, shapes = circle_sweep
    from dataclasses import replace

    failed = replace(shapes[2], converged=False, message="test")
    data = view_data(design, [shapes[0], shapes[1], failed], target)
    assert [f["w"] for f in data["frames"]] == [0.0, 10.0]
    with pytest.raises(ValueError, match="no converged"):
        view_data(design, [failed], target)


def test_page_is_self_contained(circle_sweep):
    design, target, shapes = circle_sweep
    text = view_page(design, shapes, target, title="<circle> & co")
    assert '<input type="range" id="winding"' in text
    assert "default-src 'none'" in text  # the browser may fetch nothing
    assert not re.search(r"""\b(src|href)\s*=""", text, re.I)  # no external script, style, image or link
    assert "&lt;circle&gt; &amp; co" in text and "<circle>" not in text
    data = _page_data(text)
    assert data == json.loads(json.dumps(view_data(design, shapes, target, title="<circle> & co")))


def test_cli_writes_the_page_and_reports(tmp_path, capsys):
    out = tmp_path / "sub" / "view.html"
    assert main(["view", str(CIRCLE), "--out", str(out), "--sweep", "0:40:10", "--resolution", "2.5"]) == 0
    data = _page_data(out.read_text())
    assert [f["w"] for f in data["frames"]] == [0.0, 10.0, 20.0, 30.0, 40.0]
    assert data["target"] is None and all(f["E"] is None for f in data["frames"])
    assert "5 windings 0..40 mm" in capsys.readouterr().out


def test_cli_uses_the_first_pose_target(write_json, tmp_path):
    path = write_json({"schema_version": 1, "segments_mm": [35, 15, 45, 35, 20], "crossings": [2, 4],
                       "winding_mm": 24, "poses": [{"target": "inchworm:b=0.912", "winding_mm": 24}]})
    out = tmp_path / "v.html"
    assert main(["view", str(path), "--out", str(out), "--sweep", "0:24:12", "--resolution", "2.5"]) == 0
    data = _page_data(out.read_text())
    assert data["target"]["spec"] == "inchworm:b=0.912" and data["frames"][-1]["E"] > 0


def _exit_code(argv: list[str]) -> int:
    """``main(argv)``'s exit code, whether it returns it or argparse exits."""
    try:
        return main(argv)
    except SystemExit as exc:
        return int(exc.code)


@pytest.mark.parametrize(("args", "needle"), [
    (["--target", "nosuch"], "target"),
    (["--sweep", "0:10"], "--sweep"),
    (["--sweep", "0:999:1"], "--sweep"),
    (["--points", "0"], "--points"),
])
def test_cli_bad_input_is_one_line_and_keeps_the_old_page(args, needle, tmp_path, capsys):
    out = tmp_path / "view.html"
    out.write_text("old page")
    code = _exit_code(["view", str(CIRCLE), "--out", str(out), *args])
    err = capsys.readouterr().err
    assert code == 2 and needle in err and len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert out.read_text() == "old page"


def test_cli_out_is_a_folder(tmp_path, capsys):
    assert main(["view", str(CIRCLE), "--out", str(tmp_path)]) == 2
    assert "--out" in capsys.readouterr().err


# -- in a real browser ---------------------------------------------------------------------------

@pytest.fixture(scope="module")
def chromium():
    exe = chromium_executable()
    if exe is None:
        if os.environ.get("CI") == "true":
            pytest.fail("chromium is not installed; .ci/run installs it (apt-get install chromium)")
        pytest.skip("chromium is not installed (apt-get install chromium)")
    return exe


def test_page_in_headless_chromium(chromium, tmp_path, capsys):
    page = tmp_path / "view.html"
    assert main(["view", str(CIRCLE), "--out", str(page), "--target", "circle"]) == 0
    data = _page_data(page.read_text())
    with Browser(chromium, tmp_path / "profile") as b:
        b.open(page.as_uri())
        assert b.problems() == []
        assert b.evaluate("document.getElementById('winding').type") == "range"
        assert b.evaluate("document.querySelectorAll('#discs polygon').length") == 7
        assert float(b.evaluate("document.getElementById('rod').getAttribute('stroke-width')")) == 4.0  # mm, to scale
        assert float(b.evaluate("document.getElementById('w').textContent")) == 37.0
        before = b.screenshot()
        left, top, width, height = b.evaluate(
            "(() => { const r = document.getElementById('winding').getBoundingClientRect();"
            " return [r.left, r.top, r.width, r.height]; })()")
        b.click(left + 0.3 * width, top + height / 2)  # a real click on the slider's track
        index = int(b.evaluate("document.getElementById('winding').value"))
        assert 0 < index < data["start"]
        after = b.screenshot()
        assert after != before and after[:8] == b"\x89PNG\r\n\x1a\n"
        w_shown = float(b.evaluate("document.getElementById('w').textContent"))
        e_shown = b.evaluate("document.getElementById('E').textContent")
        assert w_shown == data["frames"][index]["w"]
        assert b.problems() == []
        assert all(url == page.as_uri() for url in b.requests())  # nothing but the page itself
    out = tmp_path / "shape.json"
    assert main(["simulate", str(CIRCLE), "--winding", repr(w_shown), "--target", "circle", "--json", str(out)]) == 0
    expected = json.loads(out.read_text())["E_percent"]
    m = re.fullmatch(r"(\d+\.\d{3}) %", e_shown)
    assert m, e_shown
    assert float(m.group(1)) == pytest.approx(expected, abs=5e-4)


@pytest.fixture(scope="module")
def friction_design(tmp_path_factory):
    """The circle design with a tendon of mu = 0.2, as a file."""
    d = json.loads(CIRCLE.read_text())
    d["tendon"] = {**d.get("tendon", {}), "friction_coefficient": 0.2}
    path = tmp_path_factory.mktemp("friction") / "circle_mu02.json"
    path.write_text(json.dumps(d))
    return path


def test_a_wind_and_release_path_keeps_its_order_and_shows_each_piece(friction_design, tmp_path, capsys):
    page = tmp_path / "loop.html"
    assert main(["view", str(friction_design), "--out", str(page), "--sweep", "0:20:2,20:0:-2"]) == 0
    assert "along the path" in capsys.readouterr().out
    data = _page_data(page.read_text())
    ws = [f["w"] for f in data["frames"]]
    assert data["path"] and data["mu"] == 0.2
    assert ws[:11] == pytest.approx(np.arange(0, 21, 2)) and ws[10:] == pytest.approx(np.arange(20, -1, -2))
    frames = data["frames"]
    winding = [f for f in frames[1:10]]  # 2..18 mm while winding: every guide slips, tension falls toward the tip
    assert all(f["dir"] == "wind" and not f["stuck"] and np.all(np.diff(f["pieces"]) < 0) for f in winding)
    assert frames[11]["dir"] == "release" and frames[11]["stuck"]  # right after the reversal the tendon sticks
    late = frames[-3]  # 4 mm, long after the reversal: it slips toward the tip, tension rises toward it
    assert late["dir"] == "release" and not late["stuck"] and np.all(np.diff(late["pieces"]) > 0)
    up, down = frames[2], frames[-3]  # the same winding, 4 mm, on both branches: a hysteresis loop
    assert up["w"] == down["w"] == 4.0 and abs(up["T"] - down["T"]) > 1e-3


def test_a_frictionless_page_has_no_piece_chart(circle_sweep):
    design, target, shapes = circle_sweep
    data = view_data(design, shapes, target)
    assert not data["path"] and all("pieces" not in f for f in data["frames"])


def test_the_loop_page_in_headless_chromium(chromium, friction_design, tmp_path, capsys):
    page = tmp_path / "loop.html"
    assert main(["view", str(friction_design), "--out", str(page), "--sweep", "0:20:2,20:0:-2"]) == 0
    data = _page_data(page.read_text())
    with Browser(chromium, tmp_path / "profile") as b:
        b.open(page.as_uri())
        assert b.problems() == []
        assert b.evaluate("getComputedStyle(document.getElementById('chartP')).display") != "none"
        assert b.evaluate("document.querySelectorAll('#chartP rect').length") == 1 + len(data["frames"][0]["pieces"])
        for i in (3, 12):
            b.evaluate(f"(() => {{ const s = document.getElementById('winding'); s.value = '{i}';"
                       " s.dispatchEvent(new Event('input')); })()")
            assert b.evaluate("document.getElementById('dir').textContent") == data["frames"][i]["dir"]
            assert float(b.evaluate("document.getElementById('w').textContent")) == data["frames"][i]["w"]
        assert b.problems() == []
