"""The calibration's uncertainty: what its 95 % intervals cover (`cr_design.calibration.fit.fit_calibration`).

Three parts, each stated in the calibration file's ``fit.ci95_covers``:

- **Residual variance** (always): the classic least-squares covariance s^2 (J^T J)^-1 with s^2 the
  mean squared residual, so the model's misfit counts like noise.
- **Per record** (always, with three or more records): the misfit of one photo is correlated
  across its points (a build error bends the whole robot), so the covariance is also taken
  cluster-robust by record (the sandwich (J^T J)^-1 (sum_c J_c^T r_c r_c^T J_c) (J^T J)^-1 with the
  small-sample factor C / (C - 1)), with C - p degrees of freedom; the larger of the two is used.
- **Build tolerances** (when given, ``FitSettings.segment_tolerance_mm`` / ``radius_tolerance_mm``):
  a robot built with every d_n and R off by up to +-tol (uniform, standard deviation tol / sqrt 3)
  shifts the fitted parameters by, linearly, -(J^T J)^-1 J^T (dr/dq) dq; the variance of that shift
  over the tolerances is added. A bias common to all photos of one robot is covered only this way.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from cr_design.design import Design
from cr_design.errors import InputError

#: Finite-difference step of a build quantity (segment length, R), mm.
BUILD_STEP_MM = 0.05


def half_widths(ev: Any, cal: Any, jac: NDArray[np.float64], r: NDArray[np.float64], names: tuple[str, ...],
                labels: dict[str, str], settings: Any) -> tuple[NDArray[np.float64], NDArray[np.float64], str]:
    """Half-widths of the 95 % intervals, standard errors and what they cover (module docstring).

    Args:
        ev: the fit's evaluator. cal: the fitted calibration. jac, r: Jacobian and residuals at the
            optimum. names: fitted parameters; labels: their names for messages. settings: the
            `FitSettings` (tolerances).
    """
    from scipy.stats import t as student_t

    p = len(names)
    classic, inv = covariance(jac, r, names, labels)
    var = np.diag(classic)
    quantile = np.full(p, student_t.ppf(0.975, r.size - p))
    sizes = [2 * len(ob.s_mm) for ob in ev.obs]
    cluster = cluster_covariance(jac, r, inv, sizes)
    if cluster is not None:
        wider = np.diag(cluster) > var
        quantile[wider] = student_t.ppf(0.975, max(1, len(sizes) - p))
        var = np.maximum(var, np.diag(cluster))
    seg, rad = settings.segment_tolerance_mm, settings.radius_tolerance_mm
    tol = np.zeros(p)
    if seg > 0 or rad > 0:
        tol = np.diag(tolerance_covariance(ev, cal, jac, r, inv, seg, rad))
    half = np.sqrt(quantile**2 * var + 1.96**2 * tol)
    return half, np.sqrt(var + tol), covers(cluster is not None, seg, rad)


def covariance(jac: NDArray[np.float64], r: NDArray[np.float64], names: tuple[str, ...], labels: dict[str, str]
               ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """cov = s^2 (J^T J)^-1 and (J^T J)^-1; InputError naming a parameter with no effect or no separate one."""
    J = np.asarray(jac, dtype=float)
    scale = np.linalg.norm(J, axis=0)
    for k, name in enumerate(names):
        if not scale[k] > 1e-9:
            raise InputError(f"calibrate: cannot identify {labels[name]}: the measured points do not depend on "
                             "it (e.g. mu with a frictionless model or straight rods, E without gravity)")
    Js = J / scale
    s2 = float(r @ r) / max(1, r.size - len(names))
    _, sv, vt = np.linalg.svd(Js, full_matrices=False)
    if sv[-1] < 1e-8 * sv[0]:
        worst = names[int(np.argmax(np.abs(vt[-1])))]
        raise InputError(f"calibrate: cannot identify {labels[worst]} separately from the other parameters "
                         "(the measurements constrain only a combination); fit fewer parameters")
    inv = (vt.T / sv**2) @ vt / np.outer(scale, scale)
    return s2 * inv, inv


def cluster_covariance(jac: NDArray[np.float64], r: NDArray[np.float64], inv: NDArray[np.float64],
                       sizes: list[int]) -> NDArray[np.float64] | None:
    """The cluster-robust covariance by record (module docstring), or None with fewer than 3 records.

    Args:
        jac, r: Jacobian (n, p) and residuals (n,), rows record by record.
        inv: (J^T J)^-1. sizes: residual rows of each record, summing to n.
    """
    c = len(sizes)
    if c < 3:
        return None
    meat = np.zeros_like(inv)
    at = 0
    for m in sizes:
        g = jac[at:at + m].T @ r[at:at + m]
        meat += np.outer(g, g)
        at += m
    return c / (c - 1) * inv @ meat @ inv


def tolerance_covariance(evaluator: Any, cal: Any, jac: NDArray[np.float64], r: NDArray[np.float64],
                         inv: NDArray[np.float64], segment_tol_mm: float, radius_tol_mm: float) -> NDArray[np.float64]:
    """Covariance of the fitted parameters over the build tolerances of every robot (module docstring).

    Args:
        evaluator: the fit's `CalibrationResiduals` (``groups``, ``obs``,
            ``perturb``, ``points``).
        cal: the fitted calibration. jac, r: at the optimum. inv: (J^T J)^-1.
        segment_tol_mm, radius_tol_mm: +- tolerance of each d_n and of R, mm (0: none).
    """
    p = jac.shape[1]
    cov = np.zeros((p, p))
    for group in evaluator.groups:
        n_seg = evaluator.obs[group[0]].design.n_segments
        quantities = [(k, segment_tol_mm) for k in range(n_seg) if segment_tol_mm > 0]
        quantities += [(-1, radius_tol_mm)] if radius_tol_mm > 0 else []
        for k, tol in quantities:
            evaluator.perturb = (set(group), lambda d, k=k: _moved(d, k, BUILD_STEP_MM))
            try:
                column = (evaluator.points(cal) - r) / BUILD_STEP_MM
            finally:
                evaluator.perturb = None
            shift = -inv @ (jac.T @ column)
            cov += np.outer(shift, shift) * (tol / math.sqrt(3.0)) ** 2
    return cov


def _moved(design: Design, k: int, step_mm: float) -> Design:
    """``design`` with segment k (0-based; -1: the guide offset R) longer by ``step_mm``."""
    if k < 0:
        return replace(design, discs=replace(design.discs, radius_mm=design.discs.radius_mm + step_mm))
    segs = list(design.segments_mm)
    segs[k] += step_mm
    return replace(design, segments_mm=tuple(segs))


def covers(cluster: bool, segment_tol_mm: float, radius_tol_mm: float) -> str:
    """What the intervals cover, in words (the calibration file's ``fit.ci95_covers``)."""
    parts = ["residual variance (photo noise and model misfit)"]
    if cluster:
        parts.append("misfit correlated within each record (cluster-robust by record)")
    if segment_tol_mm > 0 or radius_tol_mm > 0:
        parts.append(f"build tolerances d_n +-{segment_tol_mm:g} mm, R +-{radius_tol_mm:g} mm (linearized)")
    else:
        parts.append("not the build tolerances (a bias common to every photo of one robot)")
    return "; ".join(parts)
