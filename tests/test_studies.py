"""The pieces of the studies and the report, on small inputs (fast; no optimizer runs)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from cr_design.cli import main
from cr_design.design import Design
from cr_design.shape import Shape
from cr_design.studies.common import Figure, StudyOutput, Table, format_value, write_output
from cr_design.studies.report import render_html, render_markdown, table_markdown


def _arc_shape(design: Design, kappa_of_s, model: str = "reduced", offset=(0.0, 0.0)) -> Shape:
    """A Shape whose centreline integrates the curvature kappa(s) exactly (fine stations)."""
    L = design.length_mm
    s = np.linspace(0.0, L, 4001)
    k = kappa_of_s(s)
    psi = np.concatenate([[0.0], np.cumsum(0.5 * (k[1:] + k[:-1]) * np.diff(s))])
    x = np.concatenate([[0.0], np.cumsum(0.5 * (np.cos(psi[1:]) + np.cos(psi[:-1])) * np.diff(s))]) + offset[0]
    y = np.concatenate([[0.0], np.cumsum(0.5 * (np.sin(psi[1:]) + np.sin(psi[:-1])) * np.diff(s))]) + offset[1]
    sd = design.disc_positions_mm
    disc = np.column_stack([np.interp(sd, s, x), np.interp(sd, s, y)])
    return Shape(model, design, True, "ok", s, x, y, disc, np.interp(sd, s, psi), disc, 0.1)


DESIGN = Design(segments_mm=(30.0, 30.0, 30.0, 30.0, 30.0, 30.0), winding_mm=10.0)


@pytest.mark.parametrize("value, spec, text", [
    (1.23456, ".2f", "1.23"), (None, ".2f", "-"), (math.nan, ".2f", "-"), (math.inf, "g", "-"),
    ([2, 4], "g", "2 4"), ([], "g", "-"), (3.0, "d", "3"), (2.5, "d", "2.5"), (7, "g", "7"), ("sine", "s", "sine"),
    (True, "g", "yes"),
])
def test_format_value(value, spec, text):
    assert format_value(value, spec) == text


def test_table_rejects_ragged_rows():
    with pytest.raises(ValueError, match="cells"):
        Table("t", "t", ("a", "b"), ((1,),))


def test_table_csv_and_markdown_round_trip_values(tmp_path):
    t = Table("t1", "A | table", ("target", "E (%)"), (("a|b", 1.5), ("c", None)), ("s", ".1f"), note="n")
    md = table_markdown(t)
    assert "| a\\|b | 1.5 |" in md and "| c | - |" in md and "*n*" in md
    write_output(StudyOutput("s1", "S1", (t,)), tmp_path)
    assert (tmp_path / "tables" / "t1.csv").read_text().splitlines() == ["target,E (%)", "a|b,1.5", "c,"]
    assert (tmp_path / "studies" / "s1.json").is_file()


def test_table_csv_drops_float_noise_but_keeps_precision(tmp_path):
    t = Table("t2", "T", ("w", "E"), ((69.00000000000001, 0.4752304454003129),), ("g", "g"))
    write_output(StudyOutput("s2", "S2", (t,)), tmp_path)
    assert (tmp_path / "tables" / "t2.csv").read_text().splitlines()[1] == "69,0.4752304454"
    assert json.loads((tmp_path / "tables" / "t2.json").read_text())["rows"][0][0] == 69.00000000000001


def test_html_embeds_figures_and_escapes_text(tmp_path):
    (tmp_path / "figures").mkdir()
    png = b"\x89PNG\r\n\x1a\n" + b"0" * 32
    (tmp_path / "figures" / "f.png").write_bytes(png)
    out = StudyOutput("s", "S <1>", (Table("t", "T", ("x",), (("<b>",),)),),
                      (Figure("f", "cap & more", "figures/f.png", "figures/f.pdf"),), ("note <i>",))
    page = render_html("R", ["intro"], [out], tmp_path)
    assert "data:image/png;base64," in page and "&lt;b&gt;" in page and "cap &amp; more" in page
    assert "<b>" not in page.replace("<body>", "")
    md = render_markdown("R", ["intro"], [out])
    assert "![f](figures/f.png)" in md and "([PDF](figures/f.pdf))" in md


@pytest.mark.parametrize("frames", [2, 5, 17])
def test_sweep_windings_contain_every_pose_and_return(frames):
    from cr_design.plotting.animation import sweep_windings

    poses = [12.3, 40.0, 61.7]
    w = sweep_windings(poses, frames)
    for p in poses:
        assert np.any(np.isclose(w, p))
    forward = w[: int(np.argmax(w)) + 1]
    assert np.all(np.diff(forward) > 0) and forward[0] == 0.0 and forward[-1] == max(poses)
    assert w[-1] < w[1] + 1e-9 or len(w) <= 3  # comes back toward w = 0


@pytest.mark.parametrize("split", [0.3, 0.5, 0.7])
def test_shape_inflection_of_two_arcs(split):
    """Two arcs of opposite curvature meeting at s = split L: one inflection there."""
    from cr_design.plotting.report import shape_inflections

    L = DESIGN.length_mm
    shape = _arc_shape(DESIGN, lambda s: np.where(s < split * L, 0.02, -0.02))
    infl = shape_inflections(shape)
    assert len(infl) == 1
    assert infl[0] == pytest.approx(split * L, abs=0.01 * L)


def test_constant_curvature_has_no_inflection():
    from cr_design.plotting.report import shape_inflections

    assert len(shape_inflections(_arc_shape(DESIGN, lambda s: np.full_like(s, 0.015)))) == 0


@pytest.mark.parametrize("dx, dy", [(0.0, 0.0), (0.9, 0.0), (0.3, -0.4)])
def test_compare_measures_a_rigid_offset(dx, dy):
    from cr_design.studies.agreement import compare

    a = _arc_shape(DESIGN, lambda s: np.full_like(s, 0.01))
    b = _arc_shape(DESIGN, lambda s: np.full_like(s, 0.01), model="exudyn", offset=(dx, dy))
    c = compare(a, b)
    expect = 100.0 * math.hypot(dx, dy) / DESIGN.length_mm
    assert c["max_distance_percent"] == pytest.approx(expect, abs=1e-9)
    assert c["tip_distance_percent"] == pytest.approx(expect, abs=1e-9)


def test_family_and_animation_from_synthetic_shapes(tmp_path):
    from PIL import Image

    from cr_design.plotting.animation import animate_sweep
    from cr_design.plotting.family import plot_family
    from cr_design.targets import make_target

    shapes = [_arc_shape(DESIGN.with_winding(w), lambda s, k=k: np.full_like(s, k))
              for w, k in zip((0.0, 10.0, 20.0, 30.0), (0.0, 0.005, 0.01, 0.015))]
    target = make_target("circle", DESIGN.length_mm)
    gif = animate_sweep(shapes, [target], [20.0], tmp_path / "a.gif", fps=4)
    with Image.open(gif) as im:
        assert im.n_frames == len(shapes)
    fig = plot_family([("family", shapes, [target])])
    assert len(fig.axes) == 2  # the panel and its colour bar
    import matplotlib.pyplot as plt

    plt.close(fig)


def test_unknown_study_is_an_input_error():
    from cr_design.errors import InputError
    from cr_design.studies import run_study

    with pytest.raises(InputError, match="unknown study 'table9'"):
        run_study("table9", "unused")


@pytest.mark.parametrize("argv, message", [
    (["--only", "table9"], "--only: unknown study 'table9'"),
    (["--only", ","], "--only: expected one or more study names"),
    (["--workers", "0"], "--workers must be >= 1"),
    (["--workers", "x"], "--workers must be an integer"),
])
def test_cli_bad_input_is_one_line_exit_2(tmp_path, capsys, argv, message):
    try:
        code = main(["reproduce", "--out", str(tmp_path / "o"), *argv])
    except SystemExit as exc:  # argparse usage errors exit from inside parse_args
        code = exc.code
    err = capsys.readouterr().err
    assert code == 2
    assert message in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "o").exists()


def test_cli_refuses_a_file_as_out(tmp_path, capsys):
    f = tmp_path / "file.txt"
    f.write_text("keep")
    assert main(["reproduce", "--out", str(f), "--only", "table2"]) == 2
    assert "is a file" in capsys.readouterr().err
    assert f.read_text() == "keep"


def test_cli_refuses_a_non_empty_folder_without_force(tmp_path, capsys):
    (tmp_path / "mine.txt").write_text("keep")
    assert main(["reproduce", "--out", str(tmp_path), "--only", "table2"]) == 2
    assert "--force" in capsys.readouterr().err
    assert (tmp_path / "mine.txt").read_text() == "keep"


@pytest.mark.parametrize("argv, message", [
    ([], "OUT_DIR"),
    (["out", "--workers", "0"], "--workers must be >= 1"),
    (["out", "--fast"], "--fast"),
])
def test_thin_study_script_bad_input_exit_2(argv, message, capsys):
    """studies/<name>.py: a usage error is reported on stderr with exit code 2; nothing runs."""
    from cr_design.studies import script_main

    with pytest.raises(SystemExit) as exc:
        script_main("timing", argv)
    assert exc.value.code == 2
    assert message in capsys.readouterr().err


def test_thin_study_script_runs_as_a_script(tmp_path):
    """``python studies/table2.py`` without OUT_DIR: exit code 2 and its usage, no traceback."""
    import subprocess
    import sys
    from pathlib import Path

    script = Path(__file__).resolve().parents[1] / "studies" / "table2.py"
    r = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, cwd=tmp_path)
    assert r.returncode == 2
    assert "usage: studies/table2.py" in r.stderr and "Traceback" not in r.stderr


def test_quick_run_streams_rule(monkeypatch):
    import threading

    from cr_design.reproduce import streams
    from cr_design.studies import STUDY_NAMES

    # a thread that an earlier test left running in this process would rule out the fork
    monkeypatch.setattr(threading, "active_count", lambda: 1)
    first, second = streams(STUDY_NAMES, True, 2)
    assert second == ["gait", "sim_to_real"] and first == [n for n in STUDY_NAMES if n not in second]
    assert streams(STUDY_NAMES, False, 2)[1] == []  # a full run's optimizations use every CPU themselves
    assert streams(STUDY_NAMES, True, 1)[1] == []
    assert streams(("table2", "table3", "gait", "fig7_9_11"), True, 2)[1] == []  # a table missing
    assert streams(("table2", "table3", "table4", "gait"), True, 2)[1] == []  # nothing to run beside it
    monkeypatch.setattr(threading, "active_count", lambda: 2)
    assert streams(STUDY_NAMES, True, 2)[1] == []  # no fork beside another thread


def _fake_study(fail: tuple[str, ...] = (), bad_input: tuple[str, ...] = ()):
    """A stand-in for run_study: the study's process id in its data; raises for ``fail``."""
    import os

    from cr_design.errors import InputError
    from cr_design.studies import StudyOutput

    def run(name, out_dir, quick=False, workers=None, setup=None):
        if name in bad_input:
            raise InputError(f"{name}: bad input")
        if name in fail:
            raise RuntimeError(f"{name} broke")
        return StudyOutput(name, name.upper(), (), (), (), 0.5, {"pid": os.getpid()})

    return run


def test_quick_run_on_two_cpus_runs_two_studies_in_a_second_process(tmp_path, monkeypatch):
    import os
    import threading

    import cr_design.reproduce as rep

    monkeypatch.setattr(threading, "active_count", lambda: 1)  # as in test_quick_run_streams_rule
    monkeypatch.setattr(rep, "run_study", _fake_study(fail=("sim_to_real", "timing")))
    result = rep.reproduce(tmp_path / "a", quick=True, workers=2, progress=False)
    pids = {o.name: o.data.get("pid") for o in result.outputs}
    assert [o.name for o in result.outputs] == list(rep.DEFAULT_STUDIES)  # the report's order
    assert pids["gait"] != os.getpid() and all(pids[n] == os.getpid() for n in rep.DEFAULT_STUDIES
                                               if n not in ("gait", "sim_to_real", "timing"))
    assert result.failed == ("timing", "sim_to_real")
    meta = json.loads((tmp_path / "a" / "reproduce.json").read_text())
    assert "sim_to_real broke" in meta["studies"]["sim_to_real"]["data"]["error"]
    serial = rep.reproduce(tmp_path / "b", quick=True, workers=1, progress=False)
    assert all(o.data.get("pid") in (None, os.getpid()) for o in serial.outputs)


def test_bad_input_in_the_second_process_is_raised(tmp_path, monkeypatch):
    import cr_design.reproduce as rep
    from cr_design.errors import InputError

    monkeypatch.setattr(rep, "run_study", _fake_study(bad_input=("gait",)))
    with pytest.raises(InputError, match="gait: bad input"):
        rep.reproduce(tmp_path / "a", quick=True, workers=2, progress=False)


def _small_figure():
    from cr_design.plotting.style import figure

    fig, ax = figure(width_in=2.0, height_in=1.5)
    ax.plot([0, 1], [0, 1])
    return fig


def test_one_figure_writer_keeps_each_callers_resolution(tmp_path):
    """Commands write at 150 dpi, studies at 200 dpi (PNG and a vector PDF), through one function."""
    from PIL import Image

    from cr_design.errors import InputError
    from cr_design.plotting import save_figure
    from cr_design.studies.common import write_figure

    save_figure(_small_figure(), tmp_path / "cli" / "shape.png")
    fig = write_figure(_small_figure(), tmp_path, "k", "caption")
    assert fig == Figure("k", "caption", "figures/k.png", "figures/k.pdf")
    assert (tmp_path / "figures" / "k.pdf").read_bytes().startswith(b"%PDF")
    for path, dpi in ((tmp_path / "cli" / "shape.png", 150), (tmp_path / "figures" / "k.png", 200)):
        assert Image.open(path).info["dpi"] == pytest.approx((dpi, dpi), abs=0.5), path
    with pytest.raises(InputError, match=r"^--plot: cannot write .*shape\.xyz"):
        save_figure(_small_figure(), tmp_path / "shape.xyz")


@pytest.mark.parametrize("contents", ["report", "build files"])
def test_out_dir_check_refuses_a_file_and_a_full_folder(tmp_path, contents):
    from cr_design.errors import InputError
    from cr_design.io import check_out_dir

    (tmp_path / "f").write_text("x")
    with pytest.raises(InputError, match=r"^--out: '.*f' is a file; expected a folder$"):
        check_out_dir(tmp_path / "f", True, contents)
    with pytest.raises(InputError, match=f"is not empty; pass --force to overwrite its {contents}$"):
        check_out_dir(tmp_path, False, contents)
    assert check_out_dir(tmp_path, True, contents) == tmp_path
    assert check_out_dir(tmp_path / "new", False, contents) == tmp_path / "new" and not (tmp_path / "new").exists()


def test_reproduce_refuses_a_previous_run_without_force(tmp_path, capsys):
    (tmp_path / "report.md").write_text("old")
    assert main(["reproduce", "--quick", "--out", str(tmp_path)]) == 2
    assert "pass --force to overwrite its report" in capsys.readouterr().err
    assert (tmp_path / "report.md").read_text() == "old"
