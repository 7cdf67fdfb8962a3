"""Targets against their closed forms (NOTES.md) and the clamp-frame conventions."""

from __future__ import annotations

import math

import numpy as np
import pytest

from cr_design import InputError
from cr_design.targets import FAMILIES, curvature_target, inchworm_amplitude_rad, make_target, parse_spec, points_target

L = 180.0
TOL = 5e-4 * L  # the 0.05 % of L
LIBRARY = ["circle", "clothoid", "lemniscate", "two-half-circles", "sine", "hf",
           "inchworm:b=0.912", "inchworm:b=0.606", "inchworm:b=0.3"]


def _gauss_integral(f, a, b, n=200):
    x, w = np.polynomial.legendre.leggauss(n)
    xm, xr = 0.5 * (b + a), 0.5 * (b - a)
    return xr * np.sum(w * f(xm + xr * x))


def _psi_reference(psi, s):
    """Independent reference: Gauss-Legendre quadrature of (cos psi, sin psi) from 0 to s."""
    return np.array([[_gauss_integral(lambda u: np.cos(psi(u)), 0.0, si),
                      _gauss_integral(lambda u: np.sin(psi(u)), 0.0, si)] for si in s])


@pytest.mark.parametrize("spec", LIBRARY)
def test_clamp_frame_and_length(spec):
    t = make_target(spec, L)
    s, xy = t.samples(400)
    assert np.allclose(xy[0], 0.0, atol=1e-9)
    # arc length of the polyline equals L
    assert np.sum(np.hypot(*np.diff(xy, axis=0).T)) == pytest.approx(L, rel=2e-4)
    assert float(t.tangent_angle(0.0)) == pytest.approx(0.0, abs=2e-3)
    # first bend toward +y: the tangent angle grows first
    assert float(t.tangent_angle(0.05 * L)) > 0.0
    assert t.s_mm[-1] == pytest.approx(L)


@pytest.mark.parametrize(
    "spec, psi",
    [
        ("circle", lambda u: math.pi * u / L),
        ("circle:turn_deg=90", lambda u: 0.5 * math.pi * u / L),
        ("clothoid", lambda u: 2 * math.pi / 3 * (u / L) ** 2),
        ("two-half-circles", lambda u: np.where(u <= L / 2, 2 * math.pi * u / L, 2 * math.pi * (1 - u / L))),
        ("inchworm:b=0.606", lambda u: inchworm_amplitude_rad(0.606) * np.sin(2 * math.pi * u / L)),
        ("inchworm:b=0.3", lambda u: inchworm_amplitude_rad(0.3) * np.sin(2 * math.pi * u / L)),
    ],
)
def test_psi_families_against_quadrature(spec, psi):
    t = make_target(spec, L)
    s = np.linspace(0.0, L, 37)
    if spec == "two-half-circles":  # quadrature across the kink in split pieces
        ref = []
        for si in s:
            a = min(si, L / 2)
            p1 = np.array([_gauss_integral(lambda u: np.cos(psi(u)), 0, a), _gauss_integral(lambda u: np.sin(psi(u)), 0, a)])
            p2 = np.array([_gauss_integral(lambda u: np.cos(psi(u)), L / 2, si), _gauss_integral(lambda u: np.sin(psi(u)), L / 2, si)]) if si > L / 2 else 0
            ref.append(p1 + p2)
        ref = np.array(ref)
    else:
        ref = _psi_reference(psi, s)
    assert np.max(np.hypot(*(t.points(s) - ref).T)) < TOL


def test_circle_points_on_circle():
    t = make_target("circle", L)
    r = L / math.pi
    s, xy = t.samples(100)
    assert np.allclose(np.hypot(xy[:, 0], xy[:, 1] - r), r, atol=TOL)
    assert np.allclose(xy[-1], [0.0, 2 * r], atol=TOL)  # a half circle ends above the start


def test_clothoid_curvature_linear():
    t = make_target("clothoid", L)
    s = np.linspace(0.02 * L, 0.98 * L, 50)
    kappa = np.gradient(t.tangent_angle(s), s)
    a = 4 * math.pi / 3 / L**2  # psi = (2 pi / 3)(s/L)^2 -> kappa = A s
    assert np.allclose(kappa[1:-1], a * s[1:-1], atol=2e-3 * a * L)  # central differences only


def test_inchworm_tangent_angle():
    assert inchworm_amplitude_rad(0.912) == pytest.approx(0.620, abs=2e-3)
    assert inchworm_amplitude_rad(0.606) == pytest.approx(1.335, abs=2e-3)
    assert inchworm_amplitude_rad(0.3) == pytest.approx(1.872, abs=2e-3)
    t = make_target("inchworm:b=0.912", 150.0)
    s = np.linspace(1.0, 149.0, 40)
    assert np.allclose(t.tangent_angle(s), inchworm_amplitude_rad(0.912) * np.sin(2 * math.pi * s / 150.0), atol=2e-3)


def test_lemniscate_on_polar_equation_and_arclength():
    t = make_target("lemniscate", L)
    # lobe length = a * int_0^{pi/2} dtheta / sqrt(sin 2 theta); theta = v^2 removes the singularity
    lobe = lambda th: _gauss_integral(lambda v: 2 * v / np.sqrt(np.sin(2 * v**2)), 0.0, math.sqrt(th), 400)  # noqa: E731
    half = lobe(math.pi / 4)  # the lobe is symmetric about theta = pi/4; both ends are singular
    a = L / (2 * half)
    s, xy = t.samples(60)
    r, th = np.hypot(*xy.T), np.arctan2(xy[:, 1], xy[:, 0])
    assert np.allclose(r[1:-1] ** 2, a**2 * np.cos(2 * (th[1:-1] - math.pi / 4)), atol=2 * TOL * a)
    s_ref = np.array([a * lobe(v) if v <= math.pi / 4 else L - a * lobe(math.pi / 2 - v) for v in th[1:-1]])
    assert np.max(np.abs(s_ref - s[1:-1])) < TOL
    assert float(t.tangent_angle(L)) == pytest.approx(1.5 * math.pi, abs=0.02)


@pytest.mark.parametrize("ratio", [0.2, 0.1])
def test_sine_on_its_graph(ratio):
    t = make_target(f"sine:ratio={ratio}", L)
    s, xy = t.samples(80)
    phi = math.atan2(-2 * math.pi * ratio, 1.0)  # undo the turn that made it leave along +x
    c, sn = math.cos(phi), math.sin(phi)
    x, y = c * xy[:, 0] - sn * xy[:, 1], sn * xy[:, 0] + c * xy[:, 1]
    lam = x[-1]
    assert y[-1] == pytest.approx(0.0, abs=TOL)
    assert np.max(np.abs(y + ratio * lam * np.sin(2 * math.pi * x / lam))) < TOL
    assert len(t.inflection_arclengths()) == 1
    assert t.inflection_arclengths()[0] == pytest.approx(L / 2, abs=0.01 * L)


@pytest.mark.parametrize("spec,waves", [("hf", 0.5), ("hf:waves=1", 1.0), ("hf:c1=0.2,c2=0.1,waves=0.75", 0.75)])
def test_hf_on_its_graph(spec, waves):
    _, params = parse_spec(spec)
    t = make_target(spec, L)
    s, xy = t.samples(80)
    lam = xy[-1, 0]
    xi = xy[:, 0] / lam
    y = lam * (params["c1"] * xi + params["c2"] * xi**2) * np.sin(2 * math.pi * waves * xi)
    assert np.max(np.abs(xy[:, 1] - y)) < TOL


def _hf_inflections_closed_form(c1: float, c2: float, waves: float) -> list[float]:
    """Arc lengths (mm, curve scaled to L) where y''(xi) of Eq. 7 changes sign, from the formula."""
    xi = np.linspace(0.0, 1.0, 400001)
    k = 2 * math.pi * waves
    p, dp, ddp = c1 * xi + c2 * xi**2, c1 + 2 * c2 * xi, 2 * c2
    ypp = ddp * np.sin(k * xi) + 2 * dp * k * np.cos(k * xi) - p * k**2 * np.sin(k * xi)
    yp = dp * np.sin(k * xi) + p * k * np.cos(k * xi)
    s = np.concatenate([[0.0], np.cumsum(0.5 * (np.hypot(1, yp[1:]) + np.hypot(1, yp[:-1])) * np.diff(xi))])
    roots = np.nonzero(np.sign(ypp[1:-1]) * np.sign(ypp[2:]) < 0)[0] + 1
    return [float(s[i] / s[-1] * L) for i in roots]


@pytest.mark.parametrize("spec,count", [("hf", 1), ("hf:waves=1", 2)])
def test_hf_reverses_curvature(spec, count):
    """The default h_f (half a wavelength) reverses once, at s = 0.42 L; waves = 1 reverses twice."""
    _, params = parse_spec(spec)
    t = make_target(spec, L)
    infl = t.inflection_arclengths()
    ref = _hf_inflections_closed_form(params["c1"], params["c2"], params["waves"])
    assert len(infl) == len(ref) == count
    assert infl == pytest.approx(ref, abs=0.005 * L)
    assert t.tangent_angle(0.05 * L) > 0  # bends toward +y first
    if count == 1:
        assert infl[0] / L == pytest.approx(0.42, abs=0.005)


def test_two_half_circles_inflection():
    infl = make_target("two-half-circles", L).inflection_arclengths()
    assert len(infl) == 1 and infl[0] == pytest.approx(L / 2, abs=0.01 * L)


def test_csv_target_round_trip(tmp_path):
    ref = make_target("clothoid", L)
    _, xy = ref.samples(300)
    # move the curve out of the clamp frame: rotate, shift, scale by 2
    c, s = math.cos(0.7), math.sin(0.7)
    moved = 2 * xy @ np.array([[c, s], [-s, c]]) + np.array([30.0, -12.0])
    f = tmp_path / "pts.csv"
    f.write_text("x,y\n" + "\n".join(f"{a:.6f},{b:.6f}" for a, b in moved))
    t = make_target(f"csv:{f}", L)
    q = np.linspace(0, L, 25)
    assert np.max(np.hypot(*(t.points(q) - ref.points(q)).T)) < 2e-3 * L
    # unscaled: the curve is 2 L long and is cut at L
    t2 = make_target(f"csv:{f},scale=no", L)
    assert np.max(np.hypot(*(t2.points(q) - 2 * ref.points(q / 2)).T)) < 2e-3 * L


def test_curvature_target_matches_clothoid(tmp_path):
    a = 4 * math.pi / 3 / L**2
    t = curvature_target(lambda s: a * s, L)
    ref = make_target("clothoid", L)
    q = np.linspace(0, L, 30)
    assert np.max(np.hypot(*(t.points(q) - ref.points(q)).T)) < TOL
    f = tmp_path / "k.csv"
    f.write_text("s_mm,kappa_per_mm\n0,0\n90,%r\n" % (4 * a * 90))  # the same curve at half size
    t2 = make_target(f"curvature:{f}", L)
    assert np.max(np.hypot(*(t2.points(q) - ref.points(q)).T)) < TOL


def test_representative_points():
    t = make_target("circle", L)
    s, xy = t.representative_points(5)
    assert s.tolist() == [30, 60, 90, 120, 150]
    assert np.allclose(xy, t.points(s))


@pytest.mark.parametrize(
    "spec, match",
    [
        ("spiral", "unknown family"),
        ("circle:radius=3", "unknown parameter 'radius'"),
        ("inchworm:b=2", r"b must be in \[0.3, 0.912\]"),
        ("inchworm:b=abc", "b must be a number"),
        ("hf:waves=3", r"waves must be in \[0.05, 2\]"),
        ("sine:ratio", "expected key=value"),
        ("", "expected a spec"),
        ("csv:/nonexistent/file.csv", "no such file"),
        ("csv:", "expected a file path"),
        ("csv:x.csv,colour=red", "unknown option"),
    ],
)
def test_bad_specs(spec, match):
    with pytest.raises(InputError, match=match):
        make_target(spec, L)


@pytest.mark.parametrize("rows", ["x,y\n1,1\n", "x,y\n1,1\n1,1\n1,1\n", "x,y\n"])
def test_csv_needs_two_distinct_points(tmp_path, rows):
    f = tmp_path / "p.csv"
    f.write_text(rows)
    with pytest.raises(InputError, match="at least two distinct points"):
        make_target(f"csv:{f}", L)


def test_bad_length():
    with pytest.raises(InputError, match="--length"):
        make_target("circle", -1.0)


def test_points_target_unscaled_too_short():
    with pytest.raises(InputError, match="shorter than the rod length"):
        points_target(np.array([[0, 0], [10, 0]]), 100.0, scale=False)


def test_every_family_has_defaults_within_bounds():
    for fam in FAMILIES.values():
        for k, v in fam.params.items():
            lo, hi = fam.bounds[k]
            assert lo <= v <= hi
