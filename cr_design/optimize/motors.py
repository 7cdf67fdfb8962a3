"""Several motors, one tendon each: the genes of each tendon's route and of the motors' windings.

With ``problem.motors`` = K >= 2 (NOTES.md, "Several tendons and motors") the genome is
``[k_1..k_N | j (c per tendon) | w (K per target, target-major) | r (side, end disc per tendon)]``
([`GeneLayout`][cr_design.optimize.ga.GeneLayout]):

* tendon t is wound by motor t (K tendons); its side gene puts it at +R (0) or -R (1) at the base,
  its end-disc gene (1..N) is the disc it is anchored at;
* with ``crossings="free"`` or ``"upto"`` each tendon has up to ``free_crossings`` crossing genes
  (a gene 0 is no crossing; with several tendons a tendon that does not cross is the common case,
  so ``free`` is read as ``upto``); fixed crossings are every tendon's; a crossing above a tendon's
  end disc is dropped;
* a motor's winding comes from the signed motor grid `motor_values` (the w grid mirrored through
  0: a negative winding pays the tendon out, so that it can go slack while another tendon bends
  the rod away from it); the ``"paper"`` scale maps w to ``w l0_t / L`` with l0_t the tendon's
  straight path to its end disc (for a tendon to the tip, today's rule).

K = 1 is today's problem, genome and designs (this module is not used).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from cr_design.design import Design, Pose, tendon_path_straight_mm
from cr_design.errors import InputError
from cr_design.optimize.ga import GeneLayout

#: Most motors (and tendons) of a design (the design file's limit).
MAX_MOTORS = 4

__all__ = ["MAX_MOTORS", "Body", "check_motors", "decode", "motor_layout", "motor_values", "pose_design"]


def check_motors(problem) -> None:
    """Validate ``problem.motors`` (1..`MAX_MOTORS`) and what several motors rule out.

    Raises:
        InputError: naming ``motors (--motors)`` and the allowed values.
    """
    k = problem.motors
    if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or not 1 <= int(k) <= MAX_MOTORS:
        raise InputError(f"motors (--motors): expected an integer in 1..{MAX_MOTORS}, got {k!r}")
    object.__setattr__(problem, "motors", int(k))
    if k > 1 and getattr(problem, "monotone_windings", False):
        raise InputError("--monotone: one motor only (with several motors each winding has its own sign)")


def motor_values(problem) -> NDArray[np.float64]:
    """The signed grid of one motor's winding, w-grid units, ascending: -w..., 0, w... (the w grid's
    positive values mirrored through 0), shape (2 n + 1,)."""
    w = problem.w_grid.values
    pos = w[w > 0]
    return np.concatenate([-pos[::-1], [0.0], pos])


def motor_layout(problem, n_targets: int) -> GeneLayout:
    """The genome layout of a problem with ``problem.motors`` >= 2 (see the module docstring)."""
    k = problem.motors
    c = problem.n_free_crossings
    values = motor_values(problem)
    start = problem.w_grid.value((problem.w_grid.size - 1) // 3)
    return GeneLayout(
        n_d=problem.n_segments, k_max=problem.d_grid.size - 1, k_sum=problem.d_index_sum,
        n_j=c * k, j_optional=bool(c), j_block=c, n_w=n_targets * k, w_max=values.size - 1,
        monotone=False, n_r=2 * k, w_start=int(np.argmin(np.abs(values - start))),
    )


class Body:
    """One body of a several-motor problem: segments, the tendons' routes and the windings of
    each motor from its w genes.

    Args:
        problem: the problem (``motors`` >= 2).
        layout: its `motor_layout`.
        genome: one genome, shape (layout.size,).
    """

    def __init__(self, problem, layout: GeneLayout, genome) -> None:
        from cr_design.design import TendonRoute

        g = np.asarray(genome, dtype=np.int64)
        d, j, w = layout.split(g)
        r = layout.routes(g)
        self.problem = problem
        self.segments_mm = problem.segments_mm(d)
        R, mu = problem.radius_mm, problem.friction_coefficient
        routes = []
        for t, block in enumerate(layout.j_blocks if problem.n_free_crossings else [None] * problem.motors):
            end = int(r[2 * t + 1])
            cross = problem.crossings if block is None else j[block]
            cross = tuple(sorted(int(v) for v in cross if 0 < int(v) <= end))
            routes.append(TendonRoute(offset_mm=R if int(r[2 * t]) == 0 else -R, crossings=cross, end_disc=end,
                                      friction_coefficient=mu, motor=t))
        self.routes = tuple(routes)
        """The tendons, tendon t on motor t."""
        self.w_genes = w.reshape(-1, problem.motors)
        """The w genes, shape (T, K): one motor-grid index per target and motor."""
        self.l0_mm = np.array([tendon_path_straight_mm(self.segments_mm[:t.end_disc], t.crossings, R)
                               for t in self.routes])
        """Each tendon's straight path from the base to its end disc, mm, shape (K,)."""

    def windings_mm(self, index: NDArray[np.int64] | tuple[int, ...]) -> tuple[float, ...]:
        """The motors' windings, mm, for motor-grid indices ``index`` (shape (K,))."""
        w = motor_values(self.problem)[np.asarray(index, dtype=np.int64)]
        if self.problem.winding_scale == "paper":
            w = w * self.l0_mm / self.problem.length_mm
        return tuple(float(v) for v in w)

    def design(self, index: NDArray[np.int64] | tuple[int, ...]) -> Design | None:
        """The design at motor-grid indices ``index`` (shape (K,)); None where a winding is not
        below its tendon's length (only on the ``"tendon"`` scale: a failed solve, not an error)."""
        try:
            return pose_design(self.problem, self.segments_mm, self.routes, [self.windings_mm(index)])
        except InputError:
            return None


def pose_design(problem, segments_mm: tuple[float, ...], routes: tuple, windings_mm: list[tuple[float, ...]],
                targets: tuple[str, ...] = ()) -> Design:
    """The design with ``routes`` at the first of ``windings_mm`` (one tuple of K windings per
    pose), with one pose per target where ``targets`` are given."""
    from dataclasses import replace

    base = problem.base_design([0] * problem.n_segments)
    poses = tuple(Pose(t, windings_mm=tuple(w)) for t, w in zip(targets, windings_mm))
    return replace(base, segments_mm=tuple(segments_mm), crossings=(), tendons=tuple(routes),
                   windings_mm=tuple(windings_mm[0]), poses=poses)


def decode(problem, layout: GeneLayout, genome, w_index: tuple[int, ...]) -> tuple[Body, NDArray[np.int64]]:
    """The body of ``genome`` and its evaluation's windings ``w_index`` (T x K motor-grid indices,
    target-major) as an array of shape (T, K)."""
    body = Body(problem, layout, genome)
    return body, np.asarray(w_index, dtype=np.int64).reshape(-1, problem.motors)



def encode(problem, layout: GeneLayout, design: Design) -> tuple[tuple[int, ...], NDArray[np.int64]]:
    """The genome of a several-motor ``design`` (its w genes: the first pose's windings, or the
    design's) and the motor-grid indices of every pose, shape (T, K): the inverse of `Body` and
    `pose_design` for a design the problem can give.

    Raises:
        InputError: a segment, route or winding the problem's grids and layout cannot give.
    """
    d = tuple(problem.d_grid.index_of(v) for v in design.segments_mm)
    routes = design.routes
    if len(routes) != problem.motors or [t.motor for t in routes] != list(range(problem.motors)):
        raise InputError(f"tendons: expected {problem.motors} tendons, tendon t on motor t")
    j: list[int] = []
    r: list[int] = []
    for t in routes:
        if problem.n_free_crossings:
            c = list(t.crossings)
            if len(c) > problem.n_free_crossings:
                raise InputError(f"tendons[].crossings: at most {problem.n_free_crossings}, got {c}")
            j += sorted([0] * (problem.n_free_crossings - len(c)) + c)
        r += [0 if t.offset_mm > 0 else 1, int(t.end_disc)]
    l0 = np.array([tendon_path_straight_mm(design.segments_mm[:t.end_disc], t.crossings, abs(t.offset_mm))
                   for t in routes])
    values = motor_values(problem)
    poses = [p.windings_mm for p in design.poses] or [design.windings_mm]
    index = []
    for ws in poses:
        w = np.asarray(ws, dtype=float)
        if problem.winding_scale == "paper":
            w = w * problem.length_mm / l0
        i = np.abs(values[None, :] - w[:, None]).argmin(axis=1)
        if not np.allclose(values[i], w, atol=1e-6):
            raise InputError(f"windings_mm: {list(ws)} is not on the motor grid")
        index.append(i)
    index = np.array(index, dtype=np.int64)
    return d + tuple(j) + tuple(int(v) for v in index.ravel()) + tuple(r), index
