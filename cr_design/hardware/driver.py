"""The serial driver: a pyserial context manager that speaks docs/protocol.md.

    with Controller("/dev/ttyACM0") as ctl:
        ctl.move_to(3520)
        status = ctl.wait_idle(timeout_s=20)

On entry the driver opens the port (exclusively), checks the controller's identity, reads how
many motors it drives (``CHAN``; a controller that does not know it has one) and sets the
heartbeat timeout; every motor command takes a ``channel`` (0..K-1; channel 0 is sent as the
one-motor frame, which every controller understands); on exit (normal, error or Ctrl-C) it sends ``STOP``. Requests whose reply is
lost or garbled are sent again only when that is safe (``protocol.RETRY_SAFE``, or a
``BAD_FRAME`` reply, which means the controller did not execute the request). Every problem is
a [`HardwareError`][cr_design.hardware.driver.HardwareError] with a one-line message and a ``kind``.
"""

from __future__ import annotations

import errno
import os
import termios
import time
from collections.abc import Callable
from dataclasses import dataclass

from cr_design.errors import InputError
from cr_design.hardware import protocol as pr
from cr_design.hardware.protocol import Command, ErrorCode, Fault, ProtocolError, State, Status


class HardwareError(RuntimeError):
    """A fault talking to or reported by the controller; the message is one line.

    ``kind`` is one of ``port``, ``no-reply``, ``bad-reply``, ``protocol``, ``refused``,
    ``disconnect``, ``timeout``, ``stall``, ``heartbeat``, ``limit``.
    """

    def __init__(self, kind: str, message: str, status: Status | None = None) -> None:
        super().__init__(message)
        self.kind = kind
        self.status = status
        """The last status read before the fault, when there was one."""


@dataclass(frozen=True)
class Identity:
    """What ``ID`` reports."""

    name: str
    protocol_version: int
    firmware_version: int


class Controller:
    """The controller on a serial port.

    Args:
        port: serial device (``/dev/ttyACM0``, ``COM3``, an emulator's ``/dev/pts/N``).
        timeout_s: how long to wait for one reply, s.
        retries: extra tries for a lost or garbled reply (retry-safe commands only).
        heartbeat_ms: the controller stops the motor after this long without a frame while moving, ms.
        stop_on_exit: send ``STOP`` when the context exits (``hw status`` turns it off).
        poll_s: status polling period while waiting for a motion (also the heartbeat), s.
    """

    def __init__(self, port: str, *, timeout_s: float = 0.25, retries: int = 2,
                 heartbeat_ms: int = 500, stop_on_exit: bool = True, poll_s: float = 0.05) -> None:
        self.port = port
        self.timeout_s = timeout_s
        self.retries = retries
        self.heartbeat_ms = heartbeat_ms
        self.stop_on_exit = stop_on_exit
        self.poll_s = poll_s
        self.identity: Identity | None = None
        self.n_motors = 1
        """Motors (channels) of the controller, from ``CHAN`` on open."""
        self.last_status: Status | None = None
        """The last status read, of any channel."""
        self.last_statuses: dict[int, Status] = {}
        """The last status read of each channel."""
        self.retried = 0
        """Requests sent again after a lost, garbled or rejected reply (diagnostics)."""
        self._serial = None
        self._seq = 0

    # -- lifecycle ---------------------------------------------------------------------------
    def __enter__(self) -> Controller:
        self.open()
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        self.close()

    def open(self) -> None:
        """Open the port, identify the controller and set the heartbeat."""
        import serial

        try:
            self._serial = serial.Serial(self.port, pr.BAUDRATE, timeout=self.timeout_s,
                                         write_timeout=self.timeout_s, exclusive=True)
        except (serial.SerialException, OSError, ValueError) as exc:
            code = getattr(exc, "errno", None)
            reason = os.strerror(code) if isinstance(code, int) else (str(exc) or type(exc).__name__)
            if code in (errno.EAGAIN, errno.EBUSY):
                reason = "in use by another program (close it, or the other cr-design command, first)"
            raise HardwareError("port", f"cannot open port {self.port!r}: {reason}") from None
        try:
            self._serial.reset_input_buffer()
            self.identity = self.identify()
            self.n_motors = self.motor_count()
            self.set_heartbeat(self.heartbeat_ms)
        except BaseException:
            self.close()
            raise

    def close(self) -> None:
        """Stop the motor (if ``stop_on_exit`` and the port still answers) and close the port."""
        if self._serial is None:
            return
        try:
            if self.stop_on_exit and self.identity is not None:
                self.stop()
        except HardwareError:
            pass
        finally:
            try:
                self._serial.close()
            except Exception:  # noqa: BLE001 - a vanished device may fail to close
                pass
            self._serial = None

    # -- requests ----------------------------------------------------------------------------
    def _next_seq(self) -> int:
        self._seq = self._seq % 255 + 1  # 1..255; 0 is the seq of BAD_FRAME replies
        return self._seq

    def _io_error(self, exc: Exception) -> HardwareError:
        return HardwareError("disconnect", f"lost the connection to {self.port}: {exc}", self.last_status)

    def _read_reply(self, seq: int) -> tuple[pr.Reply | None, bytes | None]:
        """Read lines until the reply to ``seq`` (or a BAD_FRAME) or the timeout."""
        import serial

        deadline = time.monotonic() + self.timeout_s
        garbage = None
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                return None, garbage
            try:  # setting the timeout reconfigures the port (termios), which fails once it is gone
                self._serial.timeout = left
                line = self._serial.readline()
            except (serial.SerialException, OSError, termios.error) as exc:
                raise self._io_error(exc) from None
            if not line:
                return None, garbage
            try:
                reply = pr.decode_reply(line)
            except ProtocolError:
                garbage = line
                continue
            if reply.seq == seq or (reply.seq == 0 and reply.error == ErrorCode.BAD_FRAME):
                return reply, garbage
            # a late reply to an earlier request: skip it

    def request(self, command: Command | str, *args: int, channel: int | None = None) -> pr.Reply:
        """Send one request (to ``channel``, or the one-motor frame) and return its reply (OK or
        ER); HardwareError if none arrives."""
        import serial

        if self._serial is None:
            raise HardwareError("port", f"port {self.port!r} is not open")
        cmd = Command(command)
        tries = 0
        garbage = None
        while True:
            tries += 1
            seq = self._next_seq()
            frame = pr.encode_request(seq, cmd, *args, channel=channel)
            try:
                self._serial.write(frame)
                self._serial.flush()
            except (serial.SerialException, OSError, termios.error) as exc:
                raise self._io_error(exc) from None
            reply, bad = self._read_reply(seq)
            garbage = bad or garbage
            if reply is not None and reply.error != ErrorCode.BAD_FRAME:
                return reply
            rejected = reply is not None  # BAD_FRAME: not executed, always safe to resend
            if tries > self.retries or not (rejected or cmd in pr.RETRY_SAFE):
                break
            self.retried += 1
        if garbage is not None:
            raise HardwareError("bad-reply", f"reply from the controller on {self.port} does not parse: "
                                f"{garbage[:40]!r} ({cmd.value}, {tries} tries)", self.last_status)
        if reply is not None:
            raise HardwareError("bad-reply", f"the controller on {self.port} kept rejecting {cmd.value} as a "
                                f"bad frame ({tries} tries): line noise?", self.last_status)
        raise HardwareError("no-reply", f"the controller on {self.port} did not answer {cmd.value} within "
                            f"{self.timeout_s:g} s ({tries} tries)", self.last_status)

    def _ok(self, command: Command, *args: int, channel: int = 0) -> pr.Reply:
        """Send to ``channel`` (0: the one-motor frame; -1: no channel, e.g. STOP of every motor)."""
        sent = None
        if command in pr.CHANNEL_COMMANDS and channel != -1:
            sent = self.check_channel(channel) or None
        reply = self.request(command, *args, channel=sent)
        if not reply.ok:
            where = f" on channel {channel}" if self.n_motors > 1 and channel != -1 else ""
            raise HardwareError("refused", f"the controller refused {command.value}"
                                f"{' ' + ' '.join(map(str, args)) if args else ''}{where}: {reply.error.name}",
                                self.last_status)
        return reply

    def check_channel(self, channel: int) -> int:
        """``channel`` if the controller has it; InputError naming ``channel`` otherwise."""
        if isinstance(channel, bool) or not isinstance(channel, int) or not 0 <= channel < self.n_motors:
            raise InputError(f"channel: must be in 0..{self.n_motors - 1} (the controller on {self.port} drives "
                             f"{self.n_motors} motor(s)), got {channel!r}")
        return channel

    def require_motors(self, n_motors: int, what: str = "the design") -> None:
        """InputError (one line) unless the controller drives at least ``n_motors`` motors."""
        if n_motors > self.n_motors:
            raise InputError(f"motors: {what} needs {n_motors} motors, the controller on {self.port} drives "
                             f"{self.n_motors} (build its firmware with MOTORS={n_motors})")

    # -- commands ----------------------------------------------------------------------------
    def identify(self) -> Identity:
        """``ID``; HardwareError ``protocol`` unless it is a CRCTL controller of this protocol."""
        reply = self._ok(Command.ID)
        f = reply.fields
        if len(f) != 3 or f[0] != "CRCTL" or not f[1].isdigit() or not f[2].isdigit():
            raise HardwareError("protocol", f"{self.port} is not a cr-design controller (ID reply {f})")
        ident = Identity(f[0], int(f[1]), int(f[2]))
        if ident.protocol_version != pr.PROTOCOL_VERSION:
            raise HardwareError("protocol", f"controller speaks protocol {ident.protocol_version}, "
                                f"this cr-design speaks {pr.PROTOCOL_VERSION}: update the firmware")
        return ident

    def motor_count(self) -> int:
        """``CHAN``: how many motors the controller drives (1 when it does not know the command)."""
        reply = self.request(Command.CHAN)
        if reply.error == ErrorCode.UNKNOWN_COMMAND:  # a one-motor firmware of before CHAN
            return 1
        if not reply.ok:
            raise HardwareError("refused", f"the controller refused CHAN: {reply.error.name}")
        vals = reply.ints()
        if len(vals) != 1 or not 1 <= vals[0] <= pr.MAX_MOTORS:
            raise HardwareError("bad-reply", f"CHAN reply from {self.port} is not 1..{pr.MAX_MOTORS}: {reply.fields}")
        return vals[0]

    def ping(self) -> None:
        """``PING`` (a heartbeat)."""
        self._ok(Command.PING)

    def status(self, channel: int = 0) -> Status:
        """``STAT``: state, fault, position, target, duty of one channel."""
        reply = self._ok(Command.STAT, channel=channel)
        try:
            st = Status.from_reply(reply)
        except ProtocolError as exc:
            raise HardwareError("bad-reply", f"STAT reply from {self.port} does not parse: {exc}") from None
        self.last_status = self.last_statuses[channel] = st
        return st

    def move_to(self, counts: int, channel: int = 0) -> None:
        """``MOVE``: start moving one channel to an absolute encoder target, counts."""
        self._ok(Command.MOVE, int(counts), channel=channel)

    def home(self, channel: int = 0) -> None:
        """``HOME``: start moving one channel to position 0 (the straight rod, set by ``ZERO``)."""
        self._ok(Command.HOME, channel=channel)

    def stop(self, channel: int | None = None) -> None:
        """``STOP``: brake the motor (every motor when ``channel`` is None), hold the current
        position, clear a fault."""
        self._ok(Command.STOP, channel=-1 if channel is None else channel)

    def zero(self, channel: int = 0) -> None:
        """``ZERO``: the current position of one channel becomes 0 (refused while moving)."""
        self._ok(Command.ZERO, channel=channel)

    def set_limits(self, lo_counts: int, hi_counts: int, channel: int = 0) -> None:
        """``LIM``: one channel's soft limits, counts (refused while moving)."""
        self._ok(Command.LIM, int(lo_counts), int(hi_counts), channel=channel)

    def set_heartbeat(self, ms: int) -> None:
        """``HB``: heartbeat timeout, 100..10000 ms."""
        self._ok(Command.HB, int(ms))

    def wait_idle(self, timeout_s: float, on_status: Callable[[Status], None] | None = None,
                  channel: int = 0) -> Status:
        """Poll ``STAT`` of one channel until its motion ends; the final status.

        Raises:
            HardwareError: ``stall`` / ``heartbeat`` / ``limit`` when the controller faulted,
                ``timeout`` (after STOP) when the motion took longer than ``timeout_s``.
        """
        return self.wait_all_idle((channel,), timeout_s, None if on_status is None else lambda c, st: on_status(st))[0]

    def wait_all_idle(self, channels: tuple[int, ...], timeout_s: float,
                      on_status: Callable[[int, Status], None] | None = None) -> tuple[Status, ...]:
        """Poll ``STAT`` of every channel in ``channels`` until all their motions end; the final
        statuses, in the order of ``channels``. A fault on one channel stops every motor.

        Raises:
            HardwareError: as `wait_idle`; the message names the channel when there are several.
        """
        deadline = time.monotonic() + timeout_s
        while True:
            sts = []
            for c in channels:
                st = self.status(c)
                if on_status is not None:
                    on_status(c, st)
                if st.state == State.FAULT:
                    if len(channels) > 1:
                        self._stop_quietly()
                    raise HardwareError(_FAULT_KIND[st.fault], self._on(c) + _fault_message(st, self.port), st)
                sts.append(st)
            if all(st.state == State.IDLE for st in sts):
                return tuple(sts)
            if time.monotonic() > deadline:
                self.stop()
                st = next(st for st in sts if st.state != State.IDLE)
                c = channels[sts.index(st)]
                raise HardwareError("timeout", f"motion did not finish within {timeout_s:g} s ({self._on(c)}at "
                                    f"{st.position_counts} of {st.target_counts} counts); motor stopped", st)
            time.sleep(self.poll_s)

    def _on(self, channel: int) -> str:
        return f"motor {channel}: " if self.n_motors > 1 else ""

    def _stop_quietly(self) -> None:
        try:
            self.stop()
        except HardwareError:
            pass


_FAULT_KIND = {Fault.STALL: "stall", Fault.HEARTBEAT: "heartbeat", Fault.LIMIT: "limit", Fault.NONE: "fault"}


def _fault_message(st: Status, port: str) -> str:
    what = {
        Fault.STALL: "motor stalled (encoder did not move at high duty: jammed pulley or no motor power)",
        Fault.HEARTBEAT: "controller stopped the motor: heartbeat lost (the host was silent too long)",
        Fault.LIMIT: "encoder ran past the soft limit; motor stopped",
        Fault.NONE: "controller reports a fault",
    }[st.fault]
    return f"{what}, at {st.position_counts} of {st.target_counts} counts ({port})"
