"""Observers of an optimization run: the progress bar and the checkpoints, one call per generation.

Both are callbacks of [`cr_design.optimize.optimizer.minimize`][cr_design.optimize.optimizer.minimize] (pymoo's ``Callback``): the
optimizer core hands them a [`Generation`][cr_design.optimize.Generation] and they do the
I/O, the progress bar on stderr and ``checkpoint.json`` in the run's folder.
"""

from __future__ import annotations

from pathlib import Path
from typing import TextIO

from cr_design.optimize.checkpoint import CacheText, save_checkpoint
from cr_design.optimize.state import Generation
from cr_design.progress import Progress


class ProgressBar:
    """The run's progress on stderr (generation, best E, evaluations per second); a context manager."""

    def __init__(self, generations: int, enabled: bool = True, stream: TextIO | None = None) -> None:
        self._bar = Progress(generations, "optimize", enabled=enabled, stream=stream)

    def __enter__(self) -> ProgressBar:
        return self

    def __exit__(self, *exc: object) -> None:
        self._bar.close()

    def __call__(self, g: Generation) -> None:
        if g.started:
            self._bar.count = g.generation
        else:
            self._bar.update(1, f"gen {g.generation} best E {g.best_E_percent:.2f} % {g.rate_per_s:.1f} eval/s")


class Checkpointer:
    """Writes ``checkpoint.json`` into ``folder`` before the first generation of a fresh run (so a
    run killed then resumes too) and after every generation."""

    def __init__(self, folder: str | Path) -> None:
        self.folder = Path(folder)
        self._problem: dict | None = None
        self._cache = CacheText()

    def __call__(self, g: Generation) -> None:
        if g.started and g.resumed:
            return
        if self._problem is None:
            self._problem = g.problem.to_dict()
        save_checkpoint(self.folder, self._problem, g.config.to_dict(), g.seed, g.algorithm.state_dict(), g.state,
                        finished=not g.started and g.stop_reason is not None, cache_text=self._cache)
