"""Property tests: random designs, target specs, CSV targets, points CSVs, log lines and raw bytes
are either accepted (a valid object) or refused with a one-line InputError; nothing else escapes."""

from __future__ import annotations

import json
import math

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from cr_design import reading
from cr_design.errors import InputError

SETTINGS = settings(max_examples=150, deadline=None, derandomize=True,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])

_json_scalars = st.one_of(st.none(), st.booleans(), st.integers(-10**6, 10**6),
                          st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=8))
_json = st.recursive(_json_scalars, lambda c: st.one_of(st.lists(c, max_size=6),
                                                        st.dictionaries(st.text(max_size=8), c, max_size=5)),
                     max_leaves=20)
_number = st.one_of(st.integers(-100, 400), st.floats(-1e3, 1e3), st.floats(allow_nan=True, allow_infinity=True),
                    st.text(max_size=3), st.none(), st.booleans())


def _refused_cleanly(exc: InputError) -> None:
    msg = str(exc)
    assert msg and "\n" not in msg


@st.composite
def design_dicts(draw):
    """Mostly plausible design objects with random mistakes in any field."""
    n = draw(st.integers(0, 60))
    obj = {"segments_mm": draw(st.one_of(st.lists(_number, min_size=n, max_size=n),
                                         st.lists(st.floats(0.5, 100), min_size=1, max_size=12), _json))}
    if draw(st.booleans()):
        obj["crossings"] = draw(st.one_of(st.lists(st.integers(-2, 14), max_size=4), _json))
    if draw(st.booleans()):
        obj["winding_mm"] = draw(_number)
    if draw(st.booleans()):
        obj["rod"] = draw(st.one_of(st.fixed_dictionaries({"diameter_mm": _number}), _json))
    if draw(st.booleans()):
        obj["discs"] = draw(st.one_of(st.fixed_dictionaries({"radius_mm": _number}), _json))
    if draw(st.booleans()):
        obj["poses"] = draw(st.one_of(st.lists(st.fixed_dictionaries({"target": st.sampled_from(["circle", "", "x"]),
                                                                      "winding_mm": _number}), max_size=3), _json))
    if draw(st.integers(0, 9)) == 0:
        obj[draw(st.text(max_size=6))] = draw(_json)
    return obj


@SETTINGS
@given(design_dicts())
def test_design_objects_are_accepted_or_refused_in_one_line(obj):
    from cr_design.io import design_from_dict, design_to_dict

    try:
        d = design_from_dict(obj)
    except InputError as exc:
        _refused_cleanly(exc)
        return
    assert 1 <= d.n_segments <= 50 and all(v >= 1.0 for v in d.segments_mm)
    assert abs(d.winding_mm) < d.tendon_length_mm
    assert design_from_dict(json.loads(json.dumps(design_to_dict(d)))) == d  # round trip


_spec_parts = st.sampled_from(["circle", "clothoid", "lemniscate", "two-half-circles", "sine", "hf", "inchworm",
                               "csv", "curvature", "spiral", ""])
_options = st.lists(st.tuples(st.sampled_from(["turn_deg", "ratio", "b", "c1", "c2", "waves", "x", ""]),
                              st.one_of(st.floats(allow_nan=True, allow_infinity=True).map(repr), st.text(max_size=4))),
                    max_size=3)


@SETTINGS
@given(_spec_parts, _options, st.one_of(st.floats(1.0, 1e4), st.floats(allow_nan=True, allow_infinity=True)))
def test_target_specs_are_accepted_or_refused_in_one_line(family, options, length):
    from cr_design.targets import make_target

    spec = family + (":" + ",".join(f"{k}={v}" for k, v in options) if options else "")
    try:
        t = make_target(spec, length)
    except InputError as exc:
        _refused_cleanly(exc)
        return
    s = np.linspace(0.0, t.length_mm, 50)
    xy = t.points(s)
    assert np.all(np.isfinite(xy)) and np.allclose(xy[0], 0.0, atol=1e-9)
    assert math.isclose(float(np.sum(np.hypot(*np.diff(t.points(np.linspace(0, t.length_mm, 2001)), axis=0).T))),
                        t.length_mm, rel_tol=2e-3)


_cell = st.one_of(st.floats(-1e4, 1e4).map(lambda v: f"{v:.6g}"), st.text(max_size=5),
                  st.sampled_from(["nan", "inf", "-inf", "1e999", "", " ", "x"]))
_rows = st.lists(st.lists(_cell, min_size=0, max_size=4), max_size=30)


@SETTINGS
@given(rows=_rows, header=st.booleans(), kind=st.sampled_from(["csv", "curvature"]))
def test_csv_targets_are_accepted_or_refused_in_one_line(tmp_path_factory, rows, header, kind):
    from cr_design.targets import make_target

    text = ("x,y\n" if header else "") + "\n".join(",".join(r) for r in rows)
    p = tmp_path_factory.mktemp("csv") / "t.csv"
    p.write_text(text, encoding="utf-8")
    try:
        t = make_target(f"{kind}:{p}", 180.0)
    except InputError as exc:
        _refused_cleanly(exc)
        return
    assert t.length_mm == 180.0 and np.all(np.isfinite(t.points(np.linspace(0, 180, 20))))


_labels = st.sampled_from(["base", "axis", "scale_start", "scale_end", "p1", "p2", "p3", "p4", "p5", "p6", "p0",
                           "P7", "label", "x", ""])


@SETTINGS
@given(st.lists(st.tuples(_labels, _cell, _cell), max_size=14), st.booleans(),
       st.one_of(st.none(), st.floats(allow_nan=True, allow_infinity=True).map(repr)))
def test_points_csvs_are_accepted_or_refused_in_one_line(rows, header, scale):
    from cr_design.measure.points import format_points_csv, parse_points_csv

    text = (f"# scale_mm = {scale}\n" if scale is not None else "") + ("label,x,y\n" if header else "")
    text += "\n".join(",".join(r) for r in rows)
    try:
        pts = parse_points_csv(text)
    except InputError as exc:
        _refused_cleanly(exc)
        return
    again = parse_points_csv(format_points_csv(pts))
    assert np.allclose(again.points_px, pts.points_px, atol=1e-3)


_records = st.one_of(_json, st.fixed_dictionaries({"type": st.sampled_from(["motion", "measurement", "x"]),
                                                   "time": st.text(max_size=4)},
                                                  optional={"E_target_percent": _number, "winding_mm": _number,
                                                            "design": _json, "points": _number}))


@SETTINGS
@given(lines=st.lists(st.one_of(_records.map(lambda r: json.dumps(r, allow_nan=True)), st.text(max_size=20)),
                     max_size=12))
def test_log_lines_are_read_and_reported_or_refused_in_one_line(tmp_path_factory, lines):
    from cr_design.explog import read_records
    from cr_design.measure.report import format_table, group_records, report_rows, summarize

    p = tmp_path_factory.mktemp("log") / "exp.jsonl"
    p.write_text("\n".join(lines) + "\n", encoding="utf-8")
    try:
        records = read_records(p)
    except InputError as exc:
        _refused_cleanly(exc)
        return
    assert all(isinstance(r, dict) for r in records)
    rows = report_rows(records)
    format_table(rows)
    summarize(rows)
    group_records(records)


@SETTINGS
@given(st.binary(max_size=300))
def test_raw_bytes_decode_or_are_refused_in_one_line(data):
    try:
        text = reading.decode_text(data, "f.json")
    except InputError as exc:
        _refused_cleanly(exc)
        return
    assert text == data.decode("utf-8-sig")
    try:
        reading.loads_json(text, "f.json")
    except InputError as exc:
        _refused_cleanly(exc)
