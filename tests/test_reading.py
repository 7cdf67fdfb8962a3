"""The one file-reading helper, and every command answering a corpus of bad files with exit 2."""

from __future__ import annotations

import json
import time

import pytest

from cr_design import reading
from cr_design.cli import main
from cr_design.errors import InputError
from tests.conftest import DESIGNS

GOOD = {"schema_version": 1, "segments_mm": [50, 15, 20, 25, 30, 40], "winding_mm": 37}
GOOD_TEXT = json.dumps(GOOD)


def _corpus() -> dict[str, tuple[bytes, str]]:
    """Bad file contents and the words the one-line message must contain."""
    return {
        "utf16_bom": (GOOD_TEXT.encode("utf-16"), "UTF-16"),
        "utf16_no_bom": (GOOD_TEXT.encode("utf-16-le"), "UTF-16"),
        "utf32": (GOOD_TEXT.encode("utf-32"), "UTF-32"),
        "binary": (bytes(range(256)) * 8, "binary"),
        "latin1": ('{"segments_mm": [50, 50], "name": "caf\xe9"}'.encode("latin-1"), "not UTF-8"),
        "deep_array": (b"[" * 50_000 + b"]" * 50_000, "nested"),
        "deep_object": (b'{"segments_mm": [50], "rod": ' + b'{"a": ' * 3000 + b"1" + b"}" * 3001, "nested"),
        "huge_int": (b'{"segments_mm": [50, 50], "crossings": [' + b"9" * 5000 + b"]}", "not valid JSON"),
        "truncated": (GOOD_TEXT[:20].encode(), "not valid JSON"),
        "empty": (b"", "not valid JSON"),
    }


CORPUS = _corpus()


@pytest.mark.parametrize("name", sorted(CORPUS))
def test_helper_refuses_bad_files_naming_the_file(name, tmp_path):
    data, words = CORPUS[name]
    p = tmp_path / f"{name}.json"
    p.write_bytes(data)
    with pytest.raises(InputError, match=words) as exc:
        reading.read_json(p, "design")
    msg = str(exc.value)
    assert "\n" not in msg and f"{name}.json" in msg and msg.startswith("design: ")


def test_helper_accepts_utf8_with_and_without_bom(tmp_path):
    for prefix in (b"", b"\xef\xbb\xbf"):
        p = tmp_path / "d.json"
        p.write_bytes(prefix + '{"name": "Zoë", "segments_mm": [50]}'.encode())
        assert reading.read_json(p) == {"name": "Zoë", "segments_mm": [50]}


def test_helper_size_cap(tmp_path):
    p = tmp_path / "big.csv"
    p.write_bytes(b"1,2\n" * 300)
    assert len(reading.read_text(p, "csv", max_bytes=1200).splitlines()) == 300
    with pytest.raises(InputError, match="too large"):
        reading.read_text(p, "csv", max_bytes=1199)


def test_helper_folder_and_missing(tmp_path):
    with pytest.raises(InputError, match="is a folder"):
        reading.read_text(tmp_path, "design")
    with pytest.raises(InputError, match="no such file"):
        reading.read_text(tmp_path / "nope.json", "design")


@pytest.mark.parametrize("text,depth", [
    ("1", 0), ("[]", 1), ('{"a": [1, {"b": []}]}', 4), ('["[[[[", "]]"]', 1), ('"\\"[[["', 0),
    ('[' * 40 + ']' * 40, 40),
])
def test_json_depth_ignores_brackets_in_strings(text, depth):
    assert reading.json_depth(text) == depth


def test_depth_cap_is_inclusive(tmp_path):
    ok = "[" * reading.MAX_JSON_DEPTH + "]" * reading.MAX_JSON_DEPTH
    assert reading.loads_json(ok, "f") is not None
    with pytest.raises(InputError, match="nested 33 levels"):
        reading.loads_json("[" + ok + "]", "f")


# -- every command, every bad file ---------------------------------------------------------------

def _design_commands(path: str, tmp) -> list[list[str]]:
    return [
        ["check", path],
        ["simulate", path],
        ["verify", path],
        ["build", path, "--out", str(tmp / "build")],
        ["view", path, "--out", str(tmp / "view.html")],
        ["hw", "wind", path, "--port", str(tmp / "no-port")],
        ["hw", "measure", path, "--points", str(DESIGNS.parent / "measurements" / "table2_circle_points.csv")],
    ]


def _other_commands(path: str, tmp) -> list[list[str]]:
    design = str(DESIGNS / "table2_circle.json")
    return [
        ["target", f"csv:{path}", "--length", "180"],
        ["target", f"curvature:{path}", "--length", "180"],
        ["simulate", design, "--target", f"csv:{path}"],
        ["optimize", "--target", f"csv:{path}", "--out", str(tmp / "opt")],
        ["build", design, "--out", str(tmp / "b2"), "--calibration", path],
        ["hw", "wind", design, "--port", str(tmp / "no-port"), "--calibration", path],
        ["hw", "measure", design, "--points", path],
        ["hw", "measure", design, "--photo", path],
        ["hw", "report", path],
        ["simulate", design, "--calibration", path],
        ["verify", design, "--calibration", path],
        ["optimize", "--target", "circle", "--calibration", path, "--out", str(tmp / "opt2")],
        ["calibrate", path, "--out", str(tmp / "cal.json")],
        ["hw", "emulate", "--prototype", path, "--camera", str(tmp / "cam")],
    ]


@pytest.mark.parametrize("name", sorted(CORPUS))
def test_every_command_answers_a_bad_file_with_one_line_and_exit_2(name, tmp_path, capsys):
    data, _ = CORPUS[name]
    p = tmp_path / f"{name}.dat"
    p.write_bytes(data)
    for argv in _design_commands(str(p), tmp_path) + _other_commands(str(p), tmp_path):
        t0 = time.perf_counter()
        code = main(argv)
        err = capsys.readouterr().err
        if argv[:2] == ["hw", "report"] and name in ("empty", "truncated"):
            assert code == 0 and err == ""  # an empty log, or one whose torn last line is skipped: a real answer
            continue
        assert code == 2, (argv, err)
        assert err.count("\n") == 1 and err.startswith("cr-design: error: "), (argv, err)
        assert time.perf_counter() - t0 < 30.0, argv


def test_resume_from_a_bad_checkpoint(tmp_path, capsys):
    (tmp_path / "checkpoint.json").write_bytes(CORPUS["utf16_bom"][0])
    assert main(["optimize", "--resume", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "UTF-16" in err and err.count("\n") == 1


def test_a_log_line_that_is_not_an_object(tmp_path, capsys):
    log = tmp_path / "exp.jsonl"
    log.write_text('{"type": "motion", "time": "t"}\n[1, 2, 3]\n{"type": "motion"}\n')
    assert main(["hw", "report", str(log)]) == 2
    assert "line 2 is not a JSON object" in capsys.readouterr().err


def test_a_design_with_a_bom_solves(tmp_path, capsys):
    p = tmp_path / "bom.json"
    p.write_bytes(b"\xef\xbb\xbf" + GOOD_TEXT.encode())
    assert main(["check", str(p)]) == 0
    assert "length L       180 mm" in capsys.readouterr().out


def _bomb_png(path) -> None:
    from PIL import Image

    Image.new("1", (10_000, 6_000)).save(path)  # 60 megapixels in a few kB


@pytest.mark.parametrize("kind", ["truncated_jpeg", "bomb_png", "text"])
def test_bad_photos(kind, tmp_path, capsys):
    photo = DESIGNS.parent / "measurements" / "table2_circle_photo.jpg"
    p = tmp_path / "photo.png"
    if kind == "truncated_jpeg":
        p.write_bytes(photo.read_bytes()[: photo.stat().st_size // 3])
    elif kind == "bomb_png":
        _bomb_png(p)
    else:
        p.write_text("label,x,y\n")
    t0 = time.perf_counter()
    assert main(["hw", "measure", str(DESIGNS / "table2_circle.json"), "--photo", str(p)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--photo" in err and "photo.png" in err
    assert time.perf_counter() - t0 < 30.0
    if kind == "bomb_png":
        assert "megapixels" in err
