"""Fitting a model calibration to measured shapes: nonlinear least squares on the measured points.

Every measurement record of an experiment log (``hw measure``) holds the design at its winding,
the measured representative points (clamp frame, mm) at s_m = m L / (M + 1) and the direction in
which the tendon last slid. For parameters theta (mu, and on request the winding offset and
scale, E, the disc mass) the calibrated model (`apply_calibration`,
winding ``offset + scale * w``) is solved for every record on its direction's slip branch, and
the residuals are the model's points minus the measured ones (2 M per record, mm).
`scipy.optimize.least_squares` (trust-region reflective, bounds, a forward-difference
Jacobian with absolute steps) minimizes their sum of squares. The 95 % interval of each parameter comes from the
Jacobian at the optimum: cov = s^2 (J^T J)^-1 with s^2 = SSR / (n - p) (the misfit counts as
noise), widened to the cluster-robust covariance by record and by known build tolerances where
that is larger (`cr_design.calibration.uncertainty`); ``fit.ci95_covers`` says which.

Identifiability: without gravity the shape does not depend on E or the disc mass (NOTES.md), so
they can be fitted only with ``gravity=True``; a parameter whose Jacobian column is (numerically)
zero, or whose interval is wider than its allowed range, is refused with an InputError naming it.
The models do no I/O; this module neither.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from cr_design.calibration.file import PARAMETERS, ModelCalibration, apply_calibration
from cr_design.calibration.uncertainty import half_widths
from cr_design.design import DIRECTIONS, Design
from cr_design.errors import InputError
from cr_design.models.batch.shapes import sweep_or_model

#: Short names accepted by ``--fit`` -> file field names.
ALIASES = {short: name for name, (short, _) in PARAMETERS.items()} | {name: name for name in PARAMETERS}
#: How the records' history is modelled (`FitSettings`).
HISTORIES = ("sequence", "branch")
#: Residual of a point whose model solve failed, mm (large, finite: least_squares needs finite values).
FAILED_RESIDUAL_MM = 100.0


def parse_parameters(text: str) -> tuple[str, ...]:
    """``"mu,offset"`` -> file field names, in the order of `PARAMETERS`; InputError naming ``--fit``."""
    names = [t.strip() for t in text.split(",") if t.strip()]
    if not names:
        raise InputError("--fit: expected a comma-separated list of mu, offset, scale, E, mass")
    out = []
    for t in names:
        if t not in ALIASES:
            raise InputError(f"--fit: unknown parameter {t!r}; allowed: mu, offset, scale, E, mass")
        out.append(ALIASES[t])
    if len(set(out)) != len(out):
        raise InputError(f"--fit: a parameter is named twice in {text!r}")
    return tuple(p for p in PARAMETERS if p in out)


@dataclass(frozen=True, eq=False)
class Observation:
    """One measured shape: a design at its (commanded) winding and its measured points."""

    design: Design
    """The design as recorded, at the recorded winding."""
    s_mm: NDArray[np.float64]
    """Arc lengths of the measured points, shape (M,), mm."""
    points_mm: NDArray[np.float64]
    """Measured points in the clamp frame, shape (M, 2), mm."""
    direction: str = "wind"
    """The slip branch: ``"wind"`` or ``"release"``."""
    index: int = 0
    """1-based position of the record in its log."""


def observations_from_records(records: list[dict[str, Any]]) -> list[Observation]:
    """The measurement records of a log as observations (other record types are skipped).

    Raises:
        InputError: a measurement record without a valid design, points or arc lengths.
    """
    from cr_design.io import design_from_dict

    out = []
    for i, rec in enumerate(records, start=1):
        if not isinstance(rec, dict) or rec.get("type") != "measurement":
            continue
        where = f"log record {i}"
        try:
            design = design_from_dict(rec.get("design"))
        except (InputError, TypeError) as exc:
            raise InputError(f"{where}: design: {exc}") from None
        try:
            pts = np.asarray(rec.get("points_mm"), dtype=float).reshape(-1, 2)
            s = np.asarray(rec.get("s_mm"), dtype=float).ravel()
        except (TypeError, ValueError):
            raise InputError(f"{where}: points_mm and s_mm must be lists of numbers") from None
        if len(pts) == 0 or len(s) != len(pts) or not (np.isfinite(pts).all() and np.isfinite(s).all()):
            raise InputError(f"{where}: expected as many finite s_mm as points_mm, got {len(s)} and {len(pts)}")
        direction = rec.get("direction", "wind")
        if direction not in DIRECTIONS:
            raise InputError(f"{where}: direction must be one of {', '.join(DIRECTIONS)}, got {direction!r}")
        out.append(Observation(design, s, pts, direction, i))
    return out


@dataclass(frozen=True)
class FitSettings:
    """What is fitted and how the model is set up."""

    parameters: tuple[str, ...] = ("friction_coefficient",)
    """File field names of the fitted parameters (`PARAMETERS`)."""
    rigid_discs: bool | None = None
    """Model rigid discs (True/False) in the fit, or keep each record's design (None)."""
    gravity: bool = False
    """Whether the measured robot bent under its weight (-y); needed to fit E or the disc mass."""
    resolution_mm: float | None = None
    """Station spacing of the reduced model, mm (None: its default)."""
    start: dict[str, float] = field(default_factory=dict)
    """Start values (default: mu 0.1, offset 0, scale 1, E and mass of the first record)."""
    history: str = "sequence"
    """``"sequence"``: replay the records of each robot in log order from the straight rod (stick
    after a reversal is modelled); ``"branch"``: each record on its own direction's slip branch."""
    replay_step_mm: float = 2.0
    """Largest winding step of a replay, mm."""
    segment_tolerance_mm: float = 0.0
    """Known build tolerance of each d_n (+-, uniform), mm, added to the intervals (0: not covered;
    `cr_design.calibration.uncertainty`)."""
    radius_tolerance_mm: float = 0.0
    """Known build tolerance of R (+-, uniform), mm, added to the intervals (0: not covered)."""

    def __post_init__(self) -> None:
        if self.history not in HISTORIES:
            raise InputError(f"--history: expected one of {', '.join(HISTORIES)}, got {self.history!r}")
        if not self.parameters:
            raise InputError("--fit: no parameters to fit")
        for name in ("segment_tolerance_mm", "radius_tolerance_mm"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and 0 <= v < 5):
                raise InputError(f"{name}: expected a tolerance in [0, 5) mm, got {v!r}")
        for p in self.parameters:
            if p not in PARAMETERS:
                raise InputError(f"--fit: unknown parameter {p!r}")
        if not self.gravity:
            for p in ("youngs_modulus_MPa", "disc_mass_g"):
                if p in self.parameters:
                    raise InputError(f"--fit: {PARAMETERS[p][0]} is not identifiable without gravity (the shape does "
                                     "not depend on it); pass --gravity if the robot bent in a vertical plane")


@dataclass(frozen=True, eq=False)
class FitResult:
    """The fitted calibration and how well it fits."""

    calibration: ModelCalibration
    """The calibration (values, 95 % intervals, fit statistics)."""
    rms_before_mm: float
    """RMS point distance of the uncalibrated model (the records' designs as they are), mm."""
    rms_after_mm: float
    """RMS point distance of the calibrated model, mm."""
    residuals_mm: NDArray[np.float64]
    """Point distances of the calibrated model per record and point, shape (records, M) ragged -> flat (n,), mm."""
    evaluations: int
    """Model evaluations (each solves every record once)."""
    std: dict[str, float]
    """Standard error of each fitted parameter."""


def _bounds(name: str, first: Design) -> tuple[float, float]:
    return {"friction_coefficient": (0.0, 1.0), "winding_offset_mm": (-20.0, 20.0), "winding_scale": (0.5, 1.5),
            "youngs_modulus_MPa": (first.rod.youngs_modulus_MPa / 5.0, first.rod.youngs_modulus_MPa * 5.0),
            "disc_mass_g": (0.0, 10.0)}[name]


def _step(name: str, first: Design) -> float:
    """Finite-difference step of each parameter, in its unit."""
    return {"friction_coefficient": 1e-3, "winding_offset_mm": 1e-2, "winding_scale": 1e-3,
            "youngs_modulus_MPa": 1e-3 * first.rod.youngs_modulus_MPa, "disc_mass_g": 1e-3}[name]


def _start(name: str, first: Design, settings: FitSettings) -> float:
    if name in settings.start:
        return float(settings.start[name])
    return {"friction_coefficient": 0.1, "winding_offset_mm": 0.0, "winding_scale": 1.0,
            "youngs_modulus_MPa": first.rod.youngs_modulus_MPa, "disc_mass_g": first.discs.mass_g}[name]


def _design_key(design: Design) -> str:
    """What makes two records the same robot: the design without its winding, poses and friction."""
    import json

    from cr_design.io import design_to_dict

    d = design_to_dict(replace(design.with_windings((0.0,) * design.n_motors), poses=()))
    d.pop("tendon", None)
    return json.dumps(d, sort_keys=True)


def replay_path(windings_mm: list[float], step_mm: float) -> tuple[NDArray[np.float64], list[int]]:
    """The winding path of a history: from the straight rod (0) through each winding in order, in
    steps of at most ``step_mm``; returns (path, index of each winding in it)."""
    path, idx, prev = [0.0], [], 0.0
    for w in windings_mm:
        n = int(math.ceil(abs(w - prev) / step_mm))
        path.extend(np.linspace(prev, w, n + 1)[1:].tolist())
        idx.append(len(path) - 1)
        prev = w
    return np.asarray(path), idx


class CalibrationResiduals:
    """The fit's residuals: the calibrated model's points minus the measured ones, for every observation.

    ``history="sequence"``: the records of one robot are replayed in log order as one sweep from
    the straight rod (wind up, release down, stick after a reversal), so a measurement right after
    a reversal is modelled in its stick state. ``"branch"``: each record alone on the slip branch
    of its recorded direction.
    """

    def __init__(self, observations: list[Observation], settings: FitSettings) -> None:
        from cr_design.models import get_model

        kw: dict[str, Any] = {"gravity": settings.gravity}
        if settings.resolution_mm is not None:
            kw["resolution_mm"] = settings.resolution_mm
        self.model = get_model("reduced", **kw)
        self.obs = observations
        self.settings = settings
        groups: dict[str, list[int]] = {}
        for k, ob in enumerate(observations):
            groups.setdefault(_design_key(ob.design), []).append(k)
        self.groups = list(groups.values())
        self.last: list[Any] = [None] * len(observations)
        self.evaluations = 0
        self.failed = 0
        self.perturb: tuple[set[int], Callable[[Design], Design]] | None = None  # (records, a build change)

    def design(self, ob: Observation, cal: ModelCalibration | None) -> Design:
        """The design the calibrated model solves for one observation."""
        d = ob.design
        if self.settings.rigid_discs is not None:
            d = replace(d, discs=replace(d.discs, rigid=self.settings.rigid_discs))
        if cal is None:
            return d
        # several motors: every motor's winding through the same offset and scale
        return apply_calibration(d, cal).with_windings(tuple(cal.effective_winding_mm(w) for w in d.windings_mm))

    def points(self, cal: ModelCalibration | None) -> NDArray[np.float64]:
        """Model minus measured points, flat (2 sum M,), mm (FAILED_RESIDUAL_MM where a solve failed)."""
        self.evaluations += 1
        shapes: list[Any] = [None] * len(self.obs)
        for group in self.groups:
            designs = [self.design(self.obs[k], cal) for k in group]
            if self.perturb is not None and group[0] in self.perturb[0]:
                designs = [self.perturb[1](d) for d in designs]
            try:
                for d in designs:
                    d.check_windings(d.windings_mm)
            except InputError:
                continue
            # a replay is one winding's path: several motors solve each record on its branch
            if self.settings.history == "sequence" and designs[0].n_motors == 1:
                path, idx = replay_path([d.winding_mm for d in designs], self.settings.replay_step_mm)
                swept = sweep_or_model(self.model, designs[0].with_winding(0.0), path, "wind")  # batched where it applies
                for k, i in zip(group, idx):
                    shapes[k] = swept[i]
            else:
                for k, d in zip(group, designs):
                    shapes[k] = self._solve(d, self.obs[k].direction, self.last[k])
        out = []
        for k, ob in enumerate(self.obs):
            shape = shapes[k]
            if shape is None or not shape.converged:
                out.append(np.full(2 * len(ob.s_mm), FAILED_RESIDUAL_MM))
                self.failed += 1
                continue
            self.last[k] = shape
            out.append((shape.point_at(ob.s_mm) - ob.points_mm).ravel())
        return np.concatenate(out)

    def _solve(self, design: Design, direction: str, initial):
        return self.model.solve(design, initial, direction=direction)


def _calibration(names: tuple[str, ...], x: NDArray[np.float64], settings: FitSettings) -> ModelCalibration:
    return ModelCalibration(**{n: float(v) for n, v in zip(names, x)}, rigid_discs=settings.rigid_discs,
                            fitted=names)


def _rms(residuals: NDArray[np.float64]) -> float:
    d = np.hypot(residuals[0::2], residuals[1::2])
    return float(np.sqrt(np.mean(d**2)))


def fit_calibration(observations: list[Observation], settings: FitSettings = FitSettings(),
                    on_evaluation: Callable[[int, float], None] | None = None) -> FitResult:
    """Fit the calibration's parameters to the observations by least squares on their points.

    Args:
        observations: the measured shapes (`observations_from_records`).
        settings: which parameters, rigid discs, gravity.
        on_evaluation: called after each model evaluation with (count, RMS mm), for progress.

    Raises:
        InputError: no observations, fewer observations than parameters (or one winding for
            offset and scale together), or a parameter the data cannot identify.
    """
    from scipy.optimize import least_squares

    names = settings.parameters
    if not observations:
        raise InputError("log: no measurement records (hw measure writes them); nothing to fit")
    if len(observations) < len(names):
        raise InputError(f"log: {len(observations)} measurement record(s) for {len(names)} parameters "
                         f"({', '.join(PARAMETERS[n][0] for n in names)}); need at least {len(names)}")
    windings = {tuple(round(w, 6) for w in ob.design.windings_mm) for ob in observations}
    if {"winding_offset_mm", "winding_scale"} <= set(names) and len(windings) < 2:
        raise InputError("log: offset and scale need measurements at two or more windings; all are at "
                         f"w = {', '.join(f'{w:g}' for w in next(iter(windings)))} mm")
    first = observations[0].design
    ev = CalibrationResiduals(observations, settings)
    r0 = ev.points(None)
    if ev.failed:
        raise InputError(f"log: the uncalibrated model did not converge for {ev.failed} record(s); cannot fit")
    lo, hi = np.array([_bounds(n, first) for n in names]).T
    x0 = np.clip([_start(n, first, settings) for n in names], lo, hi)

    cache: dict[bytes, NDArray[np.float64]] = {}

    def fun(x: NDArray[np.float64]) -> NDArray[np.float64]:
        key = np.asarray(x, dtype=float).tobytes()
        if key not in cache:
            cache.clear()
            cache[key] = ev.points(_calibration(names, x, settings))
            if on_evaluation is not None:
                on_evaluation(ev.evaluations, _rms(cache[key]))
        return cache[key]

    steps = np.array([_step(n, first) for n in names])

    def jac(x: NDArray[np.float64]) -> NDArray[np.float64]:
        """Forward differences with absolute steps (away from an upper bound)."""
        r = fun(x)
        cols = []
        for k in range(len(x)):
            h = steps[k] if x[k] + steps[k] <= hi[k] else -steps[k]
            xk = np.array(x, dtype=float)
            xk[k] += h
            rk = ev.points(_calibration(names, xk, settings))
            cols.append((rk - r) / h)
        return np.column_stack(cols)

    sol = least_squares(fun, x0, jac=jac, bounds=(lo, hi), x_scale="jac", method="trf",
                        xtol=1e-8, ftol=1e-10, max_nfev=40)
    ev.failed = 0
    r = fun(sol.x)
    if ev.failed:
        raise InputError(f"calibrate: the calibrated model does not converge for {ev.failed} record(s) at the fit's "
                         "optimum; cannot fit")
    n, p = r.size, len(names)
    if n <= p:
        raise InputError(f"log: {n // 2} measured points for {p} parameters; need more points")
    half, std, covers = half_widths(ev, _calibration(names, sol.x, settings), np.asarray(sol.jac), r, names,
                                    {n: PARAMETERS[n][0] for n in names}, settings)
    for k, name in enumerate(names):
        width = _bounds(name, first)[1] - _bounds(name, first)[0]
        if not math.isfinite(half[k]) or half[k] > 0.5 * width:
            raise InputError(f"calibrate: cannot identify {PARAMETERS[name][0]} from these measurements (its 95 % "
                             f"interval is +-{half[k]:.3g}, the allowed range {width:g} wide); measure at more "
                             "windings or in both directions")
    ci = {name: (float(sol.x[k] - half[k]), float(sol.x[k] + half[k])) for k, name in enumerate(names)}
    stats = {"records": len(observations), "points": n // 2, "rms_before_mm": _rms(r0), "rms_after_mm": _rms(r),
             "evaluations": ev.evaluations, "gravity": settings.gravity,
             "directions": sorted({ob.direction for ob in observations}), "history": settings.history,
             "windings_mm": [float(w[0]) if len(w) == 1 else [float(v) for v in w] for w in sorted(windings)], "solver": "scipy.optimize.least_squares (trf)",
             "status": sol.message, "ci95_covers": covers}
    cal = replace(_calibration(names, sol.x, settings), ci95=ci, fit=stats)
    return FitResult(cal, _rms(r0), _rms(r), np.hypot(r[0::2], r[1::2]), ev.evaluations,
                     {name: float(std[k]) for k, name in enumerate(names)})

