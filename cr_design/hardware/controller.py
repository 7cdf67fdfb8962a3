"""The controller's logic in Python: a line-for-line mirror of firmware/src/controller.c.

The emulator runs this object (or, with ``backend="firmware"``, the C code itself through
ctypes) behind a pseudo-terminal. All arithmetic is integer, with C's truncating division, so
that the two agree frame for frame and tick for tick; tests/test_hw_firmware.py checks that they
do and that the constants below equal those in firmware/src/controller.h.

Control (every 1 ms tick, while MOVING)::

    err = target - pos                                        (clamped to +-ERR_CLAMP in u)
    u   = err * KP_NUM / KP_DEN - vel10 * KD_NUM / KD_DEN     (vel10: counts per 10 ms)
    u   = max(u, UMIN) if 0 < u < UMIN and err > TOL (and the mirror for err < -TOL)
    u   = clamp(u, -UMAX, UMAX); u = 0 when |err| <= TOL
    IDLE after SETTLE_MS consecutive ticks with |err| <= TOL

Every motor (channel, 0..K-1) has its own state, target, soft limits and watchdogs; the
heartbeat timeout and the clock are the controller's. A tick runs the channels in order.

Watchdogs: heartbeat (no valid frame for ``hb_ms`` while MOVING), stall (mean |u| >= STALL_DUTY
over a STALL_WINDOW_MS window while the encoder moved < STALL_COUNTS), limit (position beyond
the soft limits by more than LIM_MARGIN and still moving away from them: a reversed motor runs
away; a pulley left beyond new limits may still move back in). Each stops the motor and enters
FAULT.
"""

from __future__ import annotations

from cr_design.hardware import protocol as pr
from cr_design.hardware.protocol import Command, ErrorCode, Fault, State

FW_NAME = "CRCTL"
FW_VERSION = 2
KP_NUM, KP_DEN = 3, 4
KD_NUM, KD_DEN = 3, 2
UMIN = 40
UMAX = 255
TOL = 3
SETTLE_MS = 30
STALL_WINDOW_MS = 200
STALL_DUTY = 120
STALL_COUNTS = 20
LIM_MARGIN = 50
LIM_DEFAULT = 1_000_000
HB_DEFAULT_MS = 500
HB_MIN_MS = 100
HB_MAX_MS = 10_000
ERR_CLAMP = 100_000


def tdiv(a: int, b: int) -> int:
    """Integer division truncating toward zero, as in C."""
    q = abs(a) // abs(b)
    return q if (a >= 0) == (b > 0) else -q


class _Channel:
    """The state of one motor's channel (``chan_t`` in controller.h)."""

    def __init__(self) -> None:
        self.state = State.IDLE
        self.fault = Fault.NONE
        self.raw = 0
        self.offset = 0
        self.target = 0
        self.lim_lo, self.lim_hi = -LIM_DEFAULT, LIM_DEFAULT
        self.pwm = 0
        self.vel10 = 0
        self.pos10 = 0
        self.settle = 0
        self.stall_ms = 0
        self.stall_sum = 0
        self.stall_ref = 0

    @property
    def pos(self) -> int:
        return self.raw - self.offset

    def brake(self, state: State, fault: Fault) -> None:
        self.state, self.fault, self.pwm = state, fault, 0


class ControllerLogic:
    """State machine, protocol dispatch and position loop of the controller (no I/O, no clock).

    ``handle_line`` takes one received line and returns the reply frame; ``tick_all`` advances
    the controller by 1 ms given the raw encoder count of every motor and returns their H-bridge
    duties (-255..255); ``tick`` is the same for a one-motor controller.

    Args:
        n_motors: motors (channels), 1..`MAX_MOTORS` (``CTL_MOTORS`` of the C build).
    """

    def __init__(self, n_motors: int = 1) -> None:
        if isinstance(n_motors, bool) or not isinstance(n_motors, int) or not 1 <= n_motors <= pr.MAX_MOTORS:
            raise ValueError(f"n_motors: must be an integer in 1..{pr.MAX_MOTORS}, got {n_motors!r}")
        self.n_motors = n_motors
        self.now_ms = 0
        self.last_rx_ms = 0
        self.hb_ms = HB_DEFAULT_MS
        self.channels = [_Channel() for _ in range(n_motors)]

    @property
    def pos(self) -> int:
        """Position of channel 0 since its last ZERO, counts."""
        return self.channels[0].pos

    @property
    def state(self) -> State:
        """State of channel 0."""
        return self.channels[0].state

    @property
    def fault(self) -> Fault:
        """Fault of channel 0."""
        return self.channels[0].fault

    @property
    def pwm(self) -> int:
        """Duty of channel 0, -255..255."""
        return self.channels[0].pwm

    # -- protocol ----------------------------------------------------------------------------
    def handle_line(self, line: bytes) -> bytes | None:
        """Execute one received line; the reply frame, or None for an empty line."""
        if not line.strip(b"\r\n"):
            return None
        try:
            req = pr.decode_request(line)
        except pr.ProtocolError:
            return pr.encode_reply(0, ErrorCode.BAD_FRAME)
        self.last_rx_ms = self.now_ms
        err, fields = self._dispatch(req)
        return pr.encode_reply(req.seq, err, *fields)

    def _dispatch(self, req: pr.Request) -> tuple[ErrorCode, tuple]:
        try:
            cmd = Command(req.command)
        except ValueError:
            return ErrorCode.UNKNOWN_COMMAND, ()
        split = req.channel_args()
        if split is None or any(not pr.INT32_MIN <= v <= pr.INT32_MAX for v in req.args):
            return ErrorCode.BAD_ARGUMENT, ()
        channel, a = split
        if channel is not None and not 0 <= channel < self.n_motors:
            return ErrorCode.BAD_CHANNEL, ()
        ch = self.channels[channel or 0]
        if cmd is Command.ID:
            return ErrorCode.NONE, (FW_NAME, pr.PROTOCOL_VERSION, FW_VERSION)
        if cmd is Command.CHAN:
            return ErrorCode.NONE, (self.n_motors,)
        if cmd is Command.PING:
            return ErrorCode.NONE, ()
        if cmd is Command.STAT:
            return ErrorCode.NONE, (int(ch.state), int(ch.fault), ch.pos, ch.target, ch.pwm)
        if cmd in (Command.MOVE, Command.HOME):
            return self._move(ch, a[0] if cmd is Command.MOVE else 0), ()
        if cmd is Command.STOP:
            for c in self.channels if channel is None else [ch]:
                c.brake(State.IDLE, Fault.NONE)
                c.target = c.pos
            return ErrorCode.NONE, ()
        if cmd is Command.ZERO:
            if ch.state == State.MOVING:
                return ErrorCode.BUSY, ()
            ch.offset = ch.raw
            ch.target = 0
            return ErrorCode.NONE, ()
        if cmd is Command.LIM:
            if ch.state == State.MOVING:
                return ErrorCode.BUSY, ()
            if a[0] >= a[1]:
                return ErrorCode.BAD_ARGUMENT, ()
            ch.lim_lo, ch.lim_hi = a
            return ErrorCode.NONE, ()
        # HB
        if not HB_MIN_MS <= a[0] <= HB_MAX_MS:
            return ErrorCode.BAD_ARGUMENT, ()
        self.hb_ms = a[0]
        return ErrorCode.NONE, ()

    @staticmethod
    def _move(ch: _Channel, target: int) -> ErrorCode:
        if ch.state == State.FAULT:
            return ErrorCode.FAULTED
        if not ch.lim_lo <= target <= ch.lim_hi:
            return ErrorCode.LIMIT
        ch.target = target
        ch.settle = 0
        if ch.state != State.MOVING:  # a new target while moving keeps the stall window going
            ch.stall_ms = ch.stall_sum = 0
            ch.stall_ref = ch.pos
        ch.state = State.MOVING
        return ErrorCode.NONE

    # -- control loop ------------------------------------------------------------------------
    def tick(self, raw_counts: int) -> int:
        """Advance 1 ms with the encoder at ``raw_counts``; the duty to apply, -255..255 (one motor)."""
        if self.n_motors != 1:
            raise ValueError(f"tick: the controller has {self.n_motors} motors; use tick_all")
        return self.tick_all((raw_counts,))[0]

    def tick_all(self, raw_counts: tuple[int, ...] | list[int]) -> list[int]:
        """Advance 1 ms with every motor's raw encoder count (length K); the K duties, -255..255."""
        if len(raw_counts) != self.n_motors:
            raise ValueError(f"raw_counts: expected {self.n_motors} counts, got {len(raw_counts)}")
        self.now_ms += 1
        return [self._tick_channel(ch, int(raw)) for ch, raw in zip(self.channels, raw_counts)]

    def _tick_channel(self, ch: _Channel, raw_counts: int) -> int:
        ch.raw = raw_counts
        pos = ch.pos
        if self.now_ms % 10 == 0:
            ch.vel10 = pos - ch.pos10
            ch.pos10 = pos
        if ch.state != State.MOVING:
            ch.pwm = 0
            return 0
        if self.now_ms - self.last_rx_ms > self.hb_ms:
            ch.brake(State.FAULT, Fault.HEARTBEAT)
            return 0
        if (pos < ch.lim_lo - LIM_MARGIN and ch.vel10 < 0) or (pos > ch.lim_hi + LIM_MARGIN and ch.vel10 > 0):
            ch.brake(State.FAULT, Fault.LIMIT)  # beyond the limit and still moving away from it
            return 0
        err = ch.target - pos
        e = max(-ERR_CLAMP, min(ERR_CLAMP, err))  # u saturates long before; keeps C in int32
        u = tdiv(e * KP_NUM, KP_DEN) - tdiv(ch.vel10 * KD_NUM, KD_DEN)
        if err > TOL and 0 < u < UMIN:
            u = UMIN
        elif err < -TOL and -UMIN < u < 0:
            u = -UMIN
        u = max(-UMAX, min(UMAX, u))
        if -TOL <= err <= TOL:
            u = 0
            ch.settle += 1
            if ch.settle >= SETTLE_MS:
                ch.brake(State.IDLE, Fault.NONE)
                return 0
        else:
            ch.settle = 0
        ch.stall_ms += 1
        ch.stall_sum += abs(u)
        if ch.stall_ms >= STALL_WINDOW_MS:
            moved = abs(pos - ch.stall_ref)
            if ch.stall_sum >= STALL_DUTY * STALL_WINDOW_MS and moved < STALL_COUNTS:
                ch.brake(State.FAULT, Fault.STALL)
                return 0
            ch.stall_ms = ch.stall_sum = 0
            ch.stall_ref = pos
        ch.pwm = u
        return u
