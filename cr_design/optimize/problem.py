"""What is optimized: the grids, the crossings and the target(s) of a design problem.

A [`DesignProblem`][cr_design.optimize.problem.DesignProblem] has one target; a [`MultiTargetProblem`][cr_design.optimize.problem.MultiTargetProblem] has several targets that
one body (one set of segment lengths and crossings) must reach at one winding each. Both are
frozen and validated on construction; a bad value raises
[`InputError`][cr_design.errors.InputError] naming the field and what is allowed.

Gene layout (integers; see [`cr_design.optimize.ga`][cr_design.optimize.ga]):
``[k_1..k_N, j_1..j_c, w_1..w_T]`` where ``d_n = d_min + k_n * d_step`` (with
``sum k_n = problem.d_index_sum`` so that ``sum d_n = L`` exactly), ``j`` are the free crossing
segments (1-based, ``c = problem.n_free_crossings``) and ``w_t`` are indices into the w grid
(only in the ``w-gene`` variant; the ``w-sweep`` variant chooses the windings itself).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from numbers import Integral

import numpy as np
from numpy.typing import NDArray

from cr_design.design import MAX_SEGMENTS, MIN_SEGMENT_MM, Design, Discs, Pose, Rod, Tendon, check_direction
from cr_design.errors import InputError
from cr_design.models.reduced.config import ReducedConfig
from cr_design.models.reduced.grid import MAX_STATIONS
from cr_design.optimize.grid import Grid
from cr_design.optimize.motors import check_motors
from cr_design.validate import integer, number, positive

#: Most representative points M.
MAX_POINTS = 1000
#: Most values of a d or w grid (the paper's largest has 125).
MAX_GRID_VALUES = 2000
#: The reduced model's default station spacing, mm ([`cr_design.models.ReducedConfig`][cr_design.models.ReducedConfig]).
DEFAULT_RESOLUTION_MM = ReducedConfig.resolution_mm

__all__ = ["OBJECTIVES", "WINDING_SCALES", "BaseProblem", "DesignProblem", "MultiTargetProblem", "Problem",
           "design_with_poses", "problem_from_dict"]


WINDING_SCALES = ("paper", "tendon")
OBJECTIVES = ("sum", "max")


@dataclass(frozen=True, kw_only=True)
class BaseProblem:
    """Fields shared by the single- and the multi-target problem."""

    n_segments: int = 6
    """N, the number of segments (N + 1 discs)."""
    points: int = 6
    """M, the number of representative points (Eq. 5)."""
    length_mm: float = 180.0
    """Rod length L = sum d_n, mm."""
    d_grid: Grid = field(default_factory=lambda: Grid(5.0, 90.0, 5.0, name="d_grid"))
    """Grid of the segment lengths d_n, mm."""
    w_grid: Grid = field(default_factory=lambda: Grid(1.0, 125.0, 1.0, name="w_grid"))
    """Grid of the winding, mm (in the units given by ``winding_scale``)."""
    crossings: tuple[int, ...] | str = ()
    """``()`` or ``"none"``: no crossing; ``"free"``: ``free_crossings`` crossing segments chosen
    by the optimizer; ``"upto"``: up to ``free_crossings`` of them (the optimizer also chooses how
    many, none included); a tuple of 1-based indices: fixed crossing segments."""
    free_crossings: int = 1
    """How many crossing segments the optimizer places when ``crossings`` is ``"free"`` (exactly)
    or ``"upto"`` (at most)."""
    radius_mm: float = 10.0
    """Lateral offset R of the guide holes, mm."""
    rod: Rod = field(default_factory=Rod)
    """The rod."""
    disc_template: Discs = field(default_factory=Discs)
    """The discs' thickness, mass and rigidity (their guide-hole offset is ``radius_mm``)."""
    tendon: Tendon = field(default_factory=Tendon)
    """The tendon (its friction coefficient)."""
    gravity: bool = False
    """Whether the weight of the rod and the discs acts (-y) in every solve of the optimization."""
    winding_scale: str = "paper"
    """How a w-grid value maps to the design's ``winding_mm``: ``"paper"``: the paper's w, which
    scales every natural length by (1 - w/L), so winding_mm = w * l0 / L (NOTES.md; the same as
    ``"tendon"`` without crossings); ``"tendon"``: winding_mm = w."""
    study: str | None = None
    """Name of the study preset it came from, if any (reports only)."""
    friction_coefficient: float = 0.0
    """Capstan friction mu of the tendon (NOTES.md): the designs carry it and the fitness solves
    the friction equilibrium (``direction``'s slip branch)."""
    direction: str = "wind"
    """With friction, the slip branch the fitness solves: ``"wind"`` or ``"release"``."""
    motors: int = 1
    """K, the motors, one tendon each (`cr_design.optimize.motors`); 1: today's single tendon."""

    def __post_init__(self) -> None:
        n = integer("n_segments (N)", self.n_segments, 1)
        if n > MAX_SEGMENTS:
            raise InputError(f"n_segments (N): at most {MAX_SEGMENTS}, got {n}")
        object.__setattr__(self, "n_segments", n)
        m = integer("points (M)", self.points, 1)
        if m > MAX_POINTS:
            raise InputError(f"points (M): at most {MAX_POINTS}, got {m}")
        object.__setattr__(self, "points", m)
        length = positive("length_mm", self.length_mm)
        object.__setattr__(self, "length_mm", length)
        for name in ("d_grid", "w_grid"):
            g = getattr(self, name)
            if not isinstance(g, Grid):
                raise InputError(f"{name}: expected a Grid(minimum, maximum, step)")
            if name == "d_grid" and g.minimum < MIN_SEGMENT_MM:
                raise InputError(f"d_grid: minimum must be >= {MIN_SEGMENT_MM:g} mm (the shortest segment), got {g.minimum:g}")
            if g.size > MAX_GRID_VALUES:
                raise InputError(f"{name}: at most {MAX_GRID_VALUES} values, got {g.size} ({g})")
            if g.name != name:
                object.__setattr__(self, name, Grid(g.minimum, g.maximum, g.step, name=name))
        object.__setattr__(self, "radius_mm", number("radius_mm", self.radius_mm))
        if not isinstance(self.rod, Rod):
            raise InputError("rod: expected a Rod")
        if not isinstance(self.disc_template, Discs) or not isinstance(self.tendon, Tendon):
            raise InputError("disc_template, tendon: expected a Discs and a Tendon")
        object.__setattr__(self, "disc_template", replace(self.disc_template, radius_mm=self.radius_mm))
        if not isinstance(self.gravity, bool):
            raise InputError(f"gravity: expected true or false, got {self.gravity!r}")
        Discs(radius_mm=self.radius_mm)  # validates R > 0
        if self.radius_mm <= self.rod.diameter_mm / 2:
            raise InputError(f"radius_mm: must be > rod radius {self.rod.diameter_mm / 2:g}, got {self.radius_mm:g}")
        if self.winding_scale not in WINDING_SCALES:
            raise InputError(f"winding_scale: expected one of {', '.join(WINDING_SCALES)}, got {self.winding_scale!r}")
        if self.w_grid.maximum >= length:
            raise InputError(f"w_grid: maximum must be < L = {length:g} mm (the tendon cannot be wound in "
                             f"further than its length), got {self.w_grid.maximum:g}")
        self._check_crossings(n)
        object.__setattr__(self, "friction_coefficient", Tendon(self.friction_coefficient).friction_coefficient)
        check_direction(self.direction, "direction")
        check_motors(self)
        s = self.d_index_sum_exact
        if s is None:
            g = self.d_grid
            raise InputError(
                f"d_grid: {n} segments on the grid {g} cannot sum to L = {length:g} mm "
                f"(possible L: {n * g.minimum:g}..{n * g.maximum:g} in steps of {g.step:g})"
            )
        stations = math.ceil(self.length_mm / DEFAULT_RESOLUTION_MM) + 2 * n + 1
        if stations > MAX_STATIONS:
            raise InputError(f"length_mm: a rod of {self.length_mm:g} mm with {n} segments needs up to {stations} stations of the"
                             f" reduced model; at most {MAX_STATIONS} (L <= {(MAX_STATIONS - 1 - 2 * n) * DEFAULT_RESOLUTION_MM:g} mm)")

    def _check_crossings(self, n: int) -> None:
        c = self.crossings
        if isinstance(c, str):
            if c not in ("none", "free", "upto"):
                raise InputError(f"crossings: expected 'none', 'free', 'upto' or a list of indices in 1..{n}, "
                                 f"got {c!r}")
            if c == "none":
                object.__setattr__(self, "crossings", ())
            else:
                k = integer("free_crossings", self.free_crossings, 1)
                if k > n:
                    raise InputError(f"free_crossings: must be <= N = {n}, got {k}")
            return
        try:
            idx = tuple(c)
        except TypeError:
            raise InputError(f"crossings: expected 'none', 'free' or a list of indices in 1..{n}, got {c!r}") from None
        for j in idx:
            if isinstance(j, bool) or not isinstance(j, Integral):
                raise InputError(f"crossings: expected integers in 1..{n}, got {j!r}")
            if not 1 <= int(j) <= n:
                raise InputError(f"crossings: index {j} outside 1..{n}")
        if len(set(idx)) != len(idx):
            raise InputError(f"crossings: duplicate index in {list(idx)}")
        object.__setattr__(self, "crossings", tuple(sorted(int(j) for j in idx)))

    # -- derived -------------------------------------------------------------------------------
    @property
    def targets(self) -> tuple[str, ...]:
        """The target specs (one per pose)."""
        raise NotImplementedError

    @property
    def objective(self) -> str:
        """How the poses' z are combined: ``"sum"`` or ``"max"``."""
        return "sum"

    @property
    def monotone(self) -> bool:
        """Whether the windings must increase from pose to pose."""
        return False

    @property
    def d_index_sum_exact(self) -> int | None:
        """sum k_n that makes sum d_n = L, or None if no grid point gives L."""
        g, n = self.d_grid, self.n_segments
        s = (self.length_mm - n * g.minimum) / g.step
        if abs(s - round(s)) > 1e-6 or not 0 <= round(s) <= n * (g.size - 1):
            return None
        return int(round(s))

    @property
    def d_index_sum(self) -> int:
        """sum k_n (validated on construction)."""
        return int(self.d_index_sum_exact)

    @property
    def n_free_crossings(self) -> int:
        """c, the number of crossing genes (0 unless ``crossings`` is ``"free"`` or ``"upto"``)."""
        return self.free_crossings if self.crossings in ("free", "upto") else 0

    @property
    def optional_crossings(self) -> bool:
        """True when a crossing gene may be 0 (no crossing): ``crossings == "upto"``."""
        return self.crossings == "upto"

    @property
    def discs(self) -> Discs:
        """The discs (``disc_template``, whose guide holes are set to R = ``radius_mm``)."""
        return self.disc_template

    @property
    def model_options(self) -> dict:
        """The reduced model's options every solve of this problem uses (``ReducedConfig`` fields)."""
        return {"gravity": True} if self.gravity else {}

    def segments_mm(self, k: NDArray[np.int64] | list[int]) -> tuple[float, ...]:
        """Segment lengths from the d genes ``k`` (shape (N,)), mm."""
        g = self.d_grid
        return tuple(g.minimum + g.step * int(v) for v in k)

    def crossings_of(self, j_genes: NDArray[np.int64] | list[int]) -> tuple[int, ...]:
        """The design's crossing indices from the j genes (fixed crossings when there are none);
        a gene 0 (``"upto"`` only) is an unused crossing."""
        if self.crossings in ("free", "upto"):
            return tuple(sorted(int(j) for j in j_genes if int(j) != 0))
        return tuple(self.crossings)

    def base_design(self, k: NDArray[np.int64] | list[int], j_genes: NDArray[np.int64] | list[int] = ()) -> Design:
        """The design for d and j genes at winding 0."""
        return Design(
            segments_mm=self.segments_mm(k),
            crossings=self.crossings_of(j_genes),
            winding_mm=0.0,
            rod=self.rod,
            discs=self.discs,
            tendon=Tendon(self.friction_coefficient) if self.friction_coefficient > 0.0 else self.tendon,
        )

    def winding_mm(self, design: Design, w_value: float) -> float:
        """The design's winding_mm for a w-grid value (see ``winding_scale``)."""
        if self.winding_scale == "tendon":
            return float(w_value)
        return float(w_value) * design.tendon_length_mm / self.length_mm

    def windings_mm(self, design: Design, w_values: NDArray[np.float64]) -> NDArray[np.float64]:
        """[`winding_mm`][cr_design.optimize.problem.BaseProblem.winding_mm] of many w-grid values at once (the same numbers, l0 computed once)."""
        w = np.array(w_values, dtype=np.float64)
        return w if self.winding_scale == "tendon" else w * design.tendon_length_mm / self.length_mm

    def to_dict(self) -> dict:
        """JSON form of the problem (checkpoints and reports)."""
        from cr_design.io import design_to_dict

        probe = design_to_dict(Design((1.0,), rod=self.rod, discs=self.discs, tendon=self.tendon))
        rod = probe["rod"]
        out = {
            "kind": "multi" if isinstance(self, MultiTargetProblem) else "single",
            "targets": list(self.targets),
            "study": self.study,
            "n_segments": self.n_segments,
            "points": self.points,
            "length_mm": self.length_mm,
            "d_grid": self.d_grid.to_dict(),
            "w_grid": self.w_grid.to_dict(),
            "crossings": self.crossings if isinstance(self.crossings, str) else list(self.crossings),
            "free_crossings": self.free_crossings,
            "radius_mm": self.radius_mm,
            "rod": rod,
            "discs": probe["discs"],
            "tendon": probe.get("tendon", {}),
            "gravity": self.gravity,
            "winding_scale": self.winding_scale,
        }
        if self.friction_coefficient > 0.0 or self.direction != "wind":
            out["friction_coefficient"] = self.friction_coefficient
            out["direction"] = self.direction
        if isinstance(self, MultiTargetProblem):
            out["objective"] = self.objective
            out["monotone"] = self.monotone
        if self.motors > 1:
            out["motors"] = self.motors
        return out


def _check_spec(spec: object, length_mm: float, where: str) -> str:
    from cr_design.targets import make_target

    if not isinstance(spec, str) or not spec:
        raise InputError(f"{where}: expected a non-empty target spec, got {spec!r}")
    make_target(spec, length_mm)  # raises InputError for an unknown family or a bad parameter
    return spec


@dataclass(frozen=True, kw_only=True)
class DesignProblem(BaseProblem):
    """Find d_n (and j, w) so that the rod's shape matches one target (Eq. 5)."""

    target: str
    """Target spec (``circle``, ``inchworm:b=0.606``, ``csv:PATH``...)."""

    def __post_init__(self) -> None:
        super().__post_init__()
        _check_spec(self.target, self.length_mm, "target")

    @property
    def targets(self) -> tuple[str, ...]:
        return (self.target,)


@dataclass(frozen=True, kw_only=True)
class MultiTargetProblem(BaseProblem):
    """One body (d_n, j) and one winding per target; minimize the sum (or max) of the z's."""

    target_specs: tuple[str, ...]
    """Target specs, one per pose, in gait order."""
    monotone_windings: bool = False
    """Require w_1 <= w_2 <= ... (a monotone gait: the motor winds in one direction)."""
    combine: str = "sum"
    """``"sum"`` or ``"max"`` of the poses' z."""

    def __post_init__(self) -> None:
        super().__post_init__()
        specs = self.target_specs
        if isinstance(specs, str) or not hasattr(specs, "__iter__"):
            raise InputError("targets: expected a list of target specs")
        specs = tuple(_check_spec(s, self.length_mm, "target") for s in specs)
        if len(specs) < 1:
            raise InputError("targets: expected at least one target")
        object.__setattr__(self, "target_specs", specs)
        if not isinstance(self.monotone_windings, bool):
            raise InputError("monotone: expected true or false")
        if self.combine not in OBJECTIVES:
            raise InputError(f"objective: expected one of {', '.join(OBJECTIVES)}, got {self.combine!r}")

    @property
    def targets(self) -> tuple[str, ...]:
        return self.target_specs

    @property
    def objective(self) -> str:
        return self.combine

    @property
    def monotone(self) -> bool:
        return self.monotone_windings


Problem = DesignProblem | MultiTargetProblem


def problem_from_dict(obj: dict) -> Problem:
    """Inverse of ``problem.to_dict()`` (resuming a checkpoint)."""
    from cr_design.io import design_from_dict

    try:
        probe = design_from_dict({"segments_mm": [1], "rod": obj["rod"], "discs": obj.get("discs"),
                                  "tendon": obj.get("tendon")})
        rod = probe.rod
        common = dict(
            n_segments=obj["n_segments"],
            points=obj["points"],
            length_mm=obj["length_mm"],
            d_grid=Grid.from_dict(obj["d_grid"], "d_grid"),
            w_grid=Grid.from_dict(obj["w_grid"], "w_grid"),
            crossings=obj["crossings"] if isinstance(obj["crossings"], str) else tuple(obj["crossings"]),
            free_crossings=obj["free_crossings"],
            radius_mm=obj["radius_mm"],
            rod=rod,
            disc_template=probe.discs,
            tendon=probe.tendon,
            gravity=bool(obj.get("gravity", False)),
            winding_scale=obj["winding_scale"],
            study=obj.get("study"),
            friction_coefficient=obj.get("friction_coefficient", 0.0),
            direction=obj.get("direction", "wind"),
            motors=obj.get("motors", 1),
        )
        if obj["kind"] == "multi":
            return MultiTargetProblem(
                target_specs=tuple(obj["targets"]),
                monotone_windings=obj["monotone"],
                combine=obj["objective"],
                **common,
            )
        return DesignProblem(target=obj["targets"][0], **common)
    except (KeyError, TypeError, IndexError) as exc:
        raise InputError(f"problem: malformed problem record ({exc})") from None


def design_with_poses(problem: Problem, base: Design, windings_mm: list[float]) -> Design:
    """The final design: ``base`` at the first pose's winding, with poses for multi-target."""
    poses = ()
    if isinstance(problem, MultiTargetProblem):
        poses = tuple(Pose(t, w) for t, w in zip(problem.targets, windings_mm))
    return replace(base, winding_mm=float(windings_mm[0]), poses=poses)
