"""The firmware: its C logic agrees with the Python protocol and controller, and it builds for the AVR.

The host tests compile firmware/src/{protocol,controller}.c with gcc into a shared library and
drive it through ctypes, frame for frame and tick for tick against
cr_design.hardware.controller.ControllerLogic, with the motor model of the emulator in the loop.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess

import numpy as np
import pytest

from cr_design.hardware import controller as pyctl
from cr_design.hardware import protocol as pr
from cr_design.hardware.emulator import Motor, MotorModel
from cr_design.hardware.firmware import FIRMWARE_DIR, build_host_library, host_compiler

pytestmark = pytest.mark.hardware

needs_cc = pytest.mark.skipif(host_compiler() is None, reason="no host C compiler (gcc) to build the firmware logic")


@pytest.fixture(scope="module")
def fw_lib(tmp_path_factory):
    if host_compiler() is None:
        pytest.skip("no host C compiler (gcc) to build the firmware logic")
    return build_host_library(tmp_path_factory.mktemp("fw"))


def _fw(lib):
    from cr_design.hardware.firmware import FirmwareLogic

    return FirmwareLogic(lib)


def test_constants_match_the_c_header():
    header = (FIRMWARE_DIR / "src" / "controller.h").read_text()
    defines = dict(re.findall(r"^#define\s+(\w+)\s+(-?\d+)\s*$", header, flags=re.M))
    names = ["KP_NUM", "KP_DEN", "KD_NUM", "KD_DEN", "UMIN", "UMAX", "TOL", "SETTLE_MS", "STALL_WINDOW_MS",
             "STALL_DUTY", "STALL_COUNTS", "LIM_MARGIN", "LIM_DEFAULT", "HB_DEFAULT_MS", "HB_MIN_MS",
             "HB_MAX_MS", "ERR_CLAMP", "FW_VERSION"]
    for name in names:
        assert int(defines[name]) == getattr(pyctl, name), name
    proto = (FIRMWARE_DIR / "src" / "protocol.h").read_text()
    assert f"#define PROTO_VERSION {pr.PROTOCOL_VERSION}" in proto
    assert f"#define PROTO_MAX_FRAME {pr.MAX_FRAME}" in proto
    for code in pr.ErrorCode:
        assert re.search(rf"= {int(code)},?\s*$", proto, flags=re.M), code.name


def _fuzz_line(rng: np.random.Generator) -> bytes:
    """A random request: valid, valid with odd arguments, or corrupted."""
    kind = rng.integers(0, 6)
    cmds = ["ID", "PING", "STAT", "MOVE", "STOP", "ZERO", "HOME", "LIM", "HB", "NOPE"]
    cmd = cmds[int(rng.integers(0, len(cmds)))]
    n = pr.N_ARGS.get(pr.Command(cmd), 0) if cmd != "NOPE" else 0
    if kind == 0:  # wrong argument count
        n = int(rng.integers(0, 4))
    args = [int(v) for v in rng.integers(-4000, 4000, size=n)]
    if kind == 1 and args:  # out of int32 range
        args[0] = int(rng.choice([2**31, -(2**31) - 1, 9999999999]))
    body = " ".join([str(int(rng.integers(0, 256))), cmd, *map(str, args)]).encode()
    line = b"$" + body + b"*" + f"{pr.crc8(body):02X}".encode()
    if kind == 2:  # one corrupted byte
        i = int(rng.integers(0, len(line)))
        line = line[:i] + bytes([int(rng.integers(0, 256))]) + line[i + 1:]
    elif kind == 3:  # random printable noise or an empty line
        line = bytes(rng.integers(32, 127, size=int(rng.integers(0, 70))).tolist())
    elif kind == 4:
        line = line + b"\r"
    return line


@needs_cc
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_c_and_python_logic_agree_frame_for_frame(fw_lib, seed):
    rng = np.random.default_rng(seed)
    py, fw = pyctl.ControllerLogic(), _fw(fw_lib)
    m_py, m_fw = Motor(MotorModel()), Motor(MotorModel())
    n_frames, faults = 0, set()
    for t in range(8000):
        # a jammed pulley from 2000 to 2600 ms, a silent host from 5000 to 5800 ms
        m_py.jammed = m_fw.jammed = 2000 <= t < 2600
        if t == 2000 or t == 4800:
            for req in [("STOP",), ("HB", 200), ("LIM", -30000, 30000), ("MOVE", py.pos + (20000 if t == 4800 else -3000))]:
                line = pr.encode_request(9, *req)[:-1]
                assert py.handle_line(line) == fw.handle_line(line)
        if t % 40 == 0 and not (2000 <= t < 2600 or 4800 <= t < 5800):
            if rng.random() < 0.5:  # mostly sensible traffic, so that moves really happen
                choices = [("STAT",), ("MOVE", int(rng.integers(-3000, 3000))), ("STOP",), ("PING",)]
                req = choices[int(rng.choice(4, p=[0.6, 0.2, 0.1, 0.1]))]
                line = pr.encode_request(int(rng.integers(0, 256)), *req)[:-1]
            else:
                line = _fuzz_line(rng)
            a, b = py.handle_line(line), fw.handle_line(line)
            assert a == b, (t, line)
            n_frames += a is not None
        u_py, u_fw = py.tick(m_py.counts), fw.tick(m_fw.counts)
        assert u_py == u_fw, t
        m_py.step(u_py, 1e-3)
        m_fw.step(u_fw, 1e-3)
        faults.add(py.fault)
    assert n_frames > 150 and m_py.counts == m_fw.counts
    assert {pr.Fault.STALL, pr.Fault.HEARTBEAT} <= faults


@pytest.fixture(params=["python", "firmware"])
def logic(request, tmp_path_factory):
    """The controller logic: the Python mirror, or the C firmware through ctypes."""
    if request.param == "python":
        return pyctl.ControllerLogic()
    return _fw(request.getfixturevalue("fw_lib"))


def _stat(logic) -> pr.Status:
    return pr.Status.from_reply(pr.decode_reply(logic.handle_line(pr.encode_request(3, "STAT")[:-1])))


@pytest.mark.parametrize("target", [3519, -1200, 8])
def test_logic_reaches_a_target_and_brakes(logic, target):
    motor = Motor(MotorModel())
    assert logic.handle_line(pr.encode_request(1, "HB", 10000)[:-1]) == pr.encode_reply(1, 0)
    assert logic.handle_line(pr.encode_request(2, "MOVE", target)[:-1]) == pr.encode_reply(2, 0)
    for _ in range(3000):
        motor.step(logic.tick(motor.counts), 1e-3)
    st = _stat(logic)
    assert st.state == pr.State.IDLE and st.pwm == 0
    assert abs(st.position_counts - target) <= pyctl.TOL


def test_logic_stops_on_heartbeat_loss(logic):
    motor = Motor(MotorModel())
    logic.handle_line(pr.encode_request(1, "HB", 100)[:-1])
    logic.handle_line(pr.encode_request(2, "MOVE", 100000)[:-1])
    for _ in range(100):
        assert logic.tick(motor.counts) != 0
        motor.step(255, 1e-3)
    assert logic.tick(motor.counts) == 0  # silence > 100 ms while moving: motor off
    st = _stat(logic)
    assert (st.state, st.fault, st.pwm) == (pr.State.FAULT, pr.Fault.HEARTBEAT, 0)
    assert logic.handle_line(pr.encode_request(4, "MOVE", 10)[:-1]) == pr.encode_reply(4, pr.ErrorCode.FAULTED)
    assert logic.handle_line(pr.encode_request(5, "STOP")[:-1]) == pr.encode_reply(5, 0)
    assert _stat(logic).state == pr.State.IDLE


def test_logic_detects_a_stall_even_when_the_target_is_resent(logic):
    motor = Motor(MotorModel())
    motor.jammed = True
    logic.handle_line(pr.encode_request(1, "HB", 10000)[:-1])
    for t in range(pyctl.STALL_WINDOW_MS + 1):
        if t % 20 == 0 and t < pyctl.STALL_WINDOW_MS:
            assert logic.handle_line(pr.encode_request(2, "MOVE", 5000)[:-1]) == pr.encode_reply(2, 0)
        motor.step(logic.tick(motor.counts), 1e-3)
    st = _stat(logic)
    assert (st.state, st.fault, st.pwm) == (pr.State.FAULT, pr.Fault.STALL, 0)


def test_logic_limits(logic):
    assert logic.handle_line(pr.encode_request(1, "LIM", -100, 100)[:-1]) == pr.encode_reply(1, 0)
    assert logic.handle_line(pr.encode_request(2, "MOVE", 101)[:-1]) == pr.encode_reply(2, pr.ErrorCode.LIMIT)
    assert logic.handle_line(pr.encode_request(3, "LIM", 5, 5)[:-1]) == pr.encode_reply(3, pr.ErrorCode.BAD_ARGUMENT)
    assert logic.handle_line(pr.encode_request(4, "HB", 99)[:-1]) == pr.encode_reply(4, pr.ErrorCode.BAD_ARGUMENT)
    assert logic.handle_line(pr.encode_request(5, "MOVE", 100)[:-1]) == pr.encode_reply(5, 0)
    assert logic.handle_line(pr.encode_request(6, "ZERO")[:-1]) == pr.encode_reply(6, pr.ErrorCode.BUSY)
    # the encoder running past the limit (a reversed motor) faults the controller
    stopped_at = next(raw for raw in range(0, -300, -1) if logic.tick(raw) == 0)
    assert stopped_at == -100 - pyctl.LIM_MARGIN - 1
    st = _stat(logic)
    assert (st.state, st.fault) == (pr.State.FAULT, pr.Fault.LIMIT)
    # a pulley at rest beyond the limits (narrower limits of another design) may move back in
    assert logic.handle_line(pr.encode_request(7, "STOP")[:-1]) == pr.encode_reply(7, 0)
    motor = Motor(MotorModel())
    motor.position = -400.0
    for _ in range(20):
        logic.tick(motor.counts)
    assert logic.handle_line(pr.encode_request(8, "MOVE", -20)[:-1]) == pr.encode_reply(8, 0)
    for _ in range(2000):
        motor.step(logic.tick(motor.counts), 1e-3)
    st = _stat(logic)
    assert st.state == pr.State.IDLE and abs(st.position_counts + 20) <= pyctl.TOL


@pytest.mark.parametrize("bridge", ["", "-DBRIDGE_DRV8833"])
def test_firmware_builds_for_the_atmega328p(tmp_path, bridge):
    avr_gcc = shutil.which("avr-gcc")
    if avr_gcc is None:
        if os.environ.get("CI") == "true":  # .ci/run installs it: missing there is a failure
            pytest.fail("avr-gcc not installed under CI=true (.ci/run installs gcc-avr avr-libc)")
        pytest.skip("avr-gcc not installed (apt-get install gcc-avr avr-libc): AVR build not checked")
    src = FIRMWARE_DIR / "src"
    elf = tmp_path / "cr_controller.elf"
    cmd = [avr_gcc, "-mmcu=atmega328p", "-DF_CPU=16000000UL", "-Os", "-std=c99", "-Wall", "-Wextra", "-Werror",
           "-ffunction-sections", "-fdata-sections", "-Wl,--gc-sections", "-o", str(elf),
           str(src / "main.c"), str(src / "controller.c"), str(src / "protocol.c")] + ([bridge] if bridge else [])
    proc = subprocess.run(cmd, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    size = shutil.which("avr-size")
    if size:
        out = subprocess.run([size, str(elf)], capture_output=True, text=True).stdout.splitlines()[1].split()
        text, data, bss = int(out[0]), int(out[1]), int(out[2])
        assert text + data < 32 * 1024 - 512  # flash, less the Arduino bootloader
        assert data + bss < 2048 - 256  # RAM, with room for the stack
