"""Infer the paper's unstated setup from its nine published designs (no I/O).

The unknowns: one guide offset R shared by every design and each target family's free
parameters (circle, clothoid and two-half-circles ``turn_deg``, sine ``ratio``, h_f ``c1``,
``c2``, ``waves``; the lemniscate and the inchworm have none). The data: the paper's nine designs
at the paper's windings (the paper's convention, w L / l0, so a crossing design's winding in
tendon length follows l0(R)). The fit minimizes sum_i E_i^2 over the nine designs with
``scipy.optimize.least_squares``; its residuals are the representative-point deviations scaled
by 100 / (sqrt(M_i) L_i), whose squares sum to exactly that objective (Eq. 6). Uncertainties are
one sigma from the Jacobian (forward differences at the optimum), ``s^2 (J^T J)^-1`` with ``s^2``
the residual variance (a parameter at its bound gets the one-sided slope); a profile of
the objective over R (every family refitted at each R) shows how well R is pinned.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numpy.typing import NDArray

from cr_design.design import Design
from cr_design.setups import Setup

#: The free parameters in the order of the fit vector (after R): (family, parameter, lower, upper).
FREE: tuple[tuple[str, str, float, float], ...] = (
    ("circle", "turn_deg", 60.0, 330.0),
    ("clothoid", "turn_deg", 30.0, 330.0),
    ("two-half-circles", "turn_deg", 30.0, 260.0),
    ("sine", "ratio", 0.02, 0.6),
    ("hf", "c1", 0.0, 1.0),
    ("hf", "c2", 0.0, 1.0),
    ("hf", "waves", 0.2, 1.2),
)
R_BOUNDS_MM = (4.0, 20.0)


@dataclass(frozen=True)
class Case:
    """One published design to fit: its target family and base spec, design, M and bound."""

    key: str
    family: str
    spec: str
    design: Design
    points: int
    bound_percent: float | None


@dataclass(frozen=True)
class SetupFit:
    """The fitted setup and how it was found."""

    setup: Setup
    """R and the families' parameters, with one-sigma uncertainties."""
    names: tuple[str, ...]
    """Fit vector names (``radius_mm``, ``circle.turn_deg``, ...)."""
    values: tuple[float, ...]
    sigma: tuple[float, ...]
    """One-sigma uncertainty of each value (Jacobian)."""
    objective: float
    """sum_i E_i^2 at the optimum, %^2."""
    E_percent: tuple[float, ...]
    """E of each case at the optimum, %."""
    evaluations: int
    message: str
    """Why the fit stopped, in words (`stop_reason`)."""


#: Why ``scipy.optimize.least_squares`` stopped, by its ``status``, in the words of a report.
STOP_REASONS = {
    -1: "the fit could not start (improper input)",
    0: "the fit stopped at its evaluation limit",
    1: "converged: the gradient is below its tolerance",
    2: "converged: the objective changes less than its tolerance",
    3: "converged: the parameters change less than their tolerance",
    4: "converged: the objective and the parameters change less than their tolerances",
}


def stop_reason(status: int) -> str:
    """Why the fit stopped, from ``least_squares``' ``status`` (an unknown code is named as such)."""
    return STOP_REASONS.get(status, f"the fit stopped (least_squares status {status})")


def published_cases(pubs: Sequence) -> tuple[Case, ...]:
    """Cases from `cr_design.studies.paper_data.published` records."""
    return tuple(Case(p.key, p.target.partition(":")[0], p.target, p.design, p.points, p.sim_bound_E_percent)
                 for p in pubs)


def vector_setup(x: NDArray[np.float64], name: str = "fit") -> Setup:
    """The setup of a fit vector ``[R, free parameters of FREE...]``."""
    targets: dict[str, dict[str, float]] = {}
    for (fam, key, _, _), v in zip(FREE, x[1:]):
        targets.setdefault(fam, {})[key] = float(v)
    return Setup.create(name, float(x[0]), targets)


class SetupResiduals:
    """The setup fit's residuals: shapes per R (nine solves, cached), targets per spec (cached)."""

    def __init__(self, cases: Sequence[Case], model_factory: Callable[[], object]) -> None:
        self.cases = tuple(cases)
        self.model = model_factory()
        self._shapes: dict[float, list] = {}
        self.evaluations = 0

    def shapes(self, radius_mm: float) -> list:
        if radius_mm not in self._shapes:
            setup = Setup(radius_mm=radius_mm)
            self._shapes[radius_mm] = [self.model.solve(setup.apply(c.design)) for c in self.cases]
            self.evaluations += len(self.cases)
            if len(self._shapes) > 64:
                self._shapes.pop(next(iter(self._shapes)))
        return self._shapes[radius_mm]

    def case_residuals(self, i: int, shape, setup: Setup) -> NDArray[np.float64]:
        c = self.cases[i]
        L = c.design.length_mm
        s, t_xy = _target(setup.target_spec(c.spec), L).representative_points(c.points)
        if shape is None or not shape.converged:
            return np.full(2 * c.points, 100.0 / math.sqrt(c.points))  # a failed solve: E = 100 % per point
        return ((shape.point_at(s) - t_xy) * (100.0 / (math.sqrt(c.points) * L))).ravel()

    def residuals(self, setup: Setup, only: Sequence[int] | None = None) -> NDArray[np.float64]:
        shapes = self.shapes(setup.radius_mm)
        idx = range(len(self.cases)) if only is None else only
        return np.concatenate([self.case_residuals(i, shapes[i], setup) for i in idx])

    def errors(self, setup: Setup) -> tuple[float, ...]:
        shapes = self.shapes(setup.radius_mm)
        return tuple(float(np.sqrt(np.sum(self.case_residuals(i, shapes[i], setup) ** 2)))
                     for i in range(len(self.cases)))


@lru_cache(maxsize=512)
def _target(spec: str, length_mm: float):
    from cr_design.targets import make_target

    return make_target(spec, length_mm)


def _defaults_vector(start: Setup | None) -> NDArray[np.float64]:
    from cr_design.targets import FAMILIES

    base = start or Setup()
    x = [base.radius_mm]
    for fam, key, lo, hi in FREE:
        v = base.params(fam).get(key, FAMILIES[fam].params[key])
        x.append(min(max(v, lo), hi))
    return np.array(x, dtype=float)


def model_factory(config: dict | None = None) -> Callable[[], object]:
    """A function that makes the reduced model with ``config`` ([`ReducedConfig`][cr_design.models.ReducedConfig] fields)."""

    def make():
        from cr_design.models import ReducedConfig, ReducedModel

        return ReducedModel(ReducedConfig(**(config or {})))
    return make


def fit_setup(cases: Sequence[Case], start: Setup | None = None, max_nfev: int | None = None,
              model_config: dict | None = None, name: str = "paper_inferred") -> SetupFit:
    """Least-squares fit of R and the families' parameters to the published designs.

    Args:
        cases: the published designs (`published_cases`).
        start: initial values (default: the project's defaults, R = 10 mm).
        max_nfev: limit on residual evaluations (None: until converged).
        model_config: [`ReducedConfig`][cr_design.models.ReducedConfig] fields.
        name: name of the returned setup.
    """
    from scipy.optimize import least_squares

    ev = SetupResiduals(cases, model_factory(model_config))
    x0 = _defaults_vector(start)
    lo = np.array([R_BOUNDS_MM[0], *(f[2] for f in FREE)])
    hi = np.array([R_BOUNDS_MM[1], *(f[3] for f in FREE)])
    x0 = np.clip(x0, lo + 1e-9, hi - 1e-9)
    fun = lambda x: ev.residuals(vector_setup(x))  # noqa: E731
    sol = least_squares(fun, x0, bounds=(lo, hi), x_scale="jac", diff_step=1e-4, max_nfev=max_nfev,
                        xtol=1e-8, ftol=1e-10)
    n_res, n_par = sol.fun.size, sol.x.size
    s2 = float(np.sum(sol.fun**2)) / max(n_res - n_par, 1)
    jac = _jacobian(fun, sol.x, sol.fun, lo, hi)  # least_squares' own jac is scaled near the bounds
    cov = np.linalg.pinv(jac.T @ jac) * s2
    sigma = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    names = ("radius_mm", *(f"{f}.{k}" for f, k, _, _ in FREE))
    best = vector_setup(sol.x, name)
    note = ("Inferred from the paper's nine published designs at the paper's windings (study paper_setup): "
            "least squares over their E values; uncertainty one sigma from the Jacobian.")
    setup = Setup.create(name, best.radius_mm, {f: dict(p) for f, p in best.targets},
                         dict(zip(names, (float(v) for v in sigma))), note)
    return SetupFit(setup, names, tuple(float(v) for v in sol.x), tuple(float(v) for v in sigma),
                    float(np.sum(sol.fun**2)), ev.errors(setup), ev.evaluations, stop_reason(int(sol.status)))


def _jacobian(fun: Callable, x: NDArray[np.float64], f0: NDArray[np.float64], lo: NDArray[np.float64],
              hi: NDArray[np.float64], rel_step: float = 1e-4) -> NDArray[np.float64]:
    """Forward differences (backward at an upper bound) of the residuals, shape (residuals, parameters)."""
    cols = []
    for k in range(x.size):
        h = rel_step * max(abs(x[k]), 1.0)
        if x[k] + h > hi[k]:
            h = -h
        xk = x.copy()
        xk[k] += h
        cols.append((fun(xk) - f0) / h)
    return np.stack(cols, axis=1)


def refit_families(ev: SetupResiduals, radius_mm: float, start: Setup) -> Setup:
    """At a fixed R, the families' parameters that fit best (each family on its own designs)."""
    from scipy.optimize import least_squares

    targets = {f: dict(p) for f, p in start.targets}
    shapes = ev.shapes(radius_mm)
    for fam in dict.fromkeys(f for f, _, _, _ in FREE):
        keys = [(k, lo, hi) for f, k, lo, hi in FREE if f == fam]
        idx = [i for i, c in enumerate(ev.cases) if c.family == fam]
        if not idx:
            continue

        def fun(v, fam=fam, keys=keys, idx=idx):
            t = dict(targets)
            t[fam] = {k: float(x) for (k, _, _), x in zip(keys, v)}
            st = Setup.create("profile", radius_mm, t)
            return np.concatenate([ev.case_residuals(i, shapes[i], st) for i in idx])

        x0 = np.clip([targets.get(fam, {}).get(k, (lo + hi) / 2) for k, lo, hi in keys],
                     [lo + 1e-9 for _, lo, _ in keys], [hi - 1e-9 for _, _, hi in keys])
        sol = least_squares(fun, x0, bounds=([lo for _, lo, _ in keys], [hi for _, _, hi in keys]),
                            x_scale="jac", diff_step=1e-4)
        targets[fam] = {k: float(x) for (k, _, _), x in zip(keys, sol.x)}
    return Setup.create("profile", radius_mm, targets)


def profile_radius(cases: Sequence[Case], fit: SetupFit, radii_mm: Sequence[float],
                   model_config: dict | None = None) -> list[tuple[float, float, tuple[float, ...]]]:
    """The objective sum_i E_i^2 over R with every family refitted: ``(R, objective, E_i)`` per R."""
    ev = SetupResiduals(cases, model_factory(model_config))
    out = []
    start = fit.setup
    for r in radii_mm:
        st = refit_families(ev, float(r), start)
        e = ev.errors(st)
        out.append((float(r), float(sum(v * v for v in e)), e))
        start = st
    return out
