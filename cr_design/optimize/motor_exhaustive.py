"""The certified optimum of a small several-motor grid: every body and every set of windings.

A grid point is a body (a segmentation on the d grid, each tendon's side, end disc and crossings
as `cr_design.optimize.motors` lays them out) and, per target, one motor-grid index per motor.
For each body every K-tuple of motor-grid windings is solved once (a cold solve, exactly the
``w-gene`` fitness of `cr_design.optimize.motor_fitness`), each target takes its best tuple, and
the body's objective is the sum (or max) of those; the optimum is the best body, its poses
confirmed as ``simulate`` solves them (`certify`). Its cost is
bodies x W^K solves (W the motor grid's size), so only small grids finish: e.g. N = 3, d on
30..90/30, no crossings, w on 20..60/20 (W = 7): 7 x 36 x 49 = 12,348 solves. No I/O here.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from cr_design.optimize.config import FitnessConfig
from cr_design.optimize.exhaustive import compositions
from cr_design.optimize.fitness import combine
from cr_design.optimize.ga import Genome
from cr_design.optimize.motors import Body


@dataclass(frozen=True)
class MotorOptimum:
    """The certified optimum of a several-motor grid."""

    genome: Genome
    """The best genome (its w genes: each target's best windings)."""
    z_mm2: float
    """Its objective (sum or max of the poses' z), mm^2."""
    pose_z_mm2: tuple[float, ...]
    """z per target, mm^2."""
    bodies: int
    """Bodies evaluated."""
    solves: int
    """Solves (bodies x W^K)."""
    failed: int
    """Of those, the ones that failed (never the optimum)."""
    confirmed: int = 0
    """Of the solves, those by ``simulate`` that confirmed the best bodies' poses."""
    batched_z_mm2: float = float("nan")
    """The best objective by the batched solver alone, mm^2 (below ``z_mm2`` where an equilibrium
    that it finds is not the one ``simulate`` finds)."""


def bodies(problem) -> list[Genome]:
    """Every body of the problem's grid as a genome without w genes' values (zeros), in a fixed order:
    segmentations x each tendon's (side, end disc, crossings). Tendons are distinct motors, so
    bodies that differ only by the order of their tendons are both listed."""
    from cr_design.optimize.motors import motor_layout

    lay = motor_layout(problem, len(problem.targets))
    n, c = problem.n_segments, problem.n_free_crossings
    ks = compositions(problem.d_index_sum, n, problem.d_grid.size - 1)
    routes = []
    for side in (0, 1):
        for end in range(1, n + 1):
            crossings = [()] if not c else [tuple(sorted(s + (0,) * (c - len(s))))
                                            for m in range(c + 1)
                                            for s in itertools.combinations(range(1, end + 1), m)]
            routes += [(side, end, x) for x in crossings]
    out = []
    for k in ks:
        for combo in itertools.product(routes, repeat=problem.motors):
            j = tuple(v for _, _, x in combo for v in x)
            r = tuple(v for side, end, _ in combo for v in (side, end))
            out.append(tuple(k) + j + (0,) * lay.n_w + r)
    return out


def certify(problem, config: FitnessConfig | None = None) -> MotorOptimum:
    """Every grid point of a several-motor ``problem`` (see the module docstring), the optimum's
    poses confirmed as ``simulate`` solves them: bodies in ascending order of their batched
    objective, each target's windings in ascending order of their batched z, confirmed
    (`MotorEvaluator.confirmed_best`) until the next batched value is no better than the best
    confirmed one. Exact where no point's confirmed z is below its batched z (opposing taut tendons
    can have several equilibria, and the batched cold solve may find one that ``simulate`` does
    not: then the point counts at ``simulate``'s)."""
    from cr_design.optimize.motor_fitness import MotorEvaluator

    ev = MotorEvaluator(problem, config or FitnessConfig(variant="w-gene"))
    lay = ev.layout
    size, k = lay.w_max + 1, problem.motors
    grid = list(itertools.product(range(size), repeat=k))
    solves = failed = count = 0
    ranked = []
    for genome in bodies(problem):
        body = Body(problem, lay, genome)
        ev.solves = ev.failed = 0
        table = {idx: ev.solve_at(body, idx)[0] for idx in grid}
        solves, failed, count = solves + ev.solves, failed + ev.failed, count + 1
        low = combine(problem, np.min(np.stack(list(table.values())), axis=0))
        ranked.append((low, count, genome, body, table))
    ranked.sort(key=lambda r: (r[0], r[1]))
    best: tuple[float, Genome, tuple[float, ...]] | None = None
    ev.solves = ev.failed = 0
    for low, _, genome, body, table in ranked:
        if best is not None and low >= best[0]:
            break
        pick, pose = ev.confirmed_best(body, table, most=len(grid))
        z = combine(problem, pose)
        if best is None or z < best[0]:
            g = genome[:lay.n_d + lay.n_j] + tuple(int(v) for v in pick.ravel()) + genome[lay.n_d + lay.n_j + lay.n_w:]
            best = (z, g, tuple(float(v) for v in pose))
    return MotorOptimum(best[1], best[0], best[2], count, solves + ev.solves, failed + ev.failed,
                        ev.confirmed, ranked[0][0])
