"""A command's figures drawn by a child process that imports matplotlib while the command computes.

``cr-design optimize`` ends with two PNGs (shape.png, convergence.png). Importing pyplot and the
package's plotting costs about 1.1 s and drawing and saving both about 0.6 s, all of it after the
search, while the GA runs on one core (the batched solver, no pool) and the machine has two.
`PlotAhead` forks a child at the command's start (Linux; elsewhere, or if the child fails, the
figures are drawn in this process as before): it imports the plotting modules at once, then
waits for one job (a picklable function and its arguments), runs it and answers. The figures
are the same files; only when they are drawn changes.
"""

from __future__ import annotations

import multiprocessing
import sys
from collections.abc import Callable
from typing import Any


def _serve(conn: Any) -> None:
    """The child: import the plotting modules, then run one job from ``conn`` and answer
    ``(True, None)`` or ``(False, exception)``."""
    try:
        import cr_design.plotting.optimization  # noqa: F401  (pyplot and the package's style)
    except Exception:  # the job, if any, then reports its own error  # noqa: BLE001
        pass
    try:
        job = conn.recv()
    except (EOFError, OSError, KeyboardInterrupt):
        return
    try:
        fn, args = job
        fn(*args)
        conn.send((True, None))
    except BaseException as exc:  # noqa: BLE001  (sent to the parent, which raises it)
        try:
            conn.send((False, exc))
        except Exception:  # noqa: BLE001  (an exception that does not pickle)
            conn.send((False, RuntimeError(repr(exc))))
    finally:
        conn.close()


class PlotAhead:
    """A child process, forked now, that imports matplotlib and later runs one plotting job.

    Use as a context manager around the command; `run` hands the job over and waits for it. A
    child that cannot be forked, or that died, falls back to running the job in this process.
    """

    def __init__(self) -> None:
        self._proc: Any = None
        self._conn: Any = None
        if sys.platform != "linux":
            return
        try:
            ctx = multiprocessing.get_context("fork")
            self._conn, child = ctx.Pipe()
            self._proc = ctx.Process(target=_serve, args=(child,), name="cr-design-plots", daemon=True)
            self._proc.start()
            child.close()
        except (OSError, ValueError):
            self._proc = self._conn = None

    def run(self, fn: Callable[..., None], *args: Any) -> None:
        """``fn(*args)`` in the child (both picklable), waiting for it to end; its exception is
        raised here. In this process where there is no child, or the child died before answering."""
        if self._proc is None:
            fn(*args)
            return
        try:
            self._conn.send((fn, args))
            ok, exc = self._conn.recv()
        except (EOFError, OSError, BrokenPipeError):  # the child died: draw them here
            self.close()
            fn(*args)
            return
        self.close()
        if not ok:
            raise exc

    def close(self) -> None:
        """End the child (if it is still there) and its pipe."""
        if self._conn is not None:
            self._conn.close()
            self._conn = None
        if self._proc is not None:
            self._proc.join(timeout=5.0)
            if self._proc.is_alive():
                self._proc.terminate()
                self._proc.join()
            self._proc = None

    def __enter__(self) -> PlotAhead:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()
