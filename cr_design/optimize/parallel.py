"""Where fitness evaluations run: this process, a local process pool, or a Dask cluster.

Everything goes through `concurrent.futures.Executor`. The local pool's workers (and Dask
workers) keep one evaluator per problem in a module-level cache
(`cr_design.optimize.fitness.evaluator_for`), so each worker builds its CasADi solvers once.
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import Executor, Future

from cr_design.errors import InputError


class InlineExecutor(Executor):
    """An Executor that runs each task at once in the calling process (``workers == 1``)."""

    def submit(self, fn: Callable, /, *args, **kwargs) -> Future:
        fut: Future = Future()
        try:
            fut.set_result(fn(*args, **kwargs))
        except BaseException as exc:  # noqa: BLE001 - handed to the caller through the future
            fut.set_exception(exc)
        return fut


def default_workers(batched: bool = False) -> int:
    """The processes a local run uses by default: the CPUs this process may use, or 1 for a
    ``batched`` fitness. A batched generation is a few tens of milliseconds of work, too little for
    a pool to pay for its start (the fork, the kernel's load in each worker) and its messages: the
    plain circle on defaults took 16.1 s wall and 15.8 CPU s with two workers, 14.1 s wall and
    13.6 CPU s in one process (benchmarks/bench_wall.py, 2 cores at load 2.5-2.8)."""
    if batched:
        return 1
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def warm_batched_solver() -> None:
    """Load the batched solver's compiled kernel into this process (Numba compiles it where its
    cache is empty): one sweep of a two-segment rod at one winding."""
    from cr_design.design import Design
    from cr_design.models.batch.solver import sweep

    sweep([Design((50.0, 50.0))], [[1.0]], [0.0])


def _warm_worker(batched: bool = False) -> None:
    """Pool initializer: import the heavy modules once per worker, the batched solver's kernel for a
    ``batched`` run, else CasADi (the single-design model); a worker forked from a warmed parent
    has them already."""
    import cr_design.optimize.fitness  # noqa: F401

    if batched:
        warm_batched_solver()
    else:
        import casadi  # noqa: F401


@contextlib.contextmanager
def local_executor(workers: int | None, batched: bool = False) -> Iterator[tuple[Executor, int]]:
    """A process pool over ``workers`` CPUs (or this process for 1); yields (executor, workers).

    ``batched``: the tasks run the batched solver. A forked pool's workers then inherit its kernel
    from this process, loaded (or compiled) once here, not once per worker. ``workers`` None: all
    CPUs, except for a ``batched`` run: this process (`default_workers`).
    """
    n = workers or default_workers(batched)
    if n <= 1:
        yield InlineExecutor(), 1
        return
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor

    import threading

    # fork is fast and works from any __main__ (stdin, notebooks); with other threads running
    # (a Dask client, say) forking is unsafe, so use forkserver (needs an importable __main__)
    methods = mp.get_all_start_methods()
    method = "fork" if "fork" in methods and threading.active_count() == 1 else (
        "forkserver" if "forkserver" in methods else "spawn")
    ctx = mp.get_context(method)
    if method == "fork":
        _warm_worker(batched)
    pool = ProcessPoolExecutor(max_workers=n, mp_context=ctx, initializer=_warm_worker, initargs=(batched,))
    try:
        yield pool, n
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


@contextlib.contextmanager
def dask_executor(address: str, timeout_s: float = 10.0) -> Iterator[tuple[Executor, int]]:
    """An executor on the Dask scheduler at ``address`` (``tcp://host:8786``).

    Raises:
        InputError: ``distributed`` is not installed or the scheduler cannot be reached.
    """
    try:
        from distributed import Client
    except ImportError:
        raise InputError("--scheduler: needs the 'distributed' package (pip install 'cr-design[distributed]')") from None
    _check_reachable(address, timeout_s)
    try:
        client = Client(address, timeout=timeout_s, set_as_default=False)
    except (OSError, TimeoutError, ValueError) as exc:
        raise InputError(f"--scheduler: cannot reach a Dask scheduler at {address!r} ({exc.__class__.__name__})") from None
    try:
        workers = max(1, sum(client.nthreads().values()))
        yield client.get_executor(pure=False), workers
    finally:
        client.close()


def _check_reachable(address: str, timeout_s: float) -> None:
    """Fail fast (one line) when a tcp:// scheduler address refuses connections."""
    import socket
    from urllib.parse import urlsplit

    if not isinstance(address, str) or not address:
        raise InputError(f"--scheduler: expected an address like tcp://host:8786, got {address!r}")
    parts = urlsplit(address if "://" in address else f"tcp://{address}")
    if parts.scheme not in ("tcp", "tls"):
        return  # inproc:// and others: let Dask decide
    try:
        host, port = parts.hostname, parts.port or 8786
    except ValueError:
        raise InputError(f"--scheduler: bad address {address!r}") from None
    try:
        socket.create_connection((host, port), timeout=timeout_s).close()
    except OSError as exc:
        raise InputError(f"--scheduler: cannot reach a Dask scheduler at {address!r} ({exc.strerror or exc})") from None


def chunks(items: Sequence, workers: int) -> list[list]:
    """Split ``items`` into about 2 chunks per worker (keeps order)."""
    if not items:
        return []
    n = max(1, min(len(items), 2 * workers))
    size = -(-len(items) // n)
    return [list(items[i:i + size]) for i in range(0, len(items), size)]


def evaluate_on(executor: Executor, workers: int, fitness: Callable[..., list], problem: object, config: object,
                genomes: list) -> list:
    """``fitness(problem, config, part)`` for the genomes split into [`chunks`][cr_design.optimize.parallel.chunks], run on
    ``executor``; the evaluations in the genomes' order."""
    futures = [executor.submit(fitness, problem, config, part) for part in chunks(genomes, workers)]
    out: list = []
    for f in futures:
        out.extend(f.result())
    return out
