"""The result every model returns: an immutable equilibrium shape of the robot.

Both the reduced CasADi model and the Exudyn model return a [`Shape`][cr_design.shape.Shape]; plotting, the error
measure, verification and the optimizer read only this object.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from cr_design.design import Design


class ReadOnlyDict(dict):
    """A dict that cannot be changed after construction (a frozen result's ``info``); pickles as a dict."""

    def _read_only(self, *args: Any, **kwargs: Any) -> None:
        raise TypeError("read-only: a result's info cannot be changed; build a new result with dataclasses.replace")

    __setitem__ = __delitem__ = __ior__ = _read_only  # type: ignore[assignment]
    clear = pop = popitem = setdefault = update = _read_only  # type: ignore[assignment]

    def __reduce__(self) -> tuple:
        return ReadOnlyDict, (dict(self),)

    def __copy__(self) -> ReadOnlyDict:
        return self

    def __deepcopy__(self, memo: dict) -> ReadOnlyDict:
        import copy

        return ReadOnlyDict(copy.deepcopy(dict(self), memo))


def read_only(info: Mapping | None) -> ReadOnlyDict:
    """``info`` as a [`ReadOnlyDict`][cr_design.shape.ReadOnlyDict] (a copy; None gives an empty one)."""
    return info if isinstance(info, ReadOnlyDict) else ReadOnlyDict(info or {})


@dataclass(frozen=True, eq=False)
class WarmStart:
    """What a later solve of the same model can start from: the chain's station angles and strains.

    Filled by the reduced model (``theta_rad`` of its K stations; ``axial_strain`` of its K - 1
    intervals, empty for an inextensible rod); other models leave [`Shape.warm_start`][cr_design.shape.Shape.warm_start] None.
    """

    theta_rad: NDArray[np.float64]
    """Tangent angle at each station, shape (K,), rad."""
    axial_strain: NDArray[np.float64]
    """Axial strain of each interval, shape (K - 1,) or (0,)."""

    def __post_init__(self) -> None:
        for name in ("theta_rad", "axial_strain"):
            arr = np.array(getattr(self, name), dtype=float).ravel()
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)


@dataclass(frozen=True, eq=False)
class Shape:
    """An equilibrium of one design at one winding.

    Arrays are read-only numpy arrays. K stations along the rod, N + 1 discs, P tendon vertices.
    """

    model: str
    """Which model produced it: ``"reduced"`` or ``"exudyn"``."""
    design: Design
    """The design (its ``winding_mm`` is the winding of this shape)."""
    converged: bool
    """Whether the solver reached a valid equilibrium."""
    message: str
    """Solver status or the reason for failure (``"ok"`` when converged)."""
    s_mm: NDArray[np.float64]
    """Arc length of the stations along the undeformed rod, shape (K,), mm."""
    x_mm: NDArray[np.float64]
    """Centreline x at the stations, shape (K,), mm."""
    y_mm: NDArray[np.float64]
    """Centreline y at the stations, shape (K,), mm."""
    disc_xy_mm: NDArray[np.float64]
    """Disc centres, shape (N + 1, 2), mm."""
    disc_angle_rad: NDArray[np.float64]
    """Tangent angle of the rod at each disc (the disc's normal), shape (N + 1,), rad."""
    tendon_xy_mm: NDArray[np.float64]
    """Vertices of the main tendon's path, base guide to tip anchor, shape (P, 2), mm."""
    tension_N: float
    """Tension of the main (+y) tendon, N (0 when slack)."""
    antagonist_tension_N: float = 0.0
    """Tension of the antagonistic (-y) tendon, N."""
    antagonist_xy_mm: NDArray[np.float64] | None = None
    """Vertices of the antagonistic tendon's path, shape (P, 2), mm, if modelled."""
    iterations: int = 0
    """Solver iterations."""
    solve_ms: float = 0.0
    """Wall time of the solve, ms."""
    info: Mapping[str, Any] = field(default_factory=dict)
    """Model-specific diagnostics (JSON-serializable values), read-only after construction."""
    segment_tensions_N: NDArray[np.float64] | None = None
    """Tension of each straight piece of the main tendon between guide points, base to tip,
    shape (design.n_tendon_pieces,), N; ``None`` for a frictionless model (every piece carries
    ``tension_N``). With friction the first piece (base guide hole to disc 1) carries ``tension_N``."""

    warm_start: WarmStart | None = None
    """The model's own start for a later solve from this shape (``solve(design, initial=shape)``)."""
    tendon_tensions_N: NDArray[np.float64] | None = None
    """Several tendons (``design.tendons``): the tension of each route's first piece (at its motor),
    shape (T,), N (0 when slack); ``None`` for one tendon (see `tensions_N`)."""
    tendon_vertices_mm: tuple[NDArray[np.float64], ...] | None = None
    """Several tendons: each route's vertices, base guide to its end disc, shapes (P_t, 2), mm."""
    tendon_piece_tensions_N: tuple[NDArray[np.float64], ...] | None = None
    """Several tendons: each route's piece tensions, base to its end, shapes (P_t - 1,), N."""

    def __post_init__(self) -> None:
        object.__setattr__(self, "info", read_only(self.info))
        for name in ("tendon_vertices_mm", "tendon_piece_tensions_N"):
            value = getattr(self, name)
            if value is not None:
                arrs = tuple(np.array(a, dtype=float) for a in value)
                for a in arrs:
                    a.setflags(write=False)
                object.__setattr__(self, name, arrs)
        for name in ("s_mm", "x_mm", "y_mm", "disc_xy_mm", "disc_angle_rad", "tendon_xy_mm", "antagonist_xy_mm",
                     "segment_tensions_N", "tendon_tensions_N"):
            value = getattr(self, name)
            if value is None:
                continue
            arr = np.array(value, dtype=float)
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)

    @property
    def winding_mm(self) -> float:
        """Winding of this shape, mm."""
        return self.design.winding_mm

    @property
    def length_mm(self) -> float:
        """Undeformed rod length L, mm."""
        return self.design.length_mm

    @property
    def xy_mm(self) -> NDArray[np.float64]:
        """Centreline at the stations, shape (K, 2), mm."""
        return np.column_stack([self.x_mm, self.y_mm])

    def point_at(self, s_mm: NDArray[np.float64] | float) -> NDArray[np.float64]:
        """Centreline point(s) at arc length(s) s of the undeformed rod, shape (..., 2), mm.

        Linear interpolation between stations.
        """
        s = np.asarray(s_mm, dtype=float)
        return np.stack([np.interp(s, self.s_mm, self.x_mm), np.interp(s, self.s_mm, self.y_mm)], axis=-1)

    @property
    def piece_tensions_N(self) -> NDArray[np.float64]:
        """Tension of each straight tendon piece, base to tip, shape (design.n_tendon_pieces,), N."""
        if self.segment_tensions_N is not None:
            return self.segment_tensions_N
        return np.full(self.design.n_tendon_pieces, float(self.tension_N))

    @property
    def tensions_N(self) -> NDArray[np.float64]:
        """The tension of each route of ``design.routes``, shape (T,), N (one tendon: ``(tension_N,)``)."""
        if self.tendon_tensions_N is not None:
            return self.tendon_tensions_N
        return np.array([float(self.tension_N)])

    @property
    def tip_mm(self) -> NDArray[np.float64]:
        """Tip position, shape (2,), mm."""
        return np.array([self.x_mm[-1], self.y_mm[-1]])


@dataclass(frozen=True)
class ModelCapabilities:
    """What a model can solve, declared by the model."""

    friction: bool
    """Capstan friction (``tendon.friction_coefficient`` > 0) on the slip branch of ``direction``."""
    hysteresis: bool
    """A ``sweep`` in which the tendon sticks after a reversal (else each step slips in its direction)."""
    gravity: bool
    """The weight of rod and discs (its configuration's ``gravity``)."""
    rigid_discs: bool
    """Rigid discs of finite thickness (``discs.rigid``)."""
    sweep: bool
    """A ``sweep(design, windings_mm, *, direction)`` by continuation."""
