"""An emulated controller behind a real pseudo-terminal (``os.openpty``), with fault injection.

The emulator runs the controller logic (the Python mirror `ControllerLogic`, or the C
firmware itself through ctypes with ``backend="firmware"``) against a model of the Pololu 3078
gearmotor and its encoder (one per channel: ``n_motors`` = K of them, each with its own soft
limits and watchdogs), in simulated 1 ms ticks that follow the wall clock. The driver talks
to it with real pyserial on the pty's slave path, exactly as it would to the board.

Faults (``fault=``):

- ``none``: a healthy controller.
- ``silent``: the controller never answers.
- ``drop``: every ``every``-th reply is lost (the driver's retries recover).
- ``noise``: every ``every``-th reply has a corrupted byte (the checksum catches it).
- ``garbage``: every reply is replaced by random bytes.
- ``stall``: a pulley jams once it has turned ``stall_after_counts`` from where its move began.
- ``disconnect``: the port disappears ``disconnect_after_ms`` after the first move began.

Truth mode (``camera=``): the emulator drives a synthetic prototype with hidden friction, rigid
discs and build tolerances (`cr_design.hardware.synthetic_prototype`) and photographs it
after every settled move (`cr_design.hardware.camera`), so that ``hw wind`` + ``hw measure --photo`` measure a robot
that is not the model; the camera follows motor 0.
"""

from __future__ import annotations

import math
import os
import select
import threading
import time
import tty
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from cr_design.errors import InputError
from cr_design.hardware import protocol as pr
from cr_design.hardware.controller import ControllerLogic
from cr_design.hardware.firmware import check_motors
from cr_design.hardware.protocol import MAX_FRAME

if TYPE_CHECKING:  # pragma: no cover - only for the type hints
    from cr_design.hardware.camera import Camera

#: Longest stretch of simulated time run in one go, ms. When the emulator is not scheduled for
#: longer (a loaded machine), its clock slips instead, as if the board had paused: otherwise the
#: frames that waited in the pty would arrive "late" and trip the heartbeat watchdog.
_MAX_CATCH_UP_MS = 50
#: The fault kinds that ``--fault`` accepts.
FAULT_KINDS = ("none", "silent", "drop", "noise", "garbage", "stall", "disconnect")


@dataclass(frozen=True)
class MotorModel:
    """First-order model of the gearmotor at the output shaft, in encoder counts.

    Defaults: Pololu 3078 (248.98:1, 6 V), about 120 rpm without load, 12 counts per motor
    revolution: 120 / 60 * 2987.76 = 5976 counts/s.
    """

    max_speed_counts_s: float = 5976.0
    """Output speed at full duty without load, counts/s."""
    time_constant_s: float = 0.025
    """Mechanical time constant of the speed response, s."""
    deadzone_duty: int = 12
    """Duties below this (out of 255) do not overcome static friction."""


class Motor:
    """The motor's state: speed and position (float counts); the encoder reads floor(position)."""

    def __init__(self, model: MotorModel) -> None:
        self.model = model
        self.position = 0.0
        self.speed = 0.0
        self.jammed = False

    @property
    def counts(self) -> int:
        """Encoder count (quadrature counts, integer)."""
        return math.floor(self.position)

    def step(self, duty: int, dt_s: float) -> None:
        """Advance ``dt_s`` seconds with the bridge at ``duty`` (-255..255; 0 = short brake)."""
        m = self.model
        if self.jammed or duty == 0:
            self.speed = 0.0
            return
        drive = 0.0 if abs(duty) < m.deadzone_duty else duty / 255.0 * m.max_speed_counts_s
        self.speed += (drive - self.speed) * min(1.0, dt_s / m.time_constant_s)
        self.position += self.speed * dt_s


@dataclass(frozen=True)
class FaultConfig:
    """Which fault the emulator injects, and its parameters."""

    kind: str = "none"
    """One of FAULT_KINDS."""
    every: int = 3
    """``drop`` / ``noise``: every this-many-th reply is affected."""
    stall_after_counts: int = 400
    """``stall``: counts turned from a move's start before the pulley jams."""
    disconnect_after_ms: int = 300
    """``disconnect``: simulated ms after the first move began when the port disappears."""
    seed: int = 0
    """Seed of the garbage bytes."""

    def __post_init__(self) -> None:
        if self.kind not in FAULT_KINDS:
            raise InputError(f"--fault: must be one of {', '.join(FAULT_KINDS)}, got {self.kind!r}")
        if self.every < 1:
            raise InputError(f"fault.every: must be >= 1, got {self.every}")


def _make_logic(backend: str, n_motors: int):
    if backend == "python":
        return ControllerLogic(n_motors)
    if backend == "firmware":
        from cr_design.hardware.firmware import FirmwareLogic

        return FirmwareLogic(n_motors=n_motors)
    raise InputError(f"--backend: must be 'python' or 'firmware', got {backend!r}")


class Emulator:
    """The emulated controller. Use as a context manager (a background thread) or ``serve()``.

    Args:
        fault: a fault kind (str) or a FaultConfig.
        backend: ``"python"`` (ControllerLogic) or ``"firmware"`` (the C code via ctypes).
        motor: the motor model (every motor's).
        camera: truth mode: a `Camera` photographing a synthetic
            prototype (`cr_design.hardware.synthetic_prototype`) whenever motor 0 settles at a
            new position.
        n_motors: motors (channels), 1..`cr_design.hardware.protocol.MAX_MOTORS`.
    """

    def __init__(self, fault: str | FaultConfig = "none", *, backend: str = "python",
                 motor: MotorModel | None = None, camera: Camera | None = None, n_motors: int = 1) -> None:
        self.n_motors = check_motors(n_motors)
        self.camera = camera
        """A `cr_design.hardware.camera.Camera` that photographs the synthetic prototype
        after every settled move (truth mode), or None."""
        self.fault = fault if isinstance(fault, FaultConfig) else FaultConfig(kind=fault)
        self.logic = _make_logic(backend, n_motors)
        self.motors = [Motor(motor or MotorModel()) for _ in range(n_motors)]
        """The motors, one per channel."""
        self.port = ""
        self.replies = 0
        self.requests: list[bytes] = []
        self.disconnected = False
        self._rng = np.random.default_rng(self.fault.seed)
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._master = self._slave = -1
        self._move_start_counts: list[int | None] = [None] * n_motors
        self._ms_since_first_move: int | None = None

    @property
    def motor(self) -> Motor:
        """Motor 0 (the one motor of a one-motor controller)."""
        return self.motors[0]

    # -- lifecycle ---------------------------------------------------------------------------
    def open(self) -> str:
        """Create the pseudo-terminal; its slave path (``/dev/pts/N``)."""
        self._master, self._slave = os.openpty()
        tty.setraw(self._slave)
        os.set_blocking(self._master, False)
        self.port = os.ttyname(self._slave)
        return self.port

    def __enter__(self) -> Emulator:
        self.open()
        self._thread = threading.Thread(target=self.serve, name="cr-design-emulator", daemon=True)
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()

    def request_stop(self) -> None:
        """Ask ``serve()`` to return (safe from a signal handler)."""
        self._stop.set()

    def stop(self) -> None:
        """Stop serving and close the pty."""
        self._stop.set()
        if self._thread is not None and self._thread is not threading.current_thread():
            self._thread.join(timeout=5.0)
        self._close()

    def _close(self) -> None:
        for fd in (self._master, self._slave):
            if fd >= 0:
                try:
                    os.close(fd)
                except OSError:
                    pass
        self._master = self._slave = -1

    # -- the loop ----------------------------------------------------------------------------
    def serve(self) -> None:
        """Serve until ``stop()`` (or a ``disconnect`` fault); opens the pty if needed."""
        if self._master < 0:
            self.open()
        buf = b""
        sim_s = time.monotonic()
        while not self._stop.is_set():
            try:
                ready, _, _ = select.select([self._master], [], [], 0.005)
            except (OSError, ValueError):
                return
            now = time.monotonic()
            n = int((now - sim_s) * 1000.0)
            sim_s += n / 1000.0
            if n > _MAX_CATCH_UP_MS:  # this process was not scheduled: simulated time slips
                n, sim_s = _MAX_CATCH_UP_MS, now
            for _ in range(n):
                self._tick()
            if self.camera is not None:
                self.camera.observe(self.motor.counts, n)
            if self._check_disconnect():
                return
            if ready:
                try:
                    buf += os.read(self._master, 1024)
                except BlockingIOError:
                    continue
                except OSError:
                    return
                while b"\n" in buf:
                    line, buf = buf.split(b"\n", 1)
                    self._handle(line)
                if len(buf) > 4 * MAX_FRAME:  # a runaway line: the firmware drops it too
                    buf = b""

    def _tick(self) -> None:
        fault = self.fault
        if self._ms_since_first_move is not None:
            self._ms_since_first_move += 1
        duties = self.logic.tick_all([m.counts for m in self.motors])
        for motor, duty, start in zip(self.motors, duties, self._move_start_counts):
            if fault.kind == "stall" and start is not None and not motor.jammed:
                if abs(motor.counts - start) >= fault.stall_after_counts:
                    motor.jammed = True
            motor.step(duty, 0.001)

    def _check_disconnect(self) -> bool:
        t = self._ms_since_first_move
        if self.fault.kind != "disconnect" or t is None or t < self.fault.disconnect_after_ms:
            return False
        self.disconnected = True
        self._close()
        return True

    def _handle(self, line: bytes) -> None:
        self.requests.append(line)
        reply = self.logic.handle_line(line)
        moved = _moved_channel(line)
        if moved is not None and 0 <= moved < self.n_motors:
            motor = self.motors[moved]
            if self._move_start_counts[moved] is None or not motor.jammed:
                self._move_start_counts[moved] = motor.counts
            if self._ms_since_first_move is None:
                self._ms_since_first_move = 0
        if reply is None:
            return
        self.replies += 1
        kind = self.fault.kind
        if kind == "silent":
            return
        if kind == "drop" and self.replies % self.fault.every == 0:
            return
        if kind == "noise" and self.replies % self.fault.every == 0:
            i = int(self._rng.integers(1, len(reply) - 4))
            reply = reply[:i] + bytes([reply[i] ^ 0x01]) + reply[i + 1:]
        if kind == "garbage":
            reply = bytes(self._rng.integers(33, 127, size=len(reply)).tolist())[:-1] + b"\n"
        try:
            os.write(self._master, reply)
        except (BlockingIOError, OSError):
            pass  # nobody reads: the reply is lost, as on a real line


def _moved_channel(line: bytes) -> int | None:
    """The channel a ``MOVE`` / ``HOME`` request starts, or None for any other line."""
    try:
        req = pr.decode_request(line)
    except pr.ProtocolError:
        return None
    if req.command not in (pr.Command.MOVE.value, pr.Command.HOME.value):
        return None
    split = req.channel_args()
    return None if split is None else (split[0] or 0)
