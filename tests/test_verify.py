"""Verification: the comparison arithmetic on known shapes, and ``cr-design verify``."""

from __future__ import annotations

import json

import numpy as np
import pytest

from cr_design.cli import main
from cr_design.design import Design
from cr_design.errors import InputError
from cr_design.shape import Shape
from cr_design.shape_measures import centreline_distance, potential_energy_Nmm
from cr_design.verify import compare_shapes
from tests.conftest import DESIGNS

DESIGN = Design(segments_mm=(50, 15, 20, 25, 30, 40), winding_mm=37.0)


def arc_shape(kappa: float, n: int, model: str = "reduced", tension: float = 0.5, converged: bool = True,
              offset=(0.0, 0.0), design: Design = DESIGN) -> Shape:
    """A constant-curvature shape sampled at n + 1 stations, shifted by ``offset``."""
    s = np.linspace(0.0, design.length_mm, n + 1)
    x = np.sin(kappa * s) / kappa + offset[0]
    y = (1 - np.cos(kappa * s)) / kappa + offset[1]
    sd = design.disc_positions_mm
    disc = np.column_stack([np.sin(kappa * sd) / kappa, (1 - np.cos(kappa * sd)) / kappa])
    return Shape(model=model, design=design, converged=converged, message="ok" if converged else "did not converge",
                 s_mm=s, x_mm=x, y_mm=y, disc_xy_mm=disc, disc_angle_rad=kappa * sd, tendon_xy_mm=disc,
                 tension_N=tension)


@pytest.mark.parametrize("offset", [(0.0, 0.0), (0.09, 0.0), (0.3, -0.4)])
def test_a_rigid_shift_is_measured_exactly(offset):
    a = arc_shape(0.015, 72)
    b = arc_shape(0.015, 288, model="exudyn", offset=offset)
    c = compare_shapes(a, b, tolerance_percent=0.1)
    shift = float(np.hypot(*offset))
    assert c.max_distance_mm == pytest.approx(shift, abs=1e-9)
    assert c.tip_distance_mm == pytest.approx(shift, abs=1e-9)
    assert c.max_distance_percent == pytest.approx(100 * shift / DESIGN.length_mm, abs=1e-9)
    assert c.agree == (c.max_distance_percent <= 0.1)
    assert c.verdict.startswith("agree" if c.agree else "disagree")


def test_distance_is_taken_at_the_coarse_stations():
    """Between its stations a coarse shape is a chord; it is compared only where it is defined."""
    coarse, fine = arc_shape(0.02, 36), arc_shape(0.02, 720, model="exudyn")
    s, dist = centreline_distance(coarse, fine)
    np.testing.assert_array_equal(s, coarse.s_mm)
    assert dist.max() < 1e-3  # the fine shape's own chords: h^2 kappa / 8 = 1e-4 mm
    assert compare_shapes(coarse, fine).max_distance_mm == pytest.approx(dist.max())


def test_different_curvature_and_tension():
    a = arc_shape(0.015, 72, tension=0.50)
    b = arc_shape(0.016, 144, model="exudyn", tension=0.53)
    c = compare_shapes(a, b)
    assert c.tension_difference_N == pytest.approx(0.03)
    # the largest distance of two arcs from the same clamp is at the tip
    assert c.at_s_mm == pytest.approx(DESIGN.length_mm)
    assert c.max_distance_mm == pytest.approx(c.tip_distance_mm)


def test_a_failed_shape_never_agrees():
    a = arc_shape(0.015, 72)
    b = arc_shape(0.015, 72, model="exudyn", converged=False)
    c = compare_shapes(a, b)
    assert c.max_distance_mm == 0.0 and not c.agree
    assert c.verdict.startswith("failed") and "did not converge" in c.verdict


@pytest.mark.parametrize("tol", [0.0, -1.0, float("nan")])
def test_bad_tolerance(tol):
    with pytest.raises(InputError, match="tolerance"):
        compare_shapes(arc_shape(0.01, 10), arc_shape(0.01, 10), tol)


def test_shapes_of_different_rods_are_refused():
    other = Design(segments_mm=(50, 50), winding_mm=10.0)
    with pytest.raises(InputError, match="lengths differ"):
        compare_shapes(arc_shape(0.01, 10), arc_shape(0.01, 10, design=other))


@pytest.mark.parametrize("kappa", [0.005, 0.02])
def test_potential_energy_of_an_arc_is_EI_kappa2_L_over_2(kappa):
    shape = arc_shape(kappa, 360)
    expected = 0.5 * DESIGN.rod.bending_stiffness_Nmm2 * kappa**2 * DESIGN.length_mm
    assert potential_energy_Nmm(shape) == pytest.approx(expected, rel=1e-3)


def test_potential_energy_of_gravity_along_minus_x_on_the_straight_rod():
    """Height = x along -x gravity: q L^2 / 2 + W sum s_i (discs 1..N); no bending."""
    shape = arc_shape(1e-9, 100)
    s = DESIGN.disc_positions_mm[1:]
    expected = DESIGN.rod.weight_per_length_N_mm * DESIGN.length_mm**2 / 2 + DESIGN.discs.weight_N * s.sum()
    assert potential_energy_Nmm(shape, 180.0) == pytest.approx(expected, rel=1e-6)
    assert potential_energy_Nmm(shape, -90.0) == pytest.approx(0.0, abs=1e-6)


# -- the command line (both models really run) ----------------------------------------------------

def run_cli(argv: list[str]) -> int:
    """main(argv), with argparse's SystemExit turned into its exit code."""
    try:
        return main(argv)
    except SystemExit as exc:
        return int(exc.code)


def test_verify_cli_prints_the_comparison_and_writes_json_and_plot(tmp_path, capsys):
    out, png = tmp_path / "v.json", tmp_path / "v.png"
    code = main(["verify", str(DESIGNS / "table2_clothoid.json"), "--json", str(out), "--plot", str(png)])
    text = capsys.readouterr().out
    assert code == 0, text
    for key in ("max distance", "tip distance", "tension diff", "verdict       agree"):
        assert key in text
    doc = json.loads(out.read_text())
    assert doc["agree"] is True and doc["max_distance_percent"] < 0.1
    assert doc["reduced"]["model"] == "reduced" and doc["exudyn"]["model"] == "exudyn"
    assert abs(doc["tension_difference_N"]) < 0.01 * doc["reduced"]["tension_N"]
    assert png.stat().st_size > 10_000


def test_verify_cli_exit_1_beyond_tolerance_and_json_to_stdout(capsys):
    code = main(["verify", str(DESIGNS / "table2_clothoid.json"), "--winding", "20", "--tolerance", "1e-6",
                 "--json", "-"])
    cap = capsys.readouterr()
    assert code == 1
    doc = json.loads(cap.out)  # stdout holds only the JSON; the summary went to stderr
    assert doc["winding_mm"] == 20 and doc["agree"] is False
    assert "disagree" in cap.err


@pytest.mark.parametrize("argv, message", [
    (["--winding", "1000"], "--winding"),
    (["--pose", "1"], "--pose"),
    (["--tolerance", "-1"], "--tolerance"),
    (["--element-length", "0"], "--element-length"),
])
def test_verify_cli_bad_input_is_one_line_exit_2(argv, message, tmp_path, capsys):
    keep = tmp_path / "keep.json"
    keep.write_text("{}")
    assert run_cli(["verify", str(DESIGNS / "table2_circle.json"), "--json", str(keep), *argv]) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1 and "Traceback" not in err
    assert keep.read_text() == "{}"  # nothing already written is lost


def test_verify_cli_missing_design_file(tmp_path, capsys):
    assert main(["verify", str(tmp_path / "nope.json")]) == 2
    assert "nope.json" in capsys.readouterr().err


def test_verify_cli_pose_uses_that_poses_winding(tmp_path, capsys):
    from dataclasses import replace

    from cr_design.design import Pose
    from cr_design.io import load_design, save_design

    d = load_design(DESIGNS / "table2_clothoid.json")
    path = tmp_path / "poses.json"
    save_design(path, replace(d, poses=(Pose("clothoid", 26.0), Pose("circle", 12.5))))
    out = tmp_path / "v.json"
    assert main(["verify", str(path), "--pose", "2", "--json", str(out)]) == 0
    doc = json.loads(out.read_text())
    assert doc["winding_mm"] == 12.5 and doc["exudyn"]["winding_mm"] == 12.5 and doc["agree"]
    assert run_cli(["verify", str(path), "--pose", "3"]) == 2
    assert "--pose" in capsys.readouterr().err
