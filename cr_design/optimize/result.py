"""The outcome of an optimization run: the best design, its errors and how the run went."""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field

import numpy as np

from cr_design.design import Design
from cr_design.optimize.config import OptimizerConfig
from cr_design.optimize.fitness import Evaluation, layout_for
from cr_design.optimize.ga import Genome
from cr_design.optimize.problem import Problem, design_with_poses
from cr_design.optimize.robust import RobustSummary
from cr_design.optimize.state import RunState
from cr_design.shape import Shape

#: Version of the report.json object; 2: ``config`` holds one object per stage, ``poses`` is always there.
REPORT_SCHEMA = 2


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
    """The fresh solve's [`Shape`][cr_design.shape.Shape] (for plots; not part of the report)."""
    windings_mm: tuple[float, ...] = ()
    """Several motors: each motor's winding for this pose, mm (``winding_mm`` is the first's);
    empty for one motor."""


@dataclass(frozen=True)
class OptimizationResult:
    """What [`optimize`][cr_design.optimize.optimize] returns.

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
    """``"z-threshold"``, ``"generations"``, ``"evaluations"`` or ``"budget"`` ([`Termination.reason`][cr_design.optimize.config.Termination.reason])."""
    seed: int
    """The seed."""
    problem: Problem
    """The problem."""
    config: OptimizerConfig
    """The optimizer config (resolved: ``variant`` is concrete)."""
    robust: RobustSummary | None = None
    """A robust run's winner on its scenarios and on a fresh sample
    ([`RobustSummary`][cr_design.optimize.robust.RobustSummary]); None for a nominal run."""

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
        """The report.json object of ``cr-design optimize``, the one JSON form of a result (read back by
        [`from_report_dict`][cr_design.optimize.result.OptimizationResult.from_report_dict]; ``"objective"`` for several targets)."""
        from cr_design.io import design_to_dict, dumps

        problem = json.loads(dumps(self.problem.to_dict()))
        targets = [p.target for p in self.poses]
        out = {
            "schema_version": REPORT_SCHEMA,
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
            "variant": self.config.fitness.variant,
            "winding_mm": self.design.winding_mm,
            "history": list(self.history),
            "history_s": list(self.history_s),
            "design": design_to_dict(self.design),
            "problem": problem,
            "config": self.config.to_dict(),
        }
        if len(self.poses) > 1 or self.design.poses:
            out["objective"] = self.problem.objective
        if self.robust is not None:
            out["robust"] = self.robust.to_dict()
        out["poses"] = [
            {"target": p.target, "E_percent": p.E_percent, "z_mm2": p.z_mm2, "winding_mm": p.winding_mm,
             "w_grid_value": p.w_grid_value, "converged": p.converged, "message": p.message}
            | ({"windings_mm": list(p.windings_mm)} if p.windings_mm else {})
            for p in self.poses
        ]
        return out

    @classmethod
    def from_report_dict(cls, obj: dict) -> OptimizationResult:
        """Inverse of [`to_report_dict`][cr_design.optimize.result.OptimizationResult.to_report_dict] (the poses' shapes are not part of it: None).

        Raises:
            KeyError, TypeError, ValueError: not such a report.
        """
        from cr_design.io import design_from_dict
        from cr_design.optimize.problem import problem_from_dict

        if obj.get("schema_version") != REPORT_SCHEMA:
            raise ValueError(f"report: schema_version {obj.get('schema_version')!r}, expected {REPORT_SCHEMA}")
        poses = tuple(PoseResult(str(p["target"]), float(p["winding_mm"]), float(p["w_grid_value"]),
                                 float(p["z_mm2"]), float(p["E_percent"]), bool(p["converged"]), str(p["message"]),
                                 windings_mm=tuple(float(v) for v in p.get("windings_mm", ())))
                      for p in obj["poses"])
        return cls(
            design=design_from_dict(obj["design"]), E_percent=float(obj["E_percent"]), z_mm2=float(obj["z_mm2"]),
            poses=poses, generations=int(obj["generations"]), evaluations=int(obj["evaluations"]),
            solves=int(obj["solves"]), failed_solves=int(obj["failed_solves"]), wall_s=float(obj["wall_s"]),
            history=tuple(float(v) for v in obj["history"]), history_s=tuple(float(v) for v in obj["history_s"]),
            stop_reason=str(obj["stop_reason"]), seed=int(obj["seed"]), problem=problem_from_dict(obj["problem"]),
            config=OptimizerConfig.from_dict(obj["config"]),
            robust=RobustSummary.from_dict(obj["robust"]) if obj.get("robust") else None,
        )


def make_result(problem: Problem, config: OptimizerConfig, seed: int, genome: Genome, ev: Evaluation,
                generations: int, state: RunState, stop: str) -> OptimizationResult:
    """The result of a run: its best genome decoded and its error recomputed by fresh solves (as
    ``simulate`` does)."""
    from cr_design.metrics import error_percent_from_z

    layout = layout_for(problem, config.fitness.variant)
    if problem.motors > 1:  # several motors: the tendons and one winding per motor per pose
        design, poses = _motor_poses(problem, layout, genome, ev)
    else:
        d, j, _ = layout.split(np.asarray(genome, dtype=np.int64))
        base = problem.base_design(d, j)
        w_values = [problem.w_grid.value(i) for i in ev.w_index]
        windings = [problem.winding_mm(base, w) for w in w_values]
        design = design_with_poses(problem, base, windings)
        poses = tuple(_pose_result(problem, t, base.with_winding(wm), wm, wv)
                      for t, wm, wv in zip(problem.targets, windings, w_values))
    pose_z = [p.z_mm2 for p in poses]
    z = float(max(pose_z) if problem.objective == "max" else sum(pose_z))
    E = error_percent_from_z(sum(pose_z), len(poses) * problem.points, problem.length_mm)
    return OptimizationResult(
        design=design, E_percent=E, z_mm2=z, poses=poses, generations=generations,
        evaluations=state.evaluations, solves=state.solves, failed_solves=state.failed_solves,
        wall_s=state.elapsed_s, history=tuple(state.history), history_s=tuple(state.history_s), stop_reason=stop,
        seed=seed, problem=problem, config=config,
    )


def _motor_poses(problem: Problem, layout, genome: Genome, ev: Evaluation) -> tuple[Design, tuple[PoseResult, ...]]:
    """Several motors: the design with its tendons and one pose per target (each motor's winding),
    and each pose recomputed by a fresh solve of ``design.at_pose(k)`` (as ``simulate --pose k``)."""
    from dataclasses import replace

    from cr_design.optimize.motors import decode, motor_values, pose_design

    body, index = decode(problem, layout, genome, ev.w_index)
    windings = [body.windings_mm(row) for row in index]
    design = pose_design(problem, body.segments_mm, body.routes, windings, problem.targets)
    poses = []
    for k, (spec, w, row) in enumerate(zip(problem.targets, windings, index), start=1):
        p = _pose_result(problem, spec, design.at_pose(k), w[0], float(motor_values(problem)[row[0]]))
        poses.append(replace(p, windings_mm=tuple(w)))
    return design, tuple(poses)


def _pose_result(problem: Problem, spec: str, design: Design, winding_mm: float, w_value: float) -> PoseResult:
    from cr_design.metrics import target_error
    from cr_design.models import simulate
    from cr_design.targets import make_target

    shape = simulate(design, direction=problem.direction, **problem.model_options)
    err = target_error(shape, make_target(spec, problem.length_mm), problem.points)
    if err is None:
        return PoseResult(spec, winding_mm, w_value, math.inf, math.inf, False, shape.message, shape)
    return PoseResult(spec, winding_mm, w_value, err.z_mm2, err.E_percent, True, shape=shape)
