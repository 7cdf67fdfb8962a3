"""The certified optimum of a design problem's grid: every grid point evaluated by the batched solver.

Every segmentation (d_1..d_N on the d grid with sum d_n = L), every crossing choice (the fixed
crossings, or each placement of the free ones) and every winding of the w grid is one grid point.
The work is cut into units of up to ``chunk`` segmentations of one crossing choice; a unit is one
call of the batched solver (`cr_design.optimize.batch_fitness.z_table`, the GA's z table:
each segmentation wound from straight through the whole w grid) and returns the number of points evaluated and failed and
its ten best points. Units are independent, so they can run in any process (a pool or a Dask
cluster) and a run can resume from the units already done. No I/O here.

z of a point is Eq. 5 against the problem's target, exactly what the GA's ``w-gene`` fitness
gives for that genome (tests/test_exhaustive.py); a failed solve (past the design's reach) is
counted and never the optimum.
"""

from __future__ import annotations

import functools
import itertools
from dataclasses import dataclass

import numpy as np

from cr_design.errors import InputError
from cr_design.optimize.problem import DesignProblem, Problem

#: Points kept per unit and in the result.
KEEP = 10


@dataclass(frozen=True)
class GridPoint:
    """One grid point and its z."""

    k: tuple[int, ...]
    """d-grid index of each segment (sum = problem.d_index_sum)."""
    crossings: tuple[int, ...]
    """Crossing segments (1-based)."""
    w_index: int
    """Index into the w grid."""
    z_mm2: float
    """Eq. 5, mm^2."""

    def to_dict(self) -> dict:
        return {"k": list(self.k), "crossings": list(self.crossings), "w_index": self.w_index, "z_mm2": self.z_mm2}

    @staticmethod
    def from_dict(obj: dict) -> GridPoint:
        return GridPoint(tuple(int(v) for v in obj["k"]), tuple(int(v) for v in obj["crossings"]),
                         int(obj["w_index"]), float(obj["z_mm2"]))


@dataclass(frozen=True)
class Unit:
    """A piece of the grid: segmentations ``start..stop`` (in `compositions` order) of one crossing choice."""

    index: int
    crossings: tuple[int, ...]
    start: int
    stop: int


@dataclass(frozen=True)
class UnitResult:
    """What one unit found."""

    index: int
    evaluated: int
    """Grid points evaluated (segmentations x windings)."""
    failed: int
    """Of those, the ones without an accepted equilibrium."""
    best: tuple[GridPoint, ...]
    """Up to KEEP best points, best first."""

    def to_dict(self) -> dict:
        return {"index": self.index, "evaluated": self.evaluated, "failed": self.failed,
                "best": [p.to_dict() for p in self.best]}

    @staticmethod
    def from_dict(obj: dict) -> UnitResult:
        return UnitResult(int(obj["index"]), int(obj["evaluated"]), int(obj["failed"]),
                          tuple(GridPoint.from_dict(p) for p in obj["best"]))


@functools.lru_cache(maxsize=8)
def compositions(total: int, parts: int, high: int) -> tuple[tuple[int, ...], ...]:
    """All vectors of ``parts`` integers in 0..high that sum to ``total``, in lexicographic order."""
    out: list[tuple[int, ...]] = []

    def rec(prefix: tuple[int, ...], left: int, n: int) -> None:
        if n == 1:
            if 0 <= left <= high:
                out.append(prefix + (left,))
            return
        for first in range(max(0, left - high * (n - 1)), min(high, left) + 1):
            rec(prefix + (first,), left - first, n - 1)

    rec((), total, parts)
    return tuple(out)


def crossing_choices(problem: Problem) -> list[tuple[int, ...]]:
    """Every crossing choice of the problem: its fixed crossings, or each placement of the free ones.

    Raises:
        InputError: ``upto`` crossings (not enumerated) or a multi-target problem.
    """
    if not isinstance(problem, DesignProblem):
        raise InputError("--target: the exhaustive search takes one target")
    if problem.crossings == "upto":
        raise InputError("--crossings: upto:K is not enumerated; give free:K, none or the indices")
    if problem.crossings == "free":
        return [tuple(c) for c in itertools.combinations(range(1, problem.n_segments + 1), problem.free_crossings)]
    return [tuple(problem.crossings)]


def units(problem: Problem, chunk: int = 2000) -> list[Unit]:
    """The problem's grid cut into units of at most ``chunk`` segmentations (same order every run)."""
    n = len(compositions(problem.d_index_sum, problem.n_segments, problem.d_grid.size - 1))
    out = []
    for c in crossing_choices(problem):
        for start in range(0, n, chunk):
            out.append(Unit(len(out), c, start, min(n, start + chunk)))
    return out


def grid_size(problem: Problem) -> int:
    """Grid points: segmentations x crossing choices x windings."""
    n = len(compositions(problem.d_index_sum, problem.n_segments, problem.d_grid.size - 1))
    return n * len(crossing_choices(problem)) * problem.w_grid.size


def evaluate_unit(problem: DesignProblem, unit: Unit) -> UnitResult:
    """Every grid point of ``unit`` by the batched solver (the task sent to executors)."""
    from cr_design.optimize.batch_fitness import z_table

    ks = compositions(problem.d_index_sum, problem.n_segments, problem.d_grid.size - 1)[unit.start:unit.stop]
    designs = [problem.base_design(k, unit.crossings if problem.crossings == "free" else ()) for k in ks]
    table, _ = z_table(problem, designs, problem.w_grid.values)
    z = table[:, 0]  # (B, W): one target
    flat = np.argsort(z, axis=None, kind="stable")[:KEEP]
    best = []
    for f in flat:
        b, w = divmod(int(f), z.shape[1])
        if np.isfinite(z[b, w]):
            best.append(GridPoint(tuple(ks[b]), designs[b].crossings, w, float(z[b, w])))
    return UnitResult(unit.index, int(z.size), int(np.sum(~np.isfinite(z))), tuple(best))


def merge(results: list[UnitResult]) -> tuple[int, int, tuple[GridPoint, ...]]:
    """(evaluated, failed, the KEEP best points) over units."""
    points = sorted((p for r in results for p in r.best), key=lambda p: (p.z_mm2, p.k, p.crossings, p.w_index))
    return sum(r.evaluated for r in results), sum(r.failed for r in results), tuple(points[:KEEP])
