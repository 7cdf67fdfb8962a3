"""What the calibration's 95 % intervals cover: residual variance, misfit correlated within a record
(cluster-robust), build tolerances (linearized); closed forms on linear residuals, and a fit of a
robot built off its drawing."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
import pytest

from cr_design.calibration import uncertainty as unc
from cr_design.calibration.fit import FitSettings, fit_calibration, observations_from_records
from cr_design.design import Design
from cr_design.errors import InputError
from cr_design.io import design_to_dict, load_design
from cr_design.metrics import representative_arclengths
from cr_design.models import simulate
from tests.conftest import DESIGNS


def test_classic_covariance_is_s2_inverse_normal_matrix():
    rng = np.random.default_rng(0)
    J = rng.normal(size=(40, 2))
    r = rng.normal(size=40)
    cov, inv = unc.covariance(J, r, ("a", "b"), {"a": "a", "b": "b"})
    np.testing.assert_allclose(inv, np.linalg.inv(J.T @ J), rtol=1e-10)
    np.testing.assert_allclose(cov, (r @ r) / 38 * np.linalg.inv(J.T @ J), rtol=1e-10)


def test_cluster_covariance_of_a_mean_and_correlated_misfit():
    """One parameter (a mean): J = 1. Var = C/(C-1) sum_c (sum r_c)^2 / n^2; a misfit constant within
    each record is about m times the classic variance."""
    m, c = 10, 5
    J = np.ones((m * c, 1))
    offsets = np.array([1.0, -2.0, 0.5, 1.5, -1.0])
    r = np.repeat(offsets, m)
    inv = np.linalg.inv(J.T @ J)
    got = unc.cluster_covariance(J, r, inv, [m] * c)[0, 0]
    assert got == pytest.approx(c / (c - 1) * np.sum((m * offsets) ** 2) / (m * c) ** 2)
    classic = (r @ r) / (r.size - 1) * inv[0, 0]
    assert got / classic == pytest.approx(m * c / (c - 1) * (r.size - 1) / r.size, rel=1e-9)
    assert unc.cluster_covariance(J[:20], r[:20], inv, [10, 10]) is None  # too few records


@dataclass
class _Ob:
    design: Design
    s_mm: np.ndarray


class _LinearEvaluator:
    """Residuals linear in the build: r = r0 + sum_k b_k dq_k (the fit's evaluator interface)."""

    def __init__(self, r0, b, design):
        self.r0, self.b = r0, b
        self.obs = [_Ob(design, np.zeros(len(r0) // 2))]
        self.groups = [[0]]
        self.perturb = None

    def points(self, cal):
        if self.perturb is None:
            return self.r0
        moved = self.perturb[1](self.obs[0].design)
        dq = np.concatenate([np.subtract(moved.segments_mm, self.obs[0].design.segments_mm),
                             [moved.discs.radius_mm - self.obs[0].design.discs.radius_mm]])
        return self.r0 + self.b @ dq


def test_tolerance_covariance_is_the_linearized_shift_over_uniform_tolerances():
    rng = np.random.default_rng(1)
    design = Design(segments_mm=(40.0, 50.0, 60.0))
    J = rng.normal(size=(18, 1))
    r0 = rng.normal(size=18)
    b = rng.normal(size=(18, 4))  # d_1..d_3, R
    inv = np.linalg.inv(J.T @ J)
    got = unc.tolerance_covariance(_LinearEvaluator(r0, b, design), None, J, r0, inv, 0.3, 0.2)
    shifts = -(inv @ J.T @ b).ravel()
    sig = np.array([0.3, 0.3, 0.3, 0.2]) / math.sqrt(3.0)
    assert got[0, 0] == pytest.approx(float(np.sum((shifts * sig) ** 2)), rel=1e-9)


def test_a_robot_built_off_its_drawing_gets_a_wider_interval_that_says_what_it_covers():
    """A frictionless robot built with d_n and R off: fitting the winding offset on the drawing's
    design, the build tolerances widen the interval, and the file says so."""
    design = load_design(DESIGNS / "table2_circle.json")
    built = replace(design, segments_mm=tuple(np.add(design.segments_mm, [0.3, -0.2, 0.25, -0.3, 0.1, 0.2])),
                    discs=replace(design.discs, radius_mm=10.15))
    s = representative_arclengths(design.length_mm, 9)
    rng = np.random.default_rng(4)
    records = []
    for w in (20.0, 30.0, 40.0):
        pts = simulate(built.with_winding(w + 1.0)).point_at(s) + rng.normal(0.0, 0.1, (9, 2))
        records.append({"type": "measurement", "design": design_to_dict(design.with_winding(w)), "winding_mm": w,
                        "points_mm": pts, "s_mm": s, "direction": "wind"})
    obs = observations_from_records(records)
    plain = fit_calibration(obs, FitSettings(("winding_offset_mm",))).calibration
    tol = fit_calibration(obs, FitSettings(("winding_offset_mm",), segment_tolerance_mm=0.3,
                                           radius_tolerance_mm=0.2)).calibration
    assert tol.winding_offset_mm == pytest.approx(plain.winding_offset_mm)
    (lo0, hi0), (lo1, hi1) = plain.ci95["winding_offset_mm"], tol.ci95["winding_offset_mm"]
    assert hi1 - lo1 > 1.5 * (hi0 - lo0)
    assert not lo0 < 1.0 < hi0 and lo1 < 1.0 < hi1  # only the build tolerances cover the build's bias
    assert "cluster-robust" in plain.fit["ci95_covers"] and "not the build tolerances" in plain.fit["ci95_covers"]
    assert "build tolerances d_n +-0.3 mm, R +-0.2 mm" in tol.fit["ci95_covers"]


@pytest.mark.parametrize("field,value", [("segment_tolerance_mm", -0.1), ("radius_tolerance_mm", float("nan")),
                                         ("segment_tolerance_mm", 9.0)])
def test_bad_tolerance_is_an_input_error(field, value):
    with pytest.raises(InputError, match=field):
        FitSettings(**{field: value})


@pytest.mark.parametrize("value", ["0.3", "0.3,x", "-1,0.2", "0.3,0.2,1"])
def test_calibrate_bad_build_tolerance_is_one_line_exit_2(tmp_path, capsys, value):
    from cr_design.cli import main

    log = tmp_path / "exp.jsonl"
    log.write_text("")
    out = tmp_path / "cal.json"
    assert main(["calibrate", str(log), "--out", str(out), f"--build-tolerance={value}"]) == 2
    err = capsys.readouterr().err
    assert "--build-tolerance" in err and "D_MM,R_MM" in err and err.count("\n") == 1
    assert not out.exists()
