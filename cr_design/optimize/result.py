"""The outcome of an optimization run: the best design, its errors and how the run went."""

from __future__ import annotations

import json
from dataclasses import dataclass, field

from cr_design.design import Design
from cr_design.optimize.config import OptimizerConfig
from cr_design.optimize.problem import Problem
from cr_design.shape import Shape


@dataclass(frozen=True)
class PoseResult:
    """One pose of the optimized design: its target, winding and error."""

    target: str
    """Target spec."""
    winding_mm: float
    """The design's winding for this pose, mm."""
    w_grid_value: float
    """The w-grid value it came from (paper units when ``winding_scale == "paper"``), mm."""
    z_mm2: float
    """z of Eq. 5, mm^2 (recomputed by a fresh solve of the saved design)."""
    E_percent: float
    """E of Eq. 6, percent."""
    converged: bool
    """Whether the fresh solve converged."""
    message: str = "ok"
    """The fresh solve's message (why it failed, when it did)."""
    shape: Shape | None = field(default=None, compare=False, repr=False)
    """The fresh solve's :class:`~cr_design.shape.Shape` (for plots; not part of the report)."""


@dataclass(frozen=True)
class OptimizationResult:
    """What :func:`~cr_design.optimize.optimize` returns.

    ``E_percent`` and ``z_mm2`` are recomputed from ``design`` by a fresh reduced-model solve (as
    ``cr-design simulate`` does), not copied from the GA's bookkeeping. For several poses,
    ``z_mm2`` is the objective (sum or max of the poses' z) and ``E_percent`` the RMS error over
    all poses' points, sqrt(sum z / (T M L^2)).
    """

    design: Design
    """The best design (winding set; ``poses`` set for a multi-target problem)."""
    E_percent: float
    """E, percent."""
    z_mm2: float
    """z (objective), mm^2."""
    poses: tuple[PoseResult, ...]
    """Per pose (one entry for a single target)."""
    generations: int
    """Generations evaluated."""
    evaluations: int
    """Distinct candidates evaluated (repeated genomes are looked up, not re-solved)."""
    solves: int
    """Equilibrium solves (IPOPT calls) behind those evaluations."""
    failed_solves: int
    """Solves that did not converge (penalized, never fatal)."""
    wall_s: float
    """Wall time of the run, s (summed over resumed parts)."""
    history: tuple[float, ...]
    """Best E (percent, from the GA's fitness) after each generation."""
    history_s: tuple[float, ...]
    """Elapsed wall time at the end of each generation, s (same length as ``history``)."""
    stop_reason: str
    """``"z-threshold"``, ``"generations"`` or ``"budget"``."""
    seed: int
    """The seed."""
    problem: Problem
    """The problem."""
    config: OptimizerConfig
    """The optimizer config (resolved: ``variant`` is concrete)."""

    @property
    def failed_poses(self) -> list[tuple[int, PoseResult]]:
        """The poses (1-based index, pose) whose fresh solve failed: the result rests on them."""
        return [(i, p) for i, p in enumerate(self.poses, start=1) if not p.converged]

    @property
    def pose_E_percent(self) -> list[float]:
        """E per pose, percent."""
        return [p.E_percent for p in self.poses]

    def time_to_reach(self, E_percent: float) -> float | None:
        """Wall time (s) at the end of the first generation whose best E <= ``E_percent``; None if never."""
        for e, t in zip(self.history, self.history_s):
            if e <= E_percent:
                return t
        return None

    def to_report_dict(self) -> dict:
        """The report.json object of ``cr-design optimize`` (with ``"poses"`` for several targets)."""
        from cr_design.io import design_to_dict, dumps

        problem = json.loads(dumps(self.problem.to_dict()))
        targets = [p.target for p in self.poses]
        out = {
            "schema_version": 1,
            "target": targets[0] if len(targets) == 1 else targets,
            "study": self.problem.study,
            "E_percent": self.E_percent,
            "z_mm2": self.z_mm2,
            "seed": self.seed,
            "generations": self.generations,
            "evaluations": self.evaluations,
            "solves": self.solves,
            "failed_solves": self.failed_solves,
            "wall_s": self.wall_s,
            "stop_reason": self.stop_reason,
            "variant": self.config.variant,
            "winding_mm": self.design.winding_mm,
            "history": list(self.history),
            "history_s": list(self.history_s),
            "design": design_to_dict(self.design),
            "problem": problem,
            "config": self.config.to_dict(),
        }
        if len(self.poses) > 1 or self.design.poses:
            out["objective"] = self.problem.objective
            out["poses"] = [
                {"target": p.target, "E_percent": p.E_percent, "z_mm2": p.z_mm2, "winding_mm": p.winding_mm,
                 "w_grid_value": p.w_grid_value, "converged": p.converged, "message": p.message}
                for p in self.poses
            ]
        return out
