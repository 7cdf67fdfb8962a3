"""The frame codec (pure functions), the calibration and the soft limits."""

from __future__ import annotations

import json
import math
import re

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cr_design.design import Design
from cr_design.errors import InputError
from cr_design.hardware import protocol as pr
from cr_design.hardware.limits import WindingLimits, allowed_range_mm, check_winding, counts_range
from cr_design.hardware.pulley import Calibration, load_pulley, radius_from_measurement
from cr_design.io import load_design
from tests.conftest import DESIGNS, PUBLISHED

pytestmark = pytest.mark.hardware


def test_crc8_check_value():
    # CRC-8/SMBUS (poly 0x07, init 0): the catalogue's check value for "123456789" is 0xF4
    assert pr.crc8(b"123456789") == 0xF4
    assert pr.crc8(b"") == 0


@pytest.mark.parametrize("seq,cmd,args", [(1, "ID", ()), (255, "MOVE", (-2**31,)), (0, "LIM", (-5, 2**31 - 1)),
                                          (7, "HB", (500,)), (42, "STAT", ())])
def test_request_round_trip(seq, cmd, args):
    frame = pr.encode_request(seq, cmd, *args)
    assert frame.endswith(b"\n") and len(frame) <= pr.MAX_FRAME
    req = pr.decode_request(frame)
    assert (req.seq, req.command, req.args) == (seq, cmd, args)


@settings(max_examples=200, deadline=None)
@given(seq=st.integers(0, 255), err=st.sampled_from(list(pr.ErrorCode)),
       fields=st.lists(st.integers(pr.INT32_MIN, pr.INT32_MAX), max_size=4))
def test_reply_round_trip(seq, err, fields):
    rep = pr.decode_reply(pr.encode_reply(seq, err, *fields))
    assert rep.seq == seq and rep.error == err and rep.ok == (err == 0) and rep.ints() == tuple(fields)


@settings(max_examples=300, deadline=None)
@given(seq=st.integers(0, 255), target=st.integers(pr.INT32_MIN, pr.INT32_MAX), pos=st.integers(0, 40), bit=st.integers(0, 6))
def test_any_single_bit_error_is_detected(seq, target, pos, bit):
    frame = bytearray(pr.encode_request(seq, "MOVE", target))
    i = 1 + pos % (len(frame) - 2)  # any byte between the start character and the newline
    frame[i] ^= 1 << bit
    with pytest.raises(pr.ProtocolError):
        pr.decode_request(bytes(frame))


def _with_crc(start: bytes, body: bytes) -> bytes:
    return start + body + b"*" + f"{pr.crc8(body):02X}".encode() + b"\n"


@pytest.mark.parametrize("frame", [
    b"", b"\n", b"1 ID*C1\n", b"$1 ID\n", b"$1 ID*C\n", b"$1 ID*ZZ\n",
    _with_crc(b"$", b"1 ID").lower(),  # lower-case hex digits
    _with_crc(b"$", b"1  ID"), _with_crc(b"$", b"1 ID "), _with_crc(b"$", b"ID"),
    _with_crc(b"$", b"256 ID"), _with_crc(b"$", b"-1 ID"), _with_crc(b"$", b"1 MOVE 1.5"),
    _with_crc(b"$", b"1 MOVE --5"), _with_crc(b"$", b"1 MOVE 12345678901"), _with_crc(b"$", b"1 ID\tX"),
    _with_crc(b"$", b"1 MOVE " + b"1" * 60), b"$1 ID*C1\xff\n", _with_crc(b"!", b"1 OK 0"),
])
def test_bad_request_frames_are_refused(frame):
    with pytest.raises(pr.ProtocolError):
        pr.decode_request(frame)


@pytest.mark.parametrize("body", [b"1 OK 3", b"1 ER 0", b"1 MAYBE 0", b"1 ER 99", b"1 OK"])
def test_inconsistent_replies_are_refused(body):
    with pytest.raises(pr.ProtocolError):
        pr.decode_reply(_with_crc(b"!", body))


@pytest.mark.parametrize("bad", [("ID", (1,)), ("MOVE", ()), ("MOVE", (2**31,)), ("MOVE", (True,)), ("NOPE", ())])
def test_encode_refuses_bad_requests(bad):
    cmd, args = bad
    with pytest.raises((pr.ProtocolError, ValueError)):
        pr.encode_request(1, cmd, *args)


def test_status_round_trip():
    s = pr.Status(pr.State.FAULT, pr.Fault.STALL, -1234, 5678, -255)
    assert pr.Status.from_reply(pr.decode_reply(pr.encode_reply(3, 0, *s.fields()))) == s
    with pytest.raises(pr.ProtocolError):
        pr.Status.from_reply(pr.decode_reply(pr.encode_reply(3, 0, 9, 0, 0, 0, 0)))


# -- calibration ---------------------------------------------------------------------------------
@pytest.mark.parametrize("radius,cpr,direction", [(5.0, 2987.76, 1), (3.2, 2987.76, -1), (12.0, 1200.0, 1)])
@pytest.mark.parametrize("w", [-40.0, -0.5, 0.0, 0.01, 37.0, 125.0])
def test_calibration_mm_counts_round_trip(radius, cpr, direction, w):
    cal = Calibration(radius, cpr, direction)
    c = cal.mm_to_counts(w)
    assert isinstance(c, int)
    assert abs(cal.counts_to_mm(c) - w) <= 0.5 / cal.counts_per_mm + 1e-12  # within half a count
    assert math.copysign(1, c) == math.copysign(1, direction * w) or c == 0


def test_calibration_one_turn_is_one_circumference():
    cal = Calibration()
    assert cal.counts_per_output_rev == pytest.approx(12 * 248.98)
    assert cal.mm_to_counts(2 * math.pi * 5.0) == round(12 * 248.98)


def test_calibration_save_load(tmp_path):
    cal = Calibration(4.75, 3000.0, -1)
    p = tmp_path / "cal.json"
    cal.save(p)
    assert json.loads(p.read_text())["schema_version"] == 1
    assert Calibration.load(p) == cal
    assert load_pulley(p) == cal and load_pulley(None) == Calibration()  # no file: the defaults


@pytest.mark.parametrize("obj,field", [({"pulley_radius_mm": 0}, "pulley_radius_mm"),
                                       ({"pulley_radius_mm": "5"}, "pulley_radius_mm"),
                                       ({"counts_per_output_rev": float("inf")}, "counts_per_output_rev"),
                                       ({"direction": 2}, "direction"), ({"radius": 5}, "radius"),
                                       ({"schema_version": 7}, "schema_version"), ([], "object")])
def test_calibration_bad_files(tmp_path, obj, field):
    p = tmp_path / "cal.json"
    p.write_text(json.dumps(obj))
    with pytest.raises(InputError, match=field):
        Calibration.load(p)


def test_calibration_missing_file(tmp_path):
    with pytest.raises(InputError, match="no such file"):
        Calibration.load(tmp_path / "none.json")


@pytest.mark.parametrize("measured,turns,radius,direction", [(31.4159265, 1.0, 5.0, 1), (-15.70796, 0.5, 5.0, -1),
                                                             (60.0, 2.0, 60 / (4 * math.pi), 1)])
def test_radius_from_measurement(measured, turns, radius, direction):
    r, d = radius_from_measurement(measured, turns)
    assert r == pytest.approx(radius, rel=1e-6) and d == direction


# -- limits ----------------------------------------------------------------------------------------
@pytest.mark.parametrize("name", PUBLISHED)
@pytest.mark.parametrize("cal", [Calibration(), Calibration(3.0, 2987.76, -1)])
def test_counts_range_stays_inside_the_tendon_length(name, cal):
    d = load_design(DESIGNS / f"{name}.json")
    lo, hi = counts_range(d, cal)
    l0 = d.tendon_length_mm
    assert abs(cal.counts_to_mm(lo)) < l0 and abs(cal.counts_to_mm(hi)) < l0
    assert abs(cal.counts_to_mm(hi)) > l0 - 2 / cal.counts_per_mm  # and within a count or two of it
    check_winding(d, d.winding_mm)  # the published winding is allowed
    assert lo <= cal.mm_to_counts(d.winding_mm) <= hi


@pytest.mark.parametrize("w,limits,match", [
    (180.0, WindingLimits(), "l0"), (-180.0, WindingLimits(), "l0"), (float("nan"), WindingLimits(), "finite"),
    (50.0, WindingLimits(max_mm=40.0), "--max-winding"), (-5.0, WindingLimits(min_mm=0.0), "--min-winding"),
])
def test_check_winding_refuses(w, limits, match):
    d = Design(segments_mm=(50, 15, 20, 25, 30, 40), winding_mm=37)
    with pytest.raises(InputError, match=match):
        check_winding(d, w, limits)


def test_configured_limits_narrow_the_counts_range():
    d = Design(segments_mm=(50, 15, 20, 25, 30, 40))
    cal = Calibration()
    lo, hi = counts_range(d, cal, WindingLimits(-10.0, 40.0))
    assert (lo, hi) == (cal.mm_to_counts(-10.0), cal.mm_to_counts(40.0))
    assert allowed_range_mm(d, WindingLimits(-10.0, 40.0)) == (-10.0, 40.0)
    with pytest.raises(InputError, match="--min-winding"):
        WindingLimits(5.0, 5.0)


def test_the_frames_in_the_protocol_document_are_valid():
    from tests.conftest import ROOT

    text = (ROOT / "docs" / "protocol.md").read_text()
    frames = re.findall(r"([$!][0-9]+ [A-Z][^*`\n]*\*[0-9A-F]{2})", text)
    assert len(frames) >= 18
    for f in frames:
        (pr.decode_request if f.startswith("$") else pr.decode_reply)(f.encode() + b"\n")
