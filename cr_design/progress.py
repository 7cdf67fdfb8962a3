"""The progress bar on stderr for long work: a thin layer over tqdm.

Callers (the optimizer's, the reproduction's and the motor's loops, through the CLI) see one
small interface: ``Progress(total, label)`` as a context manager, ``update(n, text)``, ``count``.
"""

from __future__ import annotations

import sys
import time

from tqdm import tqdm


class _Bar(tqdm):
    """tqdm without its monitor thread: a thread in the process makes the optimizer's process pool
    start its workers by forkserver instead of fork ([`cr_design.optimize.parallel.local_executor`][cr_design.optimize.parallel.local_executor]),
    which costs each run seconds; the monitor only shortens a stalled bar's redraw interval."""

    monitor_interval = 0


class Progress:
    """Progress of ``total`` steps, drawn on stderr by tqdm.

    Use as a context manager; ``update(n, text)`` advances by ``n`` steps and shows ``text``
    beside the bar (``best E 2.31 %``). ``enabled=False`` silences it. On a stream that is not a
    terminal (a log file, CI) it redraws at most every 5 s instead of ``min_interval_s``.
    """

    def __init__(self, total: int | None, label: str, enabled: bool = True, stream=None, min_interval_s: float = 0.2):
        self.total, self.label, self.enabled = total, label, enabled
        self.stream = stream or sys.stderr
        self._count = 0
        tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self._bar = _Bar(total=total, desc=label, file=self.stream, disable=not enabled, leave=True,
                         mininterval=min_interval_s if tty else max(min_interval_s, 5.0),
                         dynamic_ncols=tty, ncols=None if tty else 100, ascii=not tty, unit="step")

    @property
    def count(self) -> int:
        """Steps done so far."""
        return self._count

    @count.setter
    def count(self, value: int) -> None:
        self.update(int(value) - self._count)

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def update(self, n: int = 1, text: str = "") -> None:
        """Advance by ``n`` steps (0: only change the text)."""
        self._count += n
        if not self.enabled:
            return
        if text:
            self._bar.set_postfix_str(text, refresh=False)
        if n:
            self._bar.update(n)
        elif time.time() - self._bar.last_print_t >= self._bar.mininterval:
            self._bar.refresh()

    def close(self) -> None:
        """Finish the bar (its last line stays on the terminal)."""
        self._bar.close()
