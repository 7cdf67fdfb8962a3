"""Scoring a measured shape: E against the target and against the simulation at the same winding.

M, the number of representative points, is the number of points measured; point m sits at
s_m = m L / (M + 1) (Eq. 5), on the target and on the simulated shape alike. E is always
[`cr_design.metrics.shape_error`][cr_design.metrics.shape_error].

A [`Measurement`][cr_design.measure.score.Measurement] carries everything the report and its plot need (the measured, target and
simulated points and curves), so that ``hw report`` reads only the log and never re-runs a model.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from cr_design.design import Design
from cr_design.errors import InputError
from cr_design.metrics import representative_arclengths, shape_error

if TYPE_CHECKING:  # pragma: no cover - only for the type hints
    from cr_design.shape import Shape
    from cr_design.targets import Target

#: Stations of the target and simulated curves stored in a record (for the report's plot).
CURVE_POINTS = 61


@dataclass(frozen=True, eq=False)
class Measurement:
    """One measured shape of one design at one winding, scored.

    Attributes:
        design: the design, at the measured winding.
        points_mm: measured representative points in the clamp frame, shape (M, 2), mm.
        s_mm: their arc lengths s_m = m L / (M + 1), shape (M,), mm.
        source: ``"points"`` (a CSV) or ``"photo"`` (detected markers).
        target_spec: the target spec scored against, or ``None``.
        target_points_mm: the target at s_m, shape (M, 2), or ``None``.
        E_target_percent: E against the target (Eq. 6), or ``None`` without a target.
        simulation_points_mm: the simulated shape at s_m, shape (M, 2), or ``None``.
        E_simulation_percent: E against the simulation, or ``None`` when it did not converge.
        simulation: model name, converged flag, message and solve time of the simulation.
        curves: ``{"target": (K, 2), "simulation": (K, 2)}`` polylines for plotting, mm.
        extra: further JSON-serializable fields for the record (frame, image size, ...).
    """

    design: Design
    points_mm: NDArray[np.float64]
    s_mm: NDArray[np.float64]
    source: str
    target_spec: str | None
    target_points_mm: NDArray[np.float64] | None
    E_target_percent: float | None
    simulation_points_mm: NDArray[np.float64] | None
    E_simulation_percent: float | None
    simulation: dict[str, Any] = field(default_factory=dict)
    curves: dict[str, NDArray[np.float64]] = field(default_factory=dict)
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def winding_mm(self) -> float:
        """The measured winding, mm."""
        return self.design.winding_mm

    @property
    def points(self) -> int:
        """M."""
        return len(self.points_mm)

    def to_record(self, design_file: str | None = None, pose: int | None = None) -> dict[str, Any]:
        """The experiment-log record (``type`` ``"measurement"``)."""
        from cr_design.io import design_to_dict

        return {
            "type": "measurement",
            "design": design_to_dict(self.design),
            "design_file": design_file,
            "design_name": Path(design_file).stem if design_file else None,
            "pose": pose,
            "winding_mm": self.winding_mm,
            "length_mm": self.design.length_mm,
            "points": self.points,
            "points_mm": self.points_mm,
            "s_mm": self.s_mm,
            "target": self.target_spec,
            "target_points_mm": self.target_points_mm,
            "E_target_percent": self.E_target_percent,
            "simulation_points_mm": self.simulation_points_mm,
            "E_simulation_percent": self.E_simulation_percent,
            "simulation": dict(self.simulation),
            "curves": {k: v for k, v in self.curves.items()},
            "source": self.source,
            **self.extra,
        }


def score(design: Design, points_mm: NDArray[np.float64], target: Target | None = None,
          shape: Shape | None = None, source: str = "points",
          extra: dict[str, Any] | None = None) -> Measurement:
    """Score measured points against a target and a simulated shape.

    Args:
        design: the design at the measured winding (``design.winding_mm``).
        points_mm: the M measured representative points, base to tip, shape (M, 2), mm.
        target: a [`Target`][cr_design.targets.Target] of length L, or ``None``.
        shape: the simulated [`Shape`][cr_design.shape.Shape] at the same winding, or ``None``.
        source: ``"points"`` or ``"photo"``.
        extra: further fields for the record.
    """
    pts = np.asarray(points_mm, dtype=float).reshape(-1, 2)
    L = design.length_mm
    s = representative_arclengths(L, len(pts))
    grid = np.linspace(0.0, L, CURVE_POINTS)
    curves: dict[str, NDArray[np.float64]] = {}
    t_pts = e_t = None
    if target is not None:
        if not math.isclose(target.length_mm, L, rel_tol=1e-9):
            raise InputError(f"target: its length {target.length_mm:g} mm differs from the rod length {L:g} mm")
        t_pts = target.points(s)
        e_t = shape_error(pts, t_pts, L).E_percent
        curves["target"] = target.points(grid)
    sim: dict[str, Any] = {}
    s_pts = e_s = None
    if shape is not None:
        sim = {"model": shape.model, "converged": bool(shape.converged), "message": shape.message,
               "solve_ms": float(shape.solve_ms), "tension_N": float(shape.tension_N)}
        if not math.isclose(shape.winding_mm, design.winding_mm, abs_tol=1e-9):
            raise InputError(f"simulation: its winding {shape.winding_mm:g} mm differs from the measured {design.winding_mm:g} mm")
        if shape.converged:
            s_pts = shape.point_at(s)
            e_s = shape_error(pts, s_pts, L).E_percent
            curves["simulation"] = shape.point_at(grid)
    return Measurement(design, pts, s, source, target.spec if target is not None else None, t_pts, e_t,
                       s_pts, e_s, sim, curves, dict(extra or {}))


# ---------------------------------------------------------------------------------------------
def published_target(design: Design, design_file: str | None = None) -> str | None:
    """The target spec data/published.json gives for one of the nine published designs, or ``None``.

    A design matches by file name (``table2_circle.json``) or by equal segments and crossings.
    """
    from cr_design.io import data_path
    from cr_design.reading import read_json

    try:
        table = read_json(data_path("published.json"), "published designs")["designs"]
    except (InputError, KeyError, TypeError):
        return None
    stem = Path(design_file).stem if design_file else None
    for row in table:
        if stem is not None and row.get("design") == stem:
            return row.get("target")
    for row in table:
        segs = row.get("segments_mm", [])
        same = len(segs) == design.n_segments and np.allclose(segs, design.segments_mm)
        if same and tuple(row.get("crossings", [])) == design.crossings:
            return row.get("target")
    return None


def target_spec_for(design: Design, design_file: str | None = None, pose: int | None = None,
                    target: str | None = None) -> tuple[str | None, int | None]:
    """Which target a measurement is scored against, and which pose it is.

    Order: an explicit ``target`` spec; pose ``pose`` of the design (1-based); the design's pose
    whose winding equals ``design.winding_mm``; the published table; none.

    Returns:
        (spec or None, pose number or None).
    """
    if pose is not None:
        if not design.poses:
            raise InputError("--pose: this design has no poses")
        if not 1 <= pose <= len(design.poses):
            raise InputError(f"--pose: must be in 1..{len(design.poses)}, got {pose}")
    if target is not None:
        return target, pose
    if pose is not None:
        return design.poses[pose - 1].target, pose
    for k, p in enumerate(design.poses, start=1):
        if math.isclose(p.winding_mm, design.winding_mm, abs_tol=1e-9):
            return p.target, k
    return published_target(design, design_file), None
