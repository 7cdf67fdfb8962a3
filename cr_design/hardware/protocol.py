"""The controller's serial protocol: pure frame encoding and decoding (docs/protocol.md).

Frames are ASCII lines, so that a person can read them on a serial monitor, and the firmware
can parse them with a few dozen lines of C. Every frame carries a CRC-8 so that line noise is
detected, and every request a sequence number that its reply echoes.

Request (host to controller)::

    $<seq> <CMD>[ <arg>...]*<crc>\\n

Reply (controller to host)::

    !<seq> <OK|ER> <err>[ <field>...]*<crc>\\n

``seq`` is 0..255 in decimal, ``arg`` a signed 32-bit decimal integer, ``crc`` two upper-case
hex digits: CRC-8 (polynomial 0x07, initial value 0) over the bytes between the start character
and ``*``.

A controller drives 1..`MAX_MOTORS` motors, one channel each (``CHAN`` tells how many). The
commands of one motor (`CHANNEL_COMMANDS`) take an optional leading channel argument
(``MOVE 1 1200``: channel 1 to 1200 counts); without it they mean channel 0, so that every
one-motor request keeps its meaning (``STOP`` without a channel stops every motor). Nothing here
does I/O; [`cr_design.hardware.driver`][cr_design.hardware.driver] and
[`cr_design.hardware.emulator`][cr_design.hardware.emulator] move the bytes.
"""

from __future__ import annotations

import enum
import re
from dataclasses import dataclass

#: Version of this protocol; ``ID`` replies carry it and the driver refuses another one.
PROTOCOL_VERSION = 1
#: Longest frame, newline included, bytes (the firmware's line buffer).
MAX_FRAME = 64
#: The serial line settings: 115200 baud, 8 data bits, no parity, 1 stop bit.
BAUDRATE = 115200
#: Most motors (channels) one controller drives.
MAX_MOTORS = 4
#: Smallest and largest signed 32-bit argument.
INT32_MIN, INT32_MAX = -(2**31), 2**31 - 1


class ProtocolError(ValueError):
    """A frame that does not parse (bad start character, checksum, field)."""


class Command(str, enum.Enum):
    """Request commands and their argument counts (docs/protocol.md, "Commands")."""

    ID = "ID"
    PING = "PING"
    STAT = "STAT"
    MOVE = "MOVE"
    STOP = "STOP"
    ZERO = "ZERO"
    HOME = "HOME"
    LIM = "LIM"
    HB = "HB"
    CHAN = "CHAN"


#: Number of integer arguments of each command (without the optional channel).
N_ARGS = {
    Command.ID: 0, Command.PING: 0, Command.STAT: 0, Command.MOVE: 1, Command.STOP: 0,
    Command.ZERO: 0, Command.HOME: 0, Command.LIM: 2, Command.HB: 1, Command.CHAN: 0,
}
#: Commands of one motor: they take an optional leading channel argument (default channel 0;
#: ``STOP`` without one stops every channel).
CHANNEL_COMMANDS = frozenset({Command.STAT, Command.MOVE, Command.STOP, Command.ZERO, Command.HOME, Command.LIM})

#: Commands that may be sent again when their reply was lost or garbled: running them twice
#: leaves the controller in the same state as running them once (every motion command is an
#: absolute target). ``ZERO`` is not: a lost reply is checked with ``STAT`` instead.
RETRY_SAFE = frozenset(set(Command) - {Command.ZERO})


class ErrorCode(enum.IntEnum):
    """The error code of a reply (0 when the status is OK)."""

    NONE = 0
    BAD_FRAME = 1
    """The request did not parse (checksum, syntax, length); it was not executed."""
    UNKNOWN_COMMAND = 2
    BAD_ARGUMENT = 3
    """Wrong argument count or value out of range (``LIM`` with lo >= hi, ``HB`` outside 100..10000)."""
    LIMIT = 4
    """``MOVE`` target outside the soft limits set with ``LIM``."""
    FAULTED = 5
    """The controller is in the FAULT state; ``STOP`` clears it."""
    BUSY = 6
    """Not allowed while moving (``ZERO``, ``LIM``)."""
    BAD_CHANNEL = 7
    """The channel argument is not one of the controller's motors (0..K-1)."""


class State(enum.IntEnum):
    """The controller's state, as ``STAT`` reports it."""

    IDLE = 0
    """Motor braked (not driven); the gearbox holds the pulley."""
    MOVING = 1
    """Position control toward the target; the heartbeat watchdog is armed."""
    FAULT = 2
    """Motor braked after a fault; ``MOVE`` is refused until ``STOP``."""


class Fault(enum.IntEnum):
    """Why the controller entered FAULT (``STAT`` field 2)."""

    NONE = 0
    STALL = 1
    """High duty but the encoder did not move (jammed pulley, tendon at its end, no power)."""
    HEARTBEAT = 2
    """No valid frame from the host for longer than the heartbeat timeout while moving."""
    LIMIT = 3
    """The encoder left the soft limits (plus a margin) while moving."""


def crc8(data: bytes) -> int:
    """CRC-8, polynomial 0x07, initial value 0, no reflection (CRC-8/SMBUS)."""
    crc = 0
    for byte in data:
        crc ^= byte
        for _ in range(8):
            crc = ((crc << 1) ^ 0x07) & 0xFF if crc & 0x80 else (crc << 1) & 0xFF
    return crc


def _frame(start: str, body: str) -> bytes:
    raw = body.encode("ascii")
    frame = start.encode() + raw + b"*" + f"{crc8(raw):02X}".encode() + b"\n"
    if len(frame) > MAX_FRAME:
        raise ProtocolError(f"frame longer than {MAX_FRAME} bytes: {frame!r}")
    return frame


def _check_seq(seq: int) -> int:
    if isinstance(seq, bool) or not isinstance(seq, int) or not 0 <= seq <= 255:
        raise ProtocolError(f"seq: expected an integer in 0..255, got {seq!r}")
    return seq


def check_channel(channel: int, n_motors: int = MAX_MOTORS) -> int:
    """The channel, if it is an integer in 0..n_motors-1 (ProtocolError naming ``channel`` otherwise)."""
    if isinstance(channel, bool) or not isinstance(channel, int) or not 0 <= channel < n_motors:
        raise ProtocolError(f"channel: must be an integer in 0..{n_motors - 1}, got {channel!r}")
    return channel


def encode_request(seq: int, command: Command | str, *args: int, channel: int | None = None) -> bytes:
    """One request frame, e.g. ``encode_request(7, "MOVE", 1200) == b"$7 MOVE 1200*CC\\n"``.

    Args:
        seq: sequence number, 0..255.
        command: the command.
        *args: its integer arguments (without the channel).
        channel: the motor (0..`MAX_MOTORS`-1) of a `CHANNEL_COMMANDS` command, or None for the
            one-motor frame (channel 0; ``STOP``: every channel).
    """
    cmd = Command(command)
    _check_seq(seq)
    if len(args) != N_ARGS[cmd]:
        raise ProtocolError(f"{cmd.value}: expected {N_ARGS[cmd]} argument(s), got {len(args)}")
    if channel is not None:
        if cmd not in CHANNEL_COMMANDS:
            raise ProtocolError(f"{cmd.value}: takes no channel")
        args = (check_channel(channel), *args)
    for a in args:
        if isinstance(a, bool) or not isinstance(a, int) or not INT32_MIN <= a <= INT32_MAX:
            raise ProtocolError(f"{cmd.value}: arguments must be 32-bit integers, got {a!r}")
    return _frame("$", " ".join([str(seq), cmd.value, *map(str, args)]))


@dataclass(frozen=True)
class Request:
    """A decoded request (what the controller sees)."""

    seq: int
    command: str
    args: tuple[int, ...]

    def channel_args(self) -> tuple[int | None, tuple[int, ...]] | None:
        """(channel or None, the other arguments) of a known command, or None when the argument
        count fits neither form (the channel itself is not range-checked here)."""
        try:
            cmd = Command(self.command)
        except ValueError:
            return None
        n = N_ARGS[cmd]
        if len(self.args) == n:
            return None, self.args
        if cmd in CHANNEL_COMMANDS and len(self.args) == n + 1:
            return self.args[0], self.args[1:]
        return None


@dataclass(frozen=True)
class Reply:
    """A decoded reply."""

    seq: int
    ok: bool
    error: ErrorCode
    fields: tuple[str, ...]

    def ints(self) -> tuple[int, ...]:
        """The fields as integers (ProtocolError if one is not)."""
        try:
            return tuple(int(f) for f in self.fields)
        except ValueError:
            raise ProtocolError(f"reply fields are not integers: {self.fields}") from None


def encode_reply(seq: int, error: ErrorCode | int = ErrorCode.NONE, *fields: object) -> bytes:
    """One reply frame; the status is OK exactly when ``error`` is 0."""
    _check_seq(seq)
    err = ErrorCode(error)
    status = "OK" if err == ErrorCode.NONE else "ER"
    return _frame("!", " ".join([str(seq), status, str(int(err)), *map(str, fields)]))


def _split(frame: bytes, start: bytes) -> list[str]:
    line = frame.rstrip(b"\r\n")
    if not line.startswith(start):
        raise ProtocolError(f"frame must start with {start.decode()!r}: {frame[:MAX_FRAME]!r}")
    if len(line) + 1 > MAX_FRAME:
        raise ProtocolError(f"frame longer than {MAX_FRAME} bytes")
    body, star, crc_text = line[1:].rpartition(b"*")
    if not star or not _CRC_RE.fullmatch(crc_text):
        raise ProtocolError(f"frame has no '*CC' checksum (two upper-case hex digits): {frame!r}")
    crc = int(crc_text, 16)
    try:
        text = body.decode("ascii")
    except UnicodeDecodeError:
        raise ProtocolError(f"frame is not ASCII: {frame!r}") from None
    if crc != crc8(body):
        raise ProtocolError(f"checksum mismatch (got {crc:02X}, computed {crc8(body):02X}): {frame!r}")
    tokens = text.split(" ")
    if any(not t for t in tokens) or not text.isprintable():
        raise ProtocolError(f"frame fields must be separated by single spaces: {frame!r}")
    return tokens


_INT_RE = re.compile(r"-?[0-9]{1,10}")
_CRC_RE = re.compile(rb"[0-9A-F]{2}")


def _int(token: str, what: str) -> int:
    if not _INT_RE.fullmatch(token):
        raise ProtocolError(f"{what}: expected a decimal integer, got {token!r}")
    return int(token)


def decode_request(frame: bytes) -> Request:
    """Parse a request frame (the controller's side; the emulator uses it)."""
    tokens = _split(frame, b"$")
    if len(tokens) < 2:
        raise ProtocolError(f"request needs a sequence number and a command: {frame!r}")
    seq = _int(tokens[0], "seq")
    _check_seq(seq)
    return Request(seq, tokens[1], tuple(_int(t, "argument") for t in tokens[2:]))


def decode_reply(frame: bytes) -> Reply:
    """Parse a reply frame (the driver's side)."""
    tokens = _split(frame, b"!")
    if len(tokens) < 3 or tokens[1] not in ("OK", "ER"):
        raise ProtocolError(f"reply needs seq, OK|ER and an error code: {frame!r}")
    seq = _check_seq(_int(tokens[0], "seq"))
    code = _int(tokens[2], "error code")
    try:
        err = ErrorCode(code)
    except ValueError:
        raise ProtocolError(f"unknown error code {code}: {frame!r}") from None
    ok = tokens[1] == "OK"
    if ok != (err == ErrorCode.NONE):
        raise ProtocolError(f"status {tokens[1]} disagrees with error code {code}: {frame!r}")
    return Reply(seq, ok, err, tuple(tokens[3:]))


@dataclass(frozen=True)
class Status:
    """The controller's state as ``STAT`` reports it: ``OK 0 <state> <fault> <pos> <target> <pwm>``."""

    state: State
    fault: Fault
    position_counts: int
    """Encoder position, counts (0 at the last ``ZERO``)."""
    target_counts: int
    """Position target, counts."""
    pwm: int
    """H-bridge duty, -255..255 (sign: direction)."""

    @classmethod
    def from_reply(cls, reply: Reply) -> Status:
        vals = reply.ints()
        if len(vals) != 5:
            raise ProtocolError(f"STAT reply needs 5 fields, got {len(vals)}: {reply.fields}")
        try:
            return cls(State(vals[0]), Fault(vals[1]), vals[2], vals[3], vals[4])
        except ValueError:
            raise ProtocolError(f"STAT reply has an unknown state or fault: {reply.fields}") from None

    def fields(self) -> tuple[int, ...]:
        """The reply fields, in order."""
        return (int(self.state), int(self.fault), self.position_counts, self.target_counts, self.pwm)
