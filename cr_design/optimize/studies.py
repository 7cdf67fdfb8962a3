"""The paper's three studies as named presets (NOTES.md, "The paper's three studies").

| study | L mm | N | M | d_n grid mm | w grid mm | crossings |
|---|---|---|---|---|---|---|
| plain | 180 | 6 | 6 | 5..90/5 | 1..125/1 | none |
| penetration-1 | 180 | 6 | 9 | 5..50/5 | 1..75/1 | one, j free |
| penetration-2 | 150 | 5 | 6 | 5..50/5 | 1..75/1 | j = 2 and 4 |

The w grid is the paper's w (``winding_scale="paper"``: winding_mm = w l0 / L), so that the
published windings (75 for inchworm b = 0.3) lie on the grid.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Any

from cr_design.errors import InputError
from cr_design.optimize.grid import Grid
from cr_design.optimize.problem import BaseProblem, DesignProblem, MultiTargetProblem


@dataclass(frozen=True)
class Study:
    """One row of the paper's table of studies: the problem settings it fixes."""

    length_mm: float
    """Rod length L, mm."""
    n_segments: int
    """N."""
    points: int
    """M, representative points."""
    d_grid: Grid
    """Grid of the segment lengths, mm."""
    w_grid: Grid
    """Grid of the paper's w, mm."""
    crossings: tuple[int, ...] | str
    """Fixed crossing segments, or ``"free"`` (the optimizer places ``free_crossings``)."""
    free_crossings: int | None = None
    """How many free crossings (only with ``crossings="free"``)."""

    def settings(self) -> dict[str, object]:
        """The problem fields this study sets (``free_crossings`` only where it has one)."""
        out = {f.name: getattr(self, f.name) for f in fields(self)}
        if out["free_crossings"] is None:
            del out["free_crossings"]
        return out


STUDIES: dict[str, Study] = {
    "plain": Study(length_mm=180.0, n_segments=6, points=6, d_grid=Grid(5, 90, 5, "d_grid"),
                   w_grid=Grid(1, 125, 1, "w_grid"), crossings=()),
    "penetration-1": Study(length_mm=180.0, n_segments=6, points=9, d_grid=Grid(5, 50, 5, "d_grid"),
                           w_grid=Grid(1, 75, 1, "w_grid"), crossings="free", free_crossings=1),
    "penetration-2": Study(length_mm=150.0, n_segments=5, points=6, d_grid=Grid(5, 50, 5, "d_grid"),
                           w_grid=Grid(1, 75, 1, "w_grid"), crossings=(2, 4)),
}
"""The paper's three studies by name."""

_COMMON = {f.name for f in fields(BaseProblem)}
_MULTI = {"monotone": "monotone_windings", "objective": "combine"}


def study_problem(study_name: str, target_spec: str | list[str] | tuple[str, ...],
                  **overrides: object) -> DesignProblem | MultiTargetProblem:
    """The problem of a named study for one target (DesignProblem) or several (MultiTargetProblem).

    Args:
        study_name: ``plain``, ``penetration-1`` or ``penetration-2``.
        target_spec: a target spec, or a list of specs (several: one body, one winding each).
        **overrides: any problem field (``n_segments``, ``points``, ``length_mm``, ``d_grid``,
            ``w_grid``, ``crossings``, ``free_crossings``, ``radius_mm``, ``rod``,
            ``winding_scale``) and, for several targets, ``monotone`` and ``objective``.
            ``None`` values are ignored (the study's value stays).
    Raises:
        InputError: an unknown study, target or field, or a value the problem rejects.
    """
    if study_name not in STUDIES:
        raise InputError(f"--study: unknown study {study_name!r}; expected one of {', '.join(STUDIES)}")
    specs = [target_spec] if isinstance(target_spec, str) else list(target_spec)
    if not specs:
        raise InputError("--target: at least one target is needed")
    kwargs = dict(STUDIES[study_name].settings(), study=study_name)
    multi = {}
    for key, value in overrides.items():
        if value is None:
            continue
        if key in _MULTI:
            multi[_MULTI[key]] = value
        elif key in _COMMON and key != "study":
            kwargs[key] = value
        else:
            raise InputError(f"study_problem: unknown setting {key!r}; expected one of "
                             f"{', '.join(sorted((_COMMON - {'study'}) | set(_MULTI)))}")
    if kwargs.get("crossings") in ((), "none") and "free_crossings" in kwargs:
        kwargs.pop("free_crossings")
    if len(specs) == 1 and not multi.get("monotone_windings"):
        if multi.get("combine", "sum") not in ("sum", "max"):
            raise InputError(f"objective: expected one of sum, max, got {multi['combine']!r}")
        return DesignProblem(target=specs[0], **kwargs)
    return MultiTargetProblem(target_specs=tuple(specs), **multi, **kwargs)
