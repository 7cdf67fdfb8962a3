"""What the ``hw`` sub-commands share: the --port and motion options, the controller, the progress
bar, SIGTERM as Ctrl-C and the one-line report of a hardware fault."""

from __future__ import annotations

import signal
import sys
from contextlib import contextmanager

from cr_design.cli._common import positive_float


def port_parser(hw_sub, name: str, help_: str, description: str, port_required: bool = True):
    """A sub-command that talks to the controller: --port and --reply-timeout."""
    q = hw_sub.add_parser(name, help=help_, description=description)
    q.add_argument("--port", required=port_required, help="serial port (/dev/ttyACM0, COM3, /dev/pts/N)")
    q.add_argument("--reply-timeout", type=positive_float("--reply-timeout"), default=0.25, metavar="S",
                   help="seconds to wait for one reply (default 0.25)")
    return q


def add_motion_options(q, motions: str = "motion") -> None:
    """--timeout and --log of a sub-command that moves the motor."""
    q.add_argument("--timeout", type=positive_float("--timeout"), default=60.0, metavar="S",
                   help="longest motion time, s (default 60)")
    q.add_argument("--log", metavar="LOG", help=f"experiment log (JSONL) to append the {motions} to")


def motor_index(text: str) -> int:
    """An argparse type: a motor index, 0..MAX_MOTORS-1."""
    from cr_design.cli._common import non_negative_int
    from cr_design.hardware.protocol import MAX_MOTORS

    import argparse

    m = non_negative_int("--motor")(text)
    if m >= MAX_MOTORS:
        raise argparse.ArgumentTypeError(f"--motor must be in 0..{MAX_MOTORS - 1}, got {text!r}")
    return m


def fail(exc: Exception) -> int:
    print(f"cr-design: error: {exc}", file=sys.stderr)
    return 1


@contextmanager
def sigterm_as_interrupt():
    """SIGTERM raises KeyboardInterrupt, so that the motor is stopped as on Ctrl-C."""

    def handler(signum, frame):
        raise KeyboardInterrupt

    try:
        old = signal.signal(signal.SIGTERM, handler)
    except ValueError:  # not the main thread (tests calling main() from a thread)
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, old)


def controller(args, **kw):
    from cr_design.hardware.driver import Controller

    return Controller(args.port, timeout_s=args.reply_timeout, **kw)


def progress(target: int, start: int):
    from cr_design.progress import Progress

    total = max(1, abs(target - start))
    bar = Progress(total, "wind", enabled=sys.stderr.isatty())

    def on_status(st) -> None:
        done = min(total, abs(st.position_counts - start))
        bar.update(done - bar.count, f"{st.position_counts} counts")

    return bar, on_status
