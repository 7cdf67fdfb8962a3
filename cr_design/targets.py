"""The target-curve library (NOTES.md, "Targets") and user targets from points or curvature.

Every [`Target`][cr_design.targets.Target] is expressed in the clamp frame (starts at the origin, tangent +x, first
bends toward +y), has arc length L (the rod length) and gives its point at any arc length.
Internally a target is a dense polyline parameterised by arc length (20 001 samples for the
library's families, so interpolation errors are below 1e-6 L).

Specs, as on the command line: ``circle``, ``clothoid:turn_deg=120``, ``inchworm:b=0.606``,
``hf:c1=0.1,c2=0.3,waves=0.5``, ``csv:path/to/points.csv[,scale=yes|no][,align=yes|no]``,
``curvature:path/to/kappa.csv``.
"""

from __future__ import annotations

import csv
import math
import re
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from cr_design.errors import InputError

_DENSE = 20001  # samples of a library target, uniform in arc length
_FINE = 200001  # samples of a parametric curve before resampling by arc length


@dataclass(frozen=True, eq=False)
class Target:
    """A target curve in the clamp frame with arc length ``length_mm``.

    Attributes:
        spec: the spec it was made from (``"inchworm:b=0.606"``).
        length_mm: arc length L, mm.
        s_mm, x_mm, y_mm: the dense polyline, shape (K,), uniform in arc length, mm.
    """

    spec: str
    length_mm: float
    s_mm: NDArray[np.float64]
    x_mm: NDArray[np.float64]
    y_mm: NDArray[np.float64]

    def points(self, s_mm: NDArray[np.float64] | float) -> NDArray[np.float64]:
        """Point(s) at arc length(s) s in [0, L], shape (..., 2), mm."""
        s = np.asarray(s_mm, dtype=float)
        return np.stack([np.interp(s, self.s_mm, self.x_mm), np.interp(s, self.s_mm, self.y_mm)], axis=-1)

    def samples(self, k: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The K + 1 points at s = i L / K, i = 0..K: (s, xy) with shapes (K+1,), (K+1, 2)."""
        s = np.linspace(0.0, self.length_mm, k + 1)
        return s, self.points(s)

    def representative_points(self, m: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The M target points at s_m = m L / (M + 1) (Eq. 5): (s, xy) of shapes (M,), (M, 2)."""
        from cr_design.metrics import representative_arclengths

        s = representative_arclengths(self.length_mm, m)
        return s, self.points(s)

    def tangent_angle(self, s_mm: NDArray[np.float64] | float) -> NDArray[np.float64]:
        """Tangent angle psi(s), rad (continuous, psi(0) = 0)."""
        psi = _tangent_angles(self.x_mm, self.y_mm)
        return np.interp(np.asarray(s_mm, dtype=float), 0.5 * (self.s_mm[1:] + self.s_mm[:-1]), psi)

    def inflection_arclengths(self, min_turn_rad: float = 1e-3) -> NDArray[np.float64]:
        """Arc lengths where the curvature changes sign (interior points only), mm."""
        s_mid = 0.5 * (self.s_mm[1:] + self.s_mm[:-1])
        psi = _tangent_angles(self.x_mm, self.y_mm)
        # curvature on a coarse grid, so that sampling noise does not create false inflections
        grid = np.linspace(0.0, self.length_mm, 401)
        kappa = np.gradient(np.interp(grid, s_mid, psi), grid)
        scale = max(float(np.max(np.abs(kappa))), 1e-12)
        sign = np.where(np.abs(kappa) < 1e-3 * scale, 0.0, np.sign(kappa))
        out, last, last_i = [], 0.0, 0
        for i, sg in enumerate(sign):
            if sg == 0.0:
                continue
            if last != 0.0 and sg != last:
                out.append(0.5 * (grid[last_i] + grid[i]))
            last, last_i = sg, i
        return np.array([v for v in out if 0.0 < v < self.length_mm])


def _tangent_angles(x: NDArray[np.float64], y: NDArray[np.float64]) -> NDArray[np.float64]:
    return np.unwrap(np.arctan2(np.diff(y), np.diff(x)))


# ---------------------------------------------------------------------------------------------
# Unit-length shapes of the library (u = s / L in [0, 1]); each returns (x, y) at u = _U.
_U = np.linspace(0.0, 1.0, _DENSE)


def _from_psi(psi: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Integrate tangent angles psi(u) sampled on _U into a unit-length curve (trapezoid rule)."""
    du = np.diff(_U)
    c, s = np.cos(psi), np.sin(psi)
    x = np.concatenate([[0.0], np.cumsum(0.5 * (c[1:] + c[:-1]) * du)])
    y = np.concatenate([[0.0], np.cumsum(0.5 * (s[1:] + s[:-1]) * du)])
    return x, y


def _from_parametric(x: NDArray[np.float64], y: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Resample a finely sampled curve uniformly in arc length, scaled to unit length."""
    seg = np.hypot(np.diff(x), np.diff(y))
    s = np.concatenate([[0.0], np.cumsum(seg)])
    total = s[-1]
    return np.interp(_U * total, s, x) / total, np.interp(_U * total, s, y) / total


def _circle(turn_deg: float) -> tuple[NDArray, NDArray]:
    return _from_psi(math.radians(turn_deg) * _U)


def _clothoid(turn_deg: float) -> tuple[NDArray, NDArray]:
    return _from_psi(math.radians(turn_deg) * _U**2)


def _two_half_circles(turn_deg: float) -> tuple[NDArray, NDArray]:
    t = math.radians(turn_deg)
    return _from_psi(np.where(_U <= 0.5, 2.0 * t * _U, 2.0 * t * (1.0 - _U)))


def _inchworm_amplitude(b: float) -> float:
    """B of Eq. 9, rad."""
    return 2.22 - 0.281 * b - 4.533 * b**2 + 6.385 * b**3 - 3.494 * b**4


def _inchworm(b: float) -> tuple[NDArray, NDArray]:
    return _from_psi(_inchworm_amplitude(b) * np.sin(2.0 * math.pi * _U))


def _lemniscate() -> tuple[NDArray, NDArray]:
    # one lobe of r^2 = a^2 cos 2(theta - pi/4) = a^2 sin 2 theta, theta in [0, pi/2];
    # theta = pi/4 (1 - cos pi tau) clusters samples at the ends where dr/dtheta is unbounded.
    tau = np.linspace(0.0, 1.0, _FINE)
    theta = 0.25 * math.pi * (1.0 - np.cos(math.pi * tau))
    r = np.sqrt(np.clip(np.sin(2.0 * theta), 0.0, None))
    return _from_parametric(r * np.cos(theta), r * np.sin(theta))


def _sine(ratio: float) -> tuple[NDArray, NDArray]:
    # y = -a sin(2 pi x / lambda), one period, lambda = 1, a = ratio; turned to leave along +x
    x = np.linspace(0.0, 1.0, _FINE)
    y = -ratio * np.sin(2.0 * math.pi * x)
    phi = math.atan2(-2.0 * math.pi * ratio, 1.0)  # initial tangent angle of the graph
    c, s = math.cos(-phi), math.sin(-phi)
    return _from_parametric(c * x - s * y, s * x + c * y)


def _hf(c1: float, c2: float, waves: float) -> tuple[NDArray, NDArray]:
    # y = (c1 xi + c2 xi^2) sin(2 pi waves xi), xi = x / lambda in [0, 1]; y'(0) = 0 and y'' > 0 near 0,
    # so the curve leaves along +x and bends toward +y first (waves = 0.5 reverses curvature once)
    xi = np.linspace(0.0, 1.0, _FINE)
    y = (c1 * xi + c2 * xi**2) * np.sin(2.0 * math.pi * waves * xi)
    return _from_parametric(xi, y)


@dataclass(frozen=True)
class Family:
    """A target family of the library."""

    name: str
    description: str
    params: dict[str, float]
    bounds: dict[str, tuple[float, float]]
    build: Callable[..., tuple[NDArray, NDArray]]


FAMILIES: dict[str, Family] = {
    f.name: f
    for f in (
        Family("circle", "circular arc, psi = turn * s / L (a half circle by default)",
               {"turn_deg": 180.0}, {"turn_deg": (1.0, 359.0)}, _circle),
        Family("clothoid", "curvature linear in s, psi = turn * (s / L)^2",
               {"turn_deg": 120.0}, {"turn_deg": (1.0, 359.0)}, _clothoid),
        Family("lemniscate", "one lobe of r^2 = a^2 cos 2(theta - pi/4) (turns 270 deg)", {}, {}, lambda: _lemniscate()),
        Family("two-half-circles", "two arcs of opposite curvature, each turning turn_deg",
               {"turn_deg": 180.0}, {"turn_deg": (1.0, 270.0)}, _two_half_circles),
        Family("sine", "one period of y = -a sin(2 pi x / lambda), ratio = a / lambda",
               {"ratio": 0.2}, {"ratio": (0.01, 1.0)}, _sine),
        Family("hf", "fish-body wave y = (c1 xi + c2 xi^2) sin(2 pi waves xi) (Eq. 7; waves = 0.5 reverses once)",
               {"c1": 0.1, "c2": 0.3, "waves": 0.5},
               {"c1": (0.0, 2.0), "c2": (0.0, 2.0), "waves": (0.05, 2.0)}, _hf),
        Family("inchworm", "inchworm pose psi = B(b) sin(2 pi s / L) (Eqs. 8-9)",
               {"b": 0.606}, {"b": (0.3, 0.912)}, _inchworm),
    )
}

USER_KINDS = {
    "csv": "x,y points in mm from a CSV file: csv:PATH[,scale=yes|no][,align=yes|no]",
    "curvature": "curvature kappa(s) from a CSV of s_mm,kappa_per_mm: curvature:PATH",
}


def _parse_number(family: str, key: str, text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise InputError(f"target {family}: parameter {key} must be a number, got {text!r}") from None
    if not math.isfinite(value):
        raise InputError(f"target {family}: parameter {key} must be finite, got {text!r}")
    return value


def _check_length(length_mm: float) -> float:
    if isinstance(length_mm, bool) or not isinstance(length_mm, (int, float)) or not math.isfinite(length_mm) or length_mm <= 0:
        raise InputError(f"--length: must be a finite length > 0 mm, got {length_mm!r}")
    return float(length_mm)


def _align(x: NDArray, y: NDArray) -> tuple[NDArray, NDArray]:
    """Move a curve into the clamp frame: start at the origin, tangent +x, first bend toward +y."""
    x, y = x - x[0], y - y[0]
    total = float(np.hypot(np.diff(x), np.diff(y)).sum())
    s = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(x), np.diff(y)))])
    # start tangent from the chord over the first 1 % of the length
    k = max(1, int(np.searchsorted(s, 0.01 * total)))
    ang = math.atan2(y[k] - y[0], x[k] - x[0])
    c, sn = math.cos(-ang), math.sin(-ang)
    x, y = c * x - sn * y, sn * x + c * y
    psi = _tangent_angles(x, y)
    turned = np.nonzero(np.abs(psi - psi[0]) > 1e-3)[0]
    if turned.size and psi[turned[0]] - psi[0] < 0:
        y = -y
    return x, y


def _resample(x: NDArray, y: NDArray, length_mm: float, scale: bool) -> tuple[NDArray, NDArray, NDArray]:
    seg = np.hypot(np.diff(x), np.diff(y))
    s = np.concatenate([[0.0], np.cumsum(seg)])
    total = float(s[-1])
    if scale:
        f = length_mm / total
        x, y, s = x * f, y * f, s * f
    elif total < length_mm * (1.0 - 1e-3):
        raise InputError(
            f"target csv: the curve is {total:.2f} mm long, shorter than the rod length {length_mm:g} mm; use scale=yes"
        )
    s_new = np.linspace(0.0, length_mm, _DENSE)
    return s_new, np.interp(s_new, s, x), np.interp(s_new, s, y)


def _read_columns(path: Path, what: str) -> NDArray[np.float64]:
    """Read the first two numeric columns of a CSV (a header row and # comments are skipped)."""
    from cr_design.reading import read_text

    text = read_text(path, f"target {what}")
    rows = []
    for i, row in enumerate(csv.reader(line for line in text.splitlines() if not line.lstrip().startswith("#"))):
        if not row or all(not c.strip() for c in row):
            continue
        try:
            rows.append((float(row[0]), float(row[1])))
        except (ValueError, IndexError):
            if rows or i > 0:
                raise InputError(f"target {what}: {path}: row {i + 1} is not two numbers: {','.join(row)!r}") from None
    arr = np.array(rows, dtype=float).reshape(-1, 2)
    if not np.all(np.isfinite(arr)):
        raise InputError(f"target {what}: {path}: values must be finite")
    return arr


def _user_options(rest: str, allowed: dict[str, bool], kind: str) -> tuple[str, dict[str, bool]]:
    opts = dict(allowed)
    while True:
        m = re.search(r",\s*([A-Za-z_]+)\s*=\s*([^,]*)$", rest)
        if not m:
            break
        key, val = m.group(1), m.group(2).strip().lower()
        if key not in allowed:
            raise InputError(f"target {kind}: unknown option {key!r}; allowed: {', '.join(allowed)}")
        if val not in ("yes", "no", "true", "false", "1", "0"):
            raise InputError(f"target {kind}: option {key} must be yes or no, got {val!r}")
        opts[key] = val in ("yes", "true", "1")
        rest = rest[: m.start()]
    if not rest:
        raise InputError(f"target {kind}: expected a file path after '{kind}:'")
    return rest, opts


def points_target(
    xy_mm: NDArray[np.float64], length_mm: float, scale: bool = True, align: bool = True, spec: str = "points"
) -> Target:
    """A target through user points (x, y in mm), resampled by arc length.

    Args:
        xy_mm: points along the curve, shape (P, 2), P >= 2 distinct.
        length_mm: rod length L.
        scale: scale the curve so that its arc length is L (else it is cut at L).
        align: move it into the clamp frame (else the points must already be in it).
    """
    length_mm = _check_length(length_mm)
    pts = np.asarray(xy_mm, dtype=float).reshape(-1, 2)
    keep = np.concatenate([[True], np.hypot(*np.diff(pts, axis=0).T) > 1e-12]) if len(pts) else np.array([], bool)
    pts = pts[keep]
    if len(pts) < 2:
        raise InputError(f"target {spec}: needs at least two distinct points, got {len(pts)}")
    x, y = pts[:, 0], pts[:, 1]
    if align:
        x, y = _align(x, y)
    s, x, y = _resample(x, y, length_mm, scale)
    return Target(spec, length_mm, s, x, y)


def curvature_target(
    kappa: Callable[[NDArray[np.float64]], NDArray[np.float64]], length_mm: float, spec: str = "curvature"
) -> Target:
    """A target from its curvature kappa(s) in 1/mm on s in [0, L] (mm); psi(0) = 0.

    The curve first bends toward the sign of the first non-zero curvature; it is mirrored, if
    needed, so that it bends toward +y first.
    """
    length_mm = _check_length(length_mm)
    s = _U * length_mm
    k = np.asarray(kappa(s), dtype=float) * np.ones_like(s)
    if not np.all(np.isfinite(k)):
        raise InputError(f"target {spec}: curvature must be finite on [0, L]")
    psi = np.concatenate([[0.0], np.cumsum(0.5 * (k[1:] + k[:-1]) * np.diff(s))])
    nz = np.nonzero(np.abs(psi) > 1e-9)[0]
    if nz.size and psi[nz[0]] < 0:
        psi = -psi
    x, y = _from_psi(psi)
    return Target(spec, length_mm, s, x * length_mm, y * length_mm)


def parse_spec(spec: str) -> tuple[str, dict[str, float]]:
    """Split a library spec into (family, parameters with defaults filled in)."""
    if not isinstance(spec, str) or not spec.strip():
        raise InputError("target: expected a spec such as 'circle' or 'inchworm:b=0.606'")
    name, _, rest = spec.strip().partition(":")
    name = name.strip().lower()
    if name not in FAMILIES:
        known = ", ".join([*FAMILIES, *USER_KINDS])
        raise InputError(f"target: unknown family {name!r}; known: {known}")
    fam = FAMILIES[name]
    params = dict(fam.params)
    for item in filter(None, (p.strip() for p in rest.split(","))):
        key, eq, val = item.partition("=")
        key = key.strip()
        if not eq:
            raise InputError(f"target {name}: expected key=value, got {item!r}")
        if key not in fam.params:
            allowed = ", ".join(fam.params) or "none"
            raise InputError(f"target {name}: unknown parameter {key!r}; allowed: {allowed}")
        value = _parse_number(name, key, val)
        lo, hi = fam.bounds[key]
        if not lo <= value <= hi:
            raise InputError(f"target {name}: parameter {key} must be in [{lo:g}, {hi:g}], got {value:g}")
        params[key] = value
    return name, params


def make_target(spec: str, length_mm: float) -> Target:
    """The target named by ``spec`` with arc length ``length_mm``.

    Raises:
        InputError: unknown family or parameter, a value out of range, an unreadable file.
    """
    length_mm = _check_length(length_mm)
    head = spec.partition(":")[0].strip().lower() if isinstance(spec, str) else ""
    if head == "csv":
        path, opts = _user_options(spec.partition(":")[2].strip(), {"scale": True, "align": True}, "csv")
        pts = _read_columns(Path(path), "csv")
        return points_target(pts, length_mm, scale=opts["scale"], align=opts["align"], spec=spec)
    if head == "curvature":
        path, _ = _user_options(spec.partition(":")[2].strip(), {}, "curvature")
        table = _read_columns(Path(path), "curvature")
        if len(table) < 2 or np.any(np.diff(table[:, 0]) <= 0):
            raise InputError("target curvature: needs at least two rows with increasing s_mm")
        s0, s1 = table[0, 0], table[-1, 0]
        f = (s1 - s0) / length_mm  # the curve is scaled to length L, curvature by 1/f
        return curvature_target(lambda s: np.interp(s * f + s0, table[:, 0], table[:, 1]) * f, length_mm, spec)
    name, params = parse_spec(spec)
    x, y = FAMILIES[name].build(**params)
    return Target(spec, length_mm, _U * length_mm, x * length_mm, y * length_mm)


def inchworm_amplitude_rad(b: float) -> float:
    """B(b) of Eq. 9 (valid for 0.3 <= b <= 0.912), rad."""
    return _inchworm_amplitude(b)
