"""Scenarios: robots as built, drawn from an [`Uncertainty`][cr_design.robustness.uncertainty.Uncertainty].

A scenario is a point u of the unit cube [0, 1)^D, one coordinate per uncertain parameter
(`parameters`: those with an interval of non-zero width). The points come from
``scipy.stats.qmc`` (scrambled Sobol or Latin hypercube, seeded), so the same seed gives the same
robots, and the same `Scenarios` applied to several designs of the same number of segments gives
each of them the same deviations: common random numbers, so that the designs of one run are
compared on the same robots. `as_built` maps a point to a design with
``dataclasses.replace``.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from cr_design.design import Design
from cr_design.errors import InputError
from cr_design.robustness.uncertainty import Uncertainty

#: Sampling methods of `draw`: scrambled Sobol (``sobol``) or Latin hypercube (``lhs``).
METHODS = ("sobol", "lhs")


@dataclass(frozen=True)
class Parameter:
    """One uncertain quantity of a design: uniform on [low, high] (in its own unit)."""

    name: str
    """``mu``, ``d_1`` .. ``d_N``, ``R``, ``E``, ``t``, ``mass``, ``offset``, ``scale``."""
    kind: str
    """The ``--tolerance`` key it belongs to (``d`` for every d_n; ``mu`` for the friction)."""
    low: float
    """Smallest value (mm, MPa, g, or none for mu and scale)."""
    high: float
    """Largest value."""
    nominal: float
    """The design's value."""
    unit: str
    """Its unit."""

    def value(self, u: NDArray[np.float64] | float) -> NDArray[np.float64] | float:
        """The value at unit coordinate(s) u in [0, 1)."""
        return self.low + (self.high - self.low) * np.asarray(u, dtype=float)


def parameters(design: Design, uncertainty: Uncertainty) -> tuple[Parameter, ...]:
    """The uncertain parameters of ``design`` (width > 0), in a fixed order: mu, d_n, R, E, t, mass, offset, scale.

    Raises:
        InputError: a robot the uncertainty allows cannot be built (`Uncertainty.check`).
    """
    uncertainty.check(design)
    tol, out = uncertainty.tolerances, []
    f = uncertainty.friction
    if f is not None and f.high > f.low:
        out.append(Parameter("mu", "mu", f.low, f.high, f.centre, ""))
    for n, d in enumerate(design.segments_mm, start=1):
        out.append(Parameter(f"d_{n}", "d", d - tol.segment_mm, d + tol.segment_mm, d, "mm"))
    r, e = design.discs.radius_mm, design.rod.youngs_modulus_MPa
    t, m = design.discs.thickness_mm, design.discs.mass_g
    out += [Parameter("R", "R", r - tol.radius_mm, r + tol.radius_mm, r, "mm"),
            Parameter("E", "E", e * (1 - tol.modulus_fraction), e * (1 + tol.modulus_fraction), e, "MPa"),
            Parameter("t", "t", t - tol.thickness_mm, t + tol.thickness_mm, t, "mm"),
            Parameter("mass", "mass", m * (1 - tol.mass_fraction), m * (1 + tol.mass_fraction), m, "g"),
            Parameter("offset", "offset", -tol.winding_offset_mm, tol.winding_offset_mm, 0.0, "mm"),
            Parameter("scale", "scale", 1 - tol.winding_scale_fraction, 1 + tol.winding_scale_fraction, 1.0, "")]
    return tuple(p for p in out if p.high > p.low)


def nominal(design: Design, uncertainty: Uncertainty) -> Design:
    """The nominal robot: ``design`` with the friction range's nominal mu (unchanged without a range)."""
    if uncertainty.friction is None:
        return design
    return replace(design, tendon=replace(design.tendon, friction_coefficient=uncertainty.friction.centre))


@dataclass(frozen=True, eq=False)
class Scenarios:
    """N scenarios: points of the unit cube, one column per parameter."""

    names: tuple[str, ...]
    """The parameters' names, one per column."""
    unit: NDArray[np.float64]
    """The points, shape (N, D), in [0, 1)."""
    method: str
    """How they were drawn (`METHODS`, or ``"nominal"`` when nothing is uncertain)."""
    seed: int
    """The seed."""

    def __post_init__(self) -> None:
        arr = np.array(self.unit, dtype=float)
        arr = arr.reshape(arr.shape[0] if arr.ndim else 0, len(self.names))
        arr.setflags(write=False)
        object.__setattr__(self, "unit", arr)

    def __len__(self) -> int:
        return int(self.unit.shape[0])


def unit_points(n: int, dims: int, seed: int, method: str = "sobol") -> NDArray[np.float64]:
    """``n`` points of [0, 1)^dims from ``scipy.stats.qmc``, shape (n, dims) (dims 0: shape (n, 0)).

    Scrambled Sobol is balanced for n a power of 2; another n is allowed (scipy's warning about
    the balance is silenced: the points are still a valid randomized QMC sample).
    """
    from scipy.stats import qmc

    if method not in METHODS:
        raise InputError(f"sampling: expected one of {', '.join(METHODS)}, got {method!r}")
    if dims == 0:
        return np.zeros((n, 0))
    if method == "lhs":
        return qmc.LatinHypercube(d=dims, seed=seed).random(n)
    sampler = qmc.Sobol(d=dims, scramble=True, seed=seed)
    if n & (n - 1) == 0:
        return sampler.random_base2(int(math.log2(n)))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        return sampler.random(n)


def draw(design: Design, uncertainty: Uncertainty, n: int, seed: int = 0, method: str = "sobol") -> Scenarios:
    """``n`` scenarios of ``design``'s uncertain parameters (``n >= 2``), seeded."""
    if isinstance(n, bool) or not isinstance(n, int) or n < 2:
        raise InputError(f"samples: must be an integer >= 2, got {n!r}")
    params = parameters(design, uncertainty)
    names = tuple(p.name for p in params)
    if not params:
        return Scenarios(names, np.zeros((n, 0)), "nominal", seed)
    return Scenarios(names, unit_points(n, len(params), seed, method), method, seed)


def as_built(design: Design, params: tuple[Parameter, ...], u: NDArray[np.float64]) -> Design:
    """The robot built from ``design`` at the unit point ``u`` (shape (D,), one value per parameter).

    The winding is the robot's: offset + scale * w for the design's commanded w.
    """
    v = {p.name: float(p.value(x)) for p, x in zip(params, u)}
    segs = tuple(v.get(f"d_{n}", d) for n, d in enumerate(design.segments_mm, start=1))
    discs = replace(design.discs, radius_mm=v.get("R", design.discs.radius_mm),
                    thickness_mm=v.get("t", design.discs.thickness_mm), mass_g=v.get("mass", design.discs.mass_g))
    rod = replace(design.rod, youngs_modulus_MPa=v.get("E", design.rod.youngs_modulus_MPa))
    tendon = replace(design.tendon, friction_coefficient=v.get("mu", design.tendon.friction_coefficient))
    w = v.get("offset", 0.0) + v.get("scale", 1.0) * design.winding_mm
    return replace(design, segments_mm=segs, discs=discs, rod=rod, tendon=tendon, winding_mm=w, poses=())


def winding_map(params: tuple[Parameter, ...], u: NDArray[np.float64]) -> tuple[float, float]:
    """(offset mm, scale) of the robot at the unit point ``u``: its winding is offset + scale * w."""
    v = {p.name: float(p.value(x)) for p, x in zip(params, u)}
    return v.get("offset", 0.0), v.get("scale", 1.0)


def robots(design: Design, uncertainty: Uncertainty, scenarios: Scenarios) -> list[Design]:
    """The as-built robots of ``design``, one per scenario (common random numbers: any design
    with the same parameters gets the same deviations from the same scenarios)."""
    params = parameters(design, uncertainty)
    if tuple(p.name for p in params) != scenarios.names:
        raise InputError(f"scenarios: drawn for the parameters {scenarios.names}, this design has "
                         f"{tuple(p.name for p in params)}")
    return [as_built(design, params, u) for u in scenarios.unit]
