"""The pyserial driver against the emulator over a real pseudo-terminal, with every fault."""

from __future__ import annotations

import time

import pytest

from cr_design.hardware import protocol as pr
from cr_design.hardware.controller import TOL
from cr_design.hardware.driver import Controller, HardwareError
from cr_design.hardware.emulator import Emulator, FaultConfig
from cr_design.hardware.firmware import host_compiler

pytestmark = pytest.mark.hardware

FAST = {"timeout_s": 0.3, "retries": 2}  # generous: the test machine may be loaded


def _backends():
    fw = pytest.param("firmware", marks=pytest.mark.skipif(host_compiler() is None, reason="no gcc for the firmware logic"))
    return ["python", fw]


@pytest.mark.parametrize("backend", _backends())
@pytest.mark.parametrize("target", [950, -480])
def test_move_reaches_the_target(backend, target):
    with Emulator(backend=backend) as emu, Controller(emu.port, **FAST) as ctl:
        assert ctl.identity.name == "CRCTL" and ctl.identity.protocol_version == pr.PROTOCOL_VERSION
        ctl.move_to(target)
        st = ctl.wait_idle(timeout_s=10)
        assert st.state == pr.State.IDLE and st.pwm == 0
        assert abs(st.position_counts - target) <= TOL
        assert abs(emu.motor.counts - target) <= TOL + 1  # the motor really is there
        ctl.zero()
        assert ctl.status().position_counts == 0
        ctl.home()
        assert ctl.wait_idle(timeout_s=5).position_counts == 0


def test_exit_stops_the_motor_on_error_and_on_ctrl_c():
    with Emulator() as emu:
        for exc in (RuntimeError, KeyboardInterrupt):
            with pytest.raises(exc), Controller(emu.port, **FAST) as ctl:
                ctl.move_to(30000)
                time.sleep(0.1)
                raise exc("boom")
            assert emu.requests[-1].split()[1].startswith(b"STOP")
            time.sleep(0.05)
            assert emu.logic.state == pr.State.IDLE and emu.logic.pwm == 0
            speed = emu.motor.speed
            assert speed == 0.0


@pytest.mark.parametrize("kind", ["drop", "noise"])
def test_lost_and_corrupted_replies_are_retried(kind):
    with Emulator(FaultConfig(kind, every=2)) as emu, Controller(emu.port, **FAST) as ctl:
        ctl.move_to(300)
        assert abs(ctl.wait_idle(timeout_s=10).position_counts - 300) <= TOL
        assert ctl.retried >= 3 and len(emu.requests) == emu.replies  # every retry was answered


def test_zero_is_not_retried_after_a_lost_reply():
    with Emulator(FaultConfig("drop", every=4)) as emu, Controller(emu.port, **FAST) as ctl:
        # replies 1, 2, 3 (ID, CHAN, HB) pass, the fourth (ZERO) is dropped: ZERO must go out exactly once
        with pytest.raises(HardwareError) as err:
            ctl.zero()
        assert err.value.kind == "no-reply"
        assert sum(b" ZERO" in r for r in emu.requests) == 1


@pytest.mark.parametrize("kind,error", [("silent", "no-reply"), ("garbage", "bad-reply")])
def test_unresponsive_controller(kind, error):
    with Emulator(kind) as emu:
        with pytest.raises(HardwareError) as err, Controller(emu.port, **FAST):
            pass
        assert err.value.kind == error
        assert "\n" not in str(err.value) and emu.port in str(err.value)
        assert len(emu.requests) == 1 + FAST["retries"]  # ID is retry-safe: three tries


def test_no_such_port():
    with pytest.raises(HardwareError, match="cannot open port") as err, Controller("/dev/cr-design-no-such-port"):
        pass
    assert err.value.kind == "port"


def test_stall_stops_the_motor():
    with Emulator(FaultConfig("stall", stall_after_counts=200)) as emu:
        with pytest.raises(HardwareError) as err, Controller(emu.port, **FAST) as ctl:
            ctl.move_to(3000)
            ctl.wait_idle(timeout_s=10)
        assert err.value.kind == "stall" and err.value.status.fault == pr.Fault.STALL
        assert 200 <= err.value.status.position_counts < 200 + 20
        assert emu.logic.pwm == 0 and emu.logic.state == pr.State.IDLE  # braked, then cleared by STOP


def test_disconnect_mid_move():
    with Emulator(FaultConfig("disconnect", disconnect_after_ms=150)) as emu:
        with pytest.raises(HardwareError) as err, Controller(emu.port, **FAST) as ctl:
            ctl.move_to(5000)
            ctl.wait_idle(timeout_s=10)
        assert err.value.kind == "disconnect" and emu.disconnected
        assert 0 < err.value.status.position_counts < 5000  # the last status before the loss


class _GonePort:
    """The controller's real serial port, except that one operation fails as on a vanished pty."""

    def __init__(self, real, fail: str):
        object.__setattr__(self, "_real", real)
        object.__setattr__(self, "_fail", fail)

    def __getattr__(self, name):
        if name == "flush" and self._fail == "flush":
            return self._flush
        return getattr(self._real, name)

    def __setattr__(self, name, value):
        if name == "timeout" and self._fail == "timeout":
            import serial

            raise serial.SerialException("Could not configure port: (5, 'Input/output error')")
        setattr(self._real, name, value)

    @staticmethod
    def _flush():
        import termios

        raise termios.error(5, "Input/output error")


@pytest.mark.parametrize("fail", ["timeout", "flush"])
def test_a_port_gone_mid_call_is_a_disconnect(fail):
    """On a vanished pty pyserial fails where it reconfigures the port (setting its timeout:
    SerialException) or drains it (flush: termios.error, which is not an OSError; seen once in a
    loaded full run). Either must come out as a disconnect HardwareError, not a traceback."""
    with Emulator() as emu:
        ctl = Controller(emu.port, stop_on_exit=False, **FAST).__enter__()
        real = ctl._serial
        ctl._serial = _GonePort(real, fail)
        try:
            with pytest.raises(HardwareError) as err:
                ctl.status()
            assert err.value.kind == "disconnect" and "Input/output error" in str(err.value)
        finally:
            ctl._serial = real
            ctl.close()


def test_controller_stops_when_the_host_goes_silent():
    with Emulator() as emu, Controller(emu.port, heartbeat_ms=100, **FAST) as ctl:
        ctl.move_to(20000)
        time.sleep(0.3)  # no frames: the heartbeat expires
        st = ctl.status()
        assert (st.state, st.fault, st.pwm) == (pr.State.FAULT, pr.Fault.HEARTBEAT, 0)
        assert 0 < st.position_counts < 0.3 * 6000
        with pytest.raises(HardwareError, match="FAULTED") as err:
            ctl.move_to(10)
        assert err.value.kind == "refused"
        ctl.stop()
        assert ctl.status().state == pr.State.IDLE


def test_target_beyond_the_controller_limits_is_refused():
    with Emulator() as emu, Controller(emu.port, **FAST) as ctl:
        ctl.set_limits(-100, 100)
        with pytest.raises(HardwareError, match="LIMIT"):
            ctl.move_to(101)
        assert emu.logic.state == pr.State.IDLE and emu.motor.counts == 0


def test_motion_timeout_stops_the_motor():
    with Emulator() as emu, Controller(emu.port, **FAST) as ctl:
        ctl.move_to(50000)
        with pytest.raises(HardwareError, match="did not finish") as err:
            ctl.wait_idle(timeout_s=0.2)
        assert err.value.kind == "timeout"
        assert emu.logic.state == pr.State.IDLE and emu.logic.pwm == 0


def test_a_port_in_use_is_refused():
    with Emulator() as emu, Controller(emu.port, **FAST):
        with pytest.raises(HardwareError, match="in use by another program") as err, Controller(emu.port, **FAST):
            pass
        assert err.value.kind == "port"
