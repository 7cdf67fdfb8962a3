"""K motors, one channel each: the protocol per channel, the C logic against its mirror, the
emulator over a real pty, the driver's per-motor moves and records, and the firmware build."""

from __future__ import annotations

import shutil

import numpy as np
import pytest

from cr_design.errors import InputError
from cr_design.explog import motion_motors, read_records
from cr_design.hardware import controller as pyctl
from cr_design.hardware import protocol as pr
from cr_design.hardware.driver import Controller, HardwareError
from cr_design.hardware.emulator import Emulator, FaultConfig, Motor, MotorModel
from cr_design.hardware.firmware import build_avr_firmware, build_host_library, host_compiler
from cr_design.hardware.motion import move_winding, move_windings
from cr_design.hardware.pulley import Calibration

pytestmark = pytest.mark.hardware

FAST = {"timeout_s": 0.2, "retries": 2, "poll_s": 0.02}
TOL = pyctl.TOL


@pytest.fixture(scope="module")
def fw_libs(tmp_path_factory):
    if host_compiler() is None:
        pytest.skip("no host C compiler (gcc) to build the firmware logic")
    folder = tmp_path_factory.mktemp("fw")
    return {k: build_host_library(folder, n_motors=k) for k in (1, 2, 4)}


# -- the protocol ----------------------------------------------------------------------------
@pytest.mark.parametrize("channel", [0, 1, 3])
@pytest.mark.parametrize("cmd,args", [("STAT", ()), ("MOVE", (-2**31,)), ("MOVE", (3519,)), ("HOME", ()),
                                      ("STOP", ()), ("ZERO", ()), ("LIM", (-17118, 17118)),
                                      ("LIM", (-2**31, 2**31 - 1))])
def test_request_round_trip_per_channel(channel, cmd, args):
    frame = pr.encode_request(255, cmd, *args, channel=channel)
    assert len(frame) <= pr.MAX_FRAME
    req = pr.decode_request(frame)
    assert req.channel_args() == (channel, args)
    legacy = pr.decode_request(pr.encode_request(255, cmd, *args))
    assert legacy.channel_args() == (None, args)  # the one-motor frame: no channel (channel 0)


@pytest.mark.parametrize("cmd,args,channel", [("HB", (500,), 1), ("ID", (), 0), ("MOVE", (5,), 4),
                                              ("MOVE", (5,), -1), ("STAT", (), True)])
def test_a_channel_where_none_is_allowed_is_refused(cmd, args, channel):
    with pytest.raises(pr.ProtocolError, match="channel"):
        pr.encode_request(1, cmd, *args, channel=channel)


# -- the logic: C against Python, K motors ---------------------------------------------------
def _line(seq: int, cmd: str, *args: int) -> bytes:
    body = " ".join([str(seq), cmd, *map(str, args)]).encode()
    return b"$" + body + b"*" + f"{pr.crc8(body):02X}".encode()


@pytest.mark.parametrize("k,seed", [(2, 0), (2, 1), (4, 2)])
def test_c_and_python_logic_agree_with_k_motors(fw_libs, k, seed):
    from cr_design.hardware.firmware import FirmwareLogic

    rng = np.random.default_rng(seed)
    py, fw = pyctl.ControllerLogic(k), FirmwareLogic(fw_libs[k], n_motors=k)
    m_py = [Motor(MotorModel()) for _ in range(k)]
    m_fw = [Motor(MotorModel()) for _ in range(k)]
    for line in (_line(1, "HB", 10000), _line(2, "LIM", 1, -2000, 2000)):
        assert py.handle_line(line) == fw.handle_line(line)
    codes = set()
    for t in range(4000):
        m_py[k - 1].jammed = m_fw[k - 1].jammed = 1500 <= t < 2000
        if t % 25 == 0:
            ch = int(rng.integers(-1, k + 1))  # -1 and k are bad channels
            cmd = str(rng.choice(["MOVE", "STAT", "STOP", "LIM", "HOME", "ZERO"]))
            extra = {"MOVE": [int(rng.integers(-3000, 3000))], "LIM": [-2500, 2500]}.get(cmd, [])
            args = extra if rng.random() < 0.3 else [ch, *extra]
            line = _line(int(rng.integers(0, 256)), cmd, *args)
            a, b = py.handle_line(line), fw.handle_line(line)
            assert a == b, (t, line)
            codes.add(pr.decode_reply(a).error)
        u_py, u_fw = py.tick_all([m.counts for m in m_py]), fw.tick_all([m.counts for m in m_fw])
        assert u_py == u_fw, t
        for m, u in zip(m_py, u_py):
            m.step(u, 1e-3)
        for m, u in zip(m_fw, u_fw):
            m.step(u, 1e-3)
    assert [m.counts for m in m_py] == [m.counts for m in m_fw]
    assert pr.ErrorCode.BAD_CHANNEL in codes and pr.ErrorCode.LIMIT in codes
    assert len({m.counts for m in m_py}) > 1  # the motors went different ways


@pytest.mark.parametrize("backend", ["python", "firmware"])
def test_one_motor_frames_on_a_two_motor_controller_mean_motor_0(fw_libs, backend):
    from cr_design.hardware.firmware import FirmwareLogic

    logic = pyctl.ControllerLogic(2) if backend == "python" else FirmwareLogic(fw_libs[2], n_motors=2)
    motors = [Motor(MotorModel()), Motor(MotorModel())]
    assert logic.handle_line(_line(1, "HB", 10000)) == pr.encode_reply(1, 0)
    assert logic.handle_line(_line(2, "MOVE", 800)) == pr.encode_reply(2, 0)
    assert logic.handle_line(_line(3, "MOVE", 1, -600)) == pr.encode_reply(3, 0)
    for _ in range(1500):
        for m, u in zip(motors, logic.tick_all([m.counts for m in motors])):
            m.step(u, 1e-3)
    st0 = pr.Status.from_reply(pr.decode_reply(logic.handle_line(_line(4, "STAT"))))
    st1 = pr.Status.from_reply(pr.decode_reply(logic.handle_line(_line(5, "STAT", 1))))
    assert abs(st0.position_counts - 800) <= TOL and abs(st1.position_counts + 600) <= TOL
    assert logic.handle_line(_line(6, "CHAN")) == pr.encode_reply(6, 0, 2)
    assert logic.handle_line(_line(7, "STAT", 2)) == pr.encode_reply(7, pr.ErrorCode.BAD_CHANNEL)
    # STOP without a channel stops every motor
    for ch in (0, 1):
        logic.handle_line(_line(8, "MOVE", ch, 5000))
    logic.tick_all([m.counts for m in motors])
    assert logic.handle_line(_line(9, "STOP")) == pr.encode_reply(9, 0)
    for ch in (0, 1):
        st = pr.Status.from_reply(pr.decode_reply(logic.handle_line(_line(10, "STAT", ch))))
        assert st.state == pr.State.IDLE and st.target_counts == st.position_counts


def test_heartbeat_loss_stops_every_moving_motor():
    logic = pyctl.ControllerLogic(3)
    logic.handle_line(_line(1, "HB", 100))
    logic.handle_line(_line(2, "MOVE", 0, 50000))
    logic.handle_line(_line(3, "MOVE", 2, -50000))
    for _ in range(101):
        duties = logic.tick_all([0, 0, 0])
    assert duties == [0, 0, 0]
    faults = [(ch.state, ch.fault) for ch in logic.channels]
    assert faults == [(pr.State.FAULT, pr.Fault.HEARTBEAT), (pr.State.IDLE, pr.Fault.NONE),
                      (pr.State.FAULT, pr.Fault.HEARTBEAT)]


@pytest.mark.parametrize("n", [0, 5, True, 2.0])
def test_bad_motor_counts_are_refused(n):
    with pytest.raises(InputError, match=r"^--motors: must be an integer in 1\.\.4"):
        Emulator(n_motors=n)


# -- the emulator over a real pty, through the driver -----------------------------------------
@pytest.mark.parametrize("k,backend", [(2, "python"), (3, "python"), (2, "firmware")])
def test_emulator_moves_k_motors_within_their_own_limits(k, backend, fw_libs):
    targets = [900, -700, 1500][:k]
    with Emulator(n_motors=k, backend=backend) as emu, Controller(emu.port, **FAST) as ctl:
        assert ctl.n_motors == k
        for m in range(k):
            ctl.set_limits(-1000 * (m + 1), 1000 * (m + 1), channel=m)
        for m, t in enumerate(targets):
            ctl.move_to(t, channel=m)
        finals = ctl.wait_all_idle(tuple(range(k)), timeout_s=10)
        for st, motor, t in zip(finals, emu.motors, targets):
            assert st.state == pr.State.IDLE and abs(st.position_counts - t) <= TOL and abs(motor.counts - t) <= TOL
        # each motor's limits are its own: 1500 is inside motor 1's (+-2000), outside motor 0's (+-1000)
        with pytest.raises(HardwareError, match="on channel 0: LIMIT") as err:
            ctl.move_to(1500, channel=0)
        assert err.value.kind == "refused"
        ctl.move_to(1500, channel=1)
        assert abs(ctl.wait_idle(10, channel=1).position_counts - 1500) <= TOL
        assert abs(ctl.status(0).position_counts - 900) <= TOL  # motor 0 stayed


def test_a_stalled_motor_stops_them_all():
    with Emulator(FaultConfig("stall", stall_after_counts=300), n_motors=2) as emu:
        with Controller(emu.port, **FAST) as ctl:
            ctl.move_to(200, channel=0)  # stops short of the stall
            ctl.move_to(3000, channel=1)
            with pytest.raises(HardwareError, match="^motor 1: motor stalled") as err:
                ctl.wait_all_idle((0, 1), timeout_s=10)
            assert err.value.kind == "stall" and "\n" not in str(err.value)
            assert [ch.state for ch in emu.logic.channels] == [pr.State.IDLE, pr.State.IDLE]


def test_a_bad_channel_and_too_many_motors_are_one_line_input_errors():
    with Emulator(n_motors=2) as emu, Controller(emu.port, **FAST) as ctl:
        with pytest.raises(InputError, match=r"^channel: must be in 0\.\.1 \(the controller on .* drives 2"):
            ctl.move_to(10, channel=2)
        with pytest.raises(InputError, match=r"^motors: the design needs 3 motors, .* drives 2"):
            ctl.require_motors(3)
        assert ctl.request("MOVE", 10, channel=3).error == pr.ErrorCode.BAD_CHANNEL  # the controller refuses it too


def test_a_one_motor_controller_without_chan_counts_as_one_motor():
    """A controller of before several motors answers CHAN with UNKNOWN_COMMAND: one motor."""
    with Emulator() as emu:
        real = emu.logic.handle_line

        def old_firmware(line: bytes):
            req = pr.decode_request(line) if line.startswith(b"$") else None
            if req is not None and req.command == "CHAN":
                return pr.encode_reply(req.seq, pr.ErrorCode.UNKNOWN_COMMAND)
            return real(line)

        emu.logic.handle_line = old_firmware
        with Controller(emu.port, **FAST) as ctl:
            assert ctl.n_motors == 1
            ctl.move_to(400)
            assert abs(ctl.wait_idle(10).position_counts - 400) <= TOL
        assert all(b"MOVE 400*" in r or b" MOVE " not in r for r in emu.requests)  # the one-motor frame


def test_move_windings_logs_one_winding_and_count_per_motor(tmp_path):
    log = tmp_path / "log.jsonl"
    cals = (Calibration(5.0), Calibration(4.0, direction=-1))
    with Emulator(n_motors=2) as emu, Controller(emu.port, **FAST) as ctl:
        for m in (0, 1):
            ctl.status(m)
        res = move_windings(ctl, cals, (12.0, 7.5), limits_counts=((-5000, 5000), (-5000, 5000)), timeout_s=10,
                            log=log, record={"command": "wind"})
        assert [r.status for r in res] == ["ok", "ok"]
        assert [abs(r.reached_winding_mm - w) <= (TOL + 0.5) / c.counts_per_mm for r, w, c in zip(res, (12.0, 7.5), cals)] == [True] * 2
        assert emu.motors[1].counts < 0  # direction -1: positive winding, negative counts
        with pytest.raises(InputError, match="needs 3 motors"):
            move_windings(ctl, (cals[0],) * 3, (1.0,) * 3, limits_counts=((-9, 9),) * 3)
    (rec,) = read_records(log)
    motors = motion_motors(rec)
    assert [m["motor"] for m in motors] == [0, 1]
    assert [m["commanded_winding_mm"] for m in motors] == [12.0, 7.5]
    assert [m["commanded_counts"] for m in motors] == [cal.mm_to_counts(w) for cal, w in zip(cals, (12.0, 7.5))]
    assert [abs(m["encoder_counts"] - m["commanded_counts"]) <= TOL for m in motors] == [True, True]
    assert [m["direction"] for m in motors] == ["wind", "wind"]
    assert motors[1]["calibration"]["direction"] == -1 and rec["status"] == "ok"


def test_a_one_motor_motion_keeps_the_one_motor_record(tmp_path):
    log = tmp_path / "log.jsonl"
    with Emulator() as emu, Controller(emu.port, **FAST) as ctl:
        ctl.status()
        move_windings(ctl, (Calibration(),), (3.0,), limits_counts=((-5000, 5000),), timeout_s=10, log=log)
        move_winding(ctl, Calibration(), 4.0, limits_counts=(-5000, 5000), timeout_s=10, log=log)
    a, b = read_records(log)
    assert "motors" not in a and set(a) - {"time", "duration_s"} == set(b) - {"time", "duration_s"}
    assert motion_motors(a)[0]["commanded_winding_mm"] == 3.0 and motion_motors(b)[0]["motor"] == 0


# -- the firmware for the board ----------------------------------------------------------------
needs_avr = pytest.mark.skipif(shutil.which("avr-gcc") is None, reason="avr-gcc not installed")


@needs_avr
@pytest.mark.parametrize("k", [1, 2])
@pytest.mark.parametrize("bridge", ["TB6612FNG", "DRV8833"])
def test_firmware_builds_for_k_motors(tmp_path, k, bridge):
    import subprocess

    elf = build_avr_firmware(tmp_path, n_motors=k, bridge=bridge)
    assert elf.is_file()
    size = shutil.which("avr-size")
    if size:
        out = subprocess.run([size, str(elf)], capture_output=True, text=True).stdout.splitlines()[1].split()
        text, data, bss = int(out[0]), int(out[1]), int(out[2])
        assert text + data < 32 * 1024 - 512 and data + bss < 2048 - 256
    symbols = subprocess.run([shutil.which("avr-nm") or "avr-nm", str(elf)], capture_output=True, text=True).stdout
    assert ("T __vector_4\n" in symbols) == (k == 2)  # the PCINT1 handler: motor 1's encoder


@needs_avr
def test_the_board_refuses_more_motors_than_its_pins(tmp_path):
    with pytest.raises(InputError, match=r"^--motors: must be an integer in 1\.\.2, got 3"):
        build_avr_firmware(tmp_path, n_motors=3)
