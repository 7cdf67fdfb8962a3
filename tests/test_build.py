"""The build sheet: numbers against closed forms, the 1:1 SVG and PDF, and ``cr-design build``."""

from __future__ import annotations

import json
import math
import re
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from cr_design.buildsheet import BuildSettings, build_sheet, to_markdown, write_build
from cr_design.buildsheet.drawing import SCALE_BAR_MM, layout, to_svg
from cr_design.cli import main
from cr_design.design import Design, Pose
from cr_design.hardware.pulley import Calibration
from cr_design.io import data_path, load_design, save_design

PUBLISHED = ["table2_circle", "table2_clothoid", "table2_lemniscate", "table3_two_half_circles", "table3_sine",
             "table3_hf", "table4_b0912", "table4_b0606", "table4_b03"]
SVG = "{http://www.w3.org/2000/svg}"


def _design(name: str) -> Design:
    return load_design(data_path("designs", f"{name}.json"))


@pytest.mark.parametrize("name", PUBLISHED)
def test_sheet_numbers(name):
    d = _design(name)
    st = BuildSettings()
    sheet = build_sheet(d, name)
    np.testing.assert_allclose(sheet.disc_positions_mm, np.concatenate([[0.0], np.cumsum(d.segments_mm)]))
    s = sheet.disc_positions_mm
    np.testing.assert_allclose(sheet.crossing_positions_mm, [(s[j - 1] + s[j]) / 2 for j in d.crossings])
    # l0: straight segments plus the diagonal sqrt(d^2 + (2R)^2) of each crossing segment
    l0 = sum(math.hypot(v, 20.0) if j in d.crossings else v for j, v in enumerate(d.segments_mm, start=1))
    assert sheet.l0_mm == pytest.approx(l0, rel=1e-12)
    r = 5.0
    margin = st.lead_mm + st.anchor_mm + st.wraps * 2 * math.pi * r
    w = d.winding_mm
    assert sheet.main_cut_mm == pytest.approx(l0 + margin + max(0.0, -w))
    assert sheet.antagonist_cut_mm == pytest.approx(l0 + margin + max(0.0, w))
    (row,) = sheet.windings
    assert row.turns == pytest.approx(w / (2 * math.pi * r), rel=1e-12)
    assert row.counts == Calibration().mm_to_counts(w) == round(w / (2 * math.pi * r) * 12 * 248.98)
    md = to_markdown(sheet)
    for v in s:
        assert f"| {v:.1f} |" in md
    assert f"| {row.counts} |" in md and f"{sheet.main_cut_mm:.1f}" in md and f"{sheet.antagonist_cut_mm:.1f}" in md


def _multi() -> Design:
    return Design((35.0, 15.0, 45.0, 35.0, 20.0), crossings=(2, 4), winding_mm=24.0,
                  poses=(Pose("inchworm:b=0.912", 24.0), Pose("inchworm:b=0.606", 55.0), Pose("inchworm:b=0.3", -10.0)))


def test_multi_pose_sheet_and_calibration():
    cal = Calibration(pulley_radius_mm=8.0, counts_per_output_rev=1000.0)
    sheet = build_sheet(_multi(), "worm", calibration=cal)
    assert [r.label for r in sheet.windings] == ["pose 1", "pose 2", "pose 3"]
    assert [r.counts for r in sheet.windings] == [round(w * 1000 / (16 * math.pi)) for w in (24.0, 55.0, -10.0)]
    # the antagonist pays out the largest winding, the main tendon the largest negative one
    assert sheet.antagonist_cut_mm - sheet.main_cut_mm == pytest.approx(55.0 - 10.0)
    md = to_markdown(sheet)
    assert "Moves between poses" in md and "| pose 1 -> pose 2 | 31.000 |" in md
    only = build_sheet(_multi(), "worm", pose=2)
    assert [r.label for r in only.windings] == ["pose 2"]
    with pytest.raises(ValueError, match="--pose: must be in 1..3"):
        build_sheet(_multi(), pose=4)


def _attr(el, key):
    return float(el.attrib[key])


@pytest.mark.parametrize("name", ["table2_circle", "table3_hf", "table4_b03"])
def test_svg_is_true_scale(name):
    sheet = build_sheet(_design(name), name)
    dr = layout(sheet)
    root = ET.fromstring(to_svg(dr))
    assert root.attrib["width"] == "297mm" and root.attrib["height"] == "210mm"
    assert root.attrib["viewBox"] == "0 0 297 210"  # 1 user unit = 1 mm
    by_class = lambda c: [e for e in root.iter() if e.attrib.get("class") == c]  # noqa: E731
    t = sheet.design.discs.thickness_mm
    xs = sorted(_attr(e, "x") + _attr(e, "width") / 2 for e in by_class("disc"))
    np.testing.assert_allclose(xs, dr.rod_x0_mm + sheet.disc_positions_mm, atol=1e-3)
    assert all(_attr(e, "width") == pytest.approx(t) for e in by_class("disc"))
    holes = sorted(_attr(e, "cx") for e in by_class("crossing-hole"))
    np.testing.assert_allclose(holes, dr.rod_x0_mm + sheet.crossing_positions_mm, atol=1e-3)
    (rod,) = by_class("rod")
    assert _attr(rod, "width") == pytest.approx(sheet.design.length_mm)
    (bar,) = by_class("scale-bar")
    assert _attr(bar, "width") == SCALE_BAR_MM
    # the drawn tendon paths on the straight rod are exactly l0 long
    for cls in ("tendon-main", "tendon-antagonist"):
        (line,) = by_class(cls)
        pts = np.array([[float(v) for v in p.split(",")] for p in line.attrib["points"].split()])
        assert np.hypot(*np.diff(pts, axis=0).T).sum() == pytest.approx(sheet.l0_mm, abs=1e-2)


def test_long_rod_widens_the_page():
    d = Design((100.0, 100.0, 100.0, 100.0))
    dr = layout(build_sheet(d, "long"))
    assert dr.width_mm > 400.0
    root = ET.fromstring(to_svg(dr))
    assert root.attrib["width"] == f"{dr.width_mm:g}mm" and root.attrib["viewBox"] == f"0 0 {dr.width_mm:g} 210"


def test_write_build_pdf_page_size(tmp_path):
    sheet = build_sheet(_design("table3_sine"), "table3_sine")
    paths = write_build(sheet, tmp_path / "out")
    assert [p.name for p in paths] == ["build_sheet.md", "rod.svg", "rod.pdf", "design.json"]
    pdf = (tmp_path / "out" / "rod.pdf").read_bytes()
    assert pdf.startswith(b"%PDF")
    box = [float(v) for v in re.search(rb"/MediaBox\s*\[\s*([\d.\s]+)\]", pdf).group(1).split()]
    assert box[2] == pytest.approx(297 / 25.4 * 72, abs=0.01) and box[3] == pytest.approx(210 / 25.4 * 72, abs=0.01)
    assert load_design(tmp_path / "out" / "design.json").segments_mm == sheet.design.segments_mm


def test_cli_build_refuses_non_empty_folder(tmp_path, capsys):
    out = tmp_path / "sheet"
    design = str(data_path("designs", "table4_b0606.json"))
    assert main(["build", design, "--out", str(out)]) == 0
    assert "1.8946 turns" in capsys.readouterr().out
    md = (out / "build_sheet.md").read_text()
    assert "inchworm:b=0.606" in md  # the published target beside the winding
    (out / "notes.txt").write_text("mine")
    (out / "build_sheet.md").write_text("edited")
    assert main(["build", design, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "not empty; pass --force" in err and err.count("\n") == 1
    assert (out / "build_sheet.md").read_text() == "edited"
    assert main(["build", design, "--out", str(out), "--force"]) == 0
    assert (out / "build_sheet.md").read_text() == md and (out / "notes.txt").read_text() == "mine"
    assert main(["build", design, "--out", str(out / "notes.txt")]) == 2
    assert "is a file" in capsys.readouterr().err


def test_cli_build_pose_and_calibration(tmp_path, capsys):
    design = tmp_path / "worm.json"
    save_design(design, _multi())
    cal = tmp_path / "cal.json"
    cal.write_text(json.dumps({"schema_version": 1, "pulley_radius_mm": 8.0}))
    assert main(["build", str(design), "--out", str(tmp_path / "a"), "--pose", "3", "--calibration", str(cal)]) == 0
    md = (tmp_path / "a" / "build_sheet.md").read_text()
    assert "| pose 3 | inchworm:b=0.3 | -10.000 |" in md and "r = 8 mm" in md and "pose 1 |" not in md
    assert main(["build", str(design), "--out", str(tmp_path / "b"), "--pose", "9"]) == 2
    assert "--pose: must be in 1..3" in capsys.readouterr().err
    assert not (tmp_path / "b").exists()
