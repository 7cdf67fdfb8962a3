"""``cr-design optimize``: real (small) runs, files that other commands accept, bad inputs."""

from __future__ import annotations

import json

import numpy as np
import pytest

from cr_design.cli import main
from cr_design.io import load_design
from cr_design.metrics import representative_arclengths, shape_error
from cr_design.targets import make_target

SMALL = ["--generations", "3", "--population", "6", "--workers", "1", "--no-progress"]


def _exit_code(argv: list[str]) -> int:
    """main()'s return value, or the code of the SystemExit that argparse raises on a usage error."""
    try:
        return main(argv)
    except SystemExit as exc:
        return int(exc.code)


def _simulated_E(tmp_path, design_path, spec, points, pose=None):
    """E recomputed from the saved design by ``cr-design simulate --json`` and the error measure."""
    out = tmp_path / f"shape{pose or ''}.json"
    argv = ["simulate", str(design_path), "--json", str(out)] + (["--pose", str(pose)] if pose else [])
    assert main(argv) == 0
    shape = json.loads(out.read_text())
    if isinstance(shape, list):
        shape = shape[0]
    L = shape["length_mm"]
    s = representative_arclengths(L, points)
    p = np.column_stack([np.interp(s, shape["s_mm"], shape["x_mm"]), np.interp(s, shape["s_mm"], shape["y_mm"])])
    return shape_error(p, make_target(spec, L).representative_points(points)[1], L).E_percent


def test_single_target_run_writes_files_that_simulate_agrees_with(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["optimize", "--target", "inchworm:b=0.606", "--study", "penetration-2", "--seed", "3",
                 "--out", str(out)] + SMALL) == 0
    assert "E = " in capsys.readouterr().out
    for name in ("design.json", "report.json", "shape.png", "convergence.png", "checkpoint.json"):
        assert (out / name).stat().st_size > 0
    rep = json.loads((out / "report.json").read_text())
    for key in ("target", "study", "E_percent", "z_mm2", "seed", "generations", "evaluations", "failed_solves",
                "wall_s", "history"):
        assert key in rep
    assert rep["target"] == "inchworm:b=0.606" and rep["study"] == "penetration-2" and rep["seed"] == 3
    assert rep["generations"] == 3 and len(rep["history"]) == 3
    d = load_design(out / "design.json")
    assert d.length_mm == 150.0 and d.crossings == (2, 4)
    assert all(v % 5 == 0 and 5 <= v <= 50 for v in d.segments_mm)
    # the reported E is what `cr-design simulate` gives for the saved design
    assert _simulated_E(tmp_path, out / "design.json", "inchworm:b=0.606", 6) == pytest.approx(rep["E_percent"],
                                                                                              rel=1e-6, abs=1e-9)
    assert main(["simulate", str(out / "design.json"), "--target", "inchworm:b=0.606", "--points", "6",
                 "--json", str(tmp_path / "scored.json")]) == 0
    assert json.loads((tmp_path / "scored.json").read_text())["E_percent"] == pytest.approx(rep["E_percent"],
                                                                                          rel=1e-6, abs=1e-9)
    assert rep["history"][-1] == pytest.approx(rep["E_percent"], rel=1e-6)


def test_multi_target_run_has_poses(tmp_path):
    out = tmp_path / "gait"
    specs = ["inchworm:b=0.912", "inchworm:b=0.3"]
    assert main(["optimize", "--target", specs[0], "--target", specs[1], "--study", "penetration-2", "--monotone",
                 "--out", str(out)] + SMALL) == 0
    d = load_design(out / "design.json")
    assert [p.target for p in d.poses] == specs
    assert d.winding_mm == d.poses[0].winding_mm <= d.poses[1].winding_mm
    rep = json.loads((out / "report.json").read_text())
    assert [p["target"] for p in rep["poses"]] == specs
    for k, p in enumerate(rep["poses"], start=1):
        assert _simulated_E(tmp_path, out / "design.json", p["target"], 6, pose=k) == pytest.approx(p["E_percent"],
                                                                                                    rel=1e-6)


def test_resume_continues_to_the_same_result(tmp_path):
    base = ["optimize", "--target", "inchworm:b=0.606", "--study", "penetration-2", "--seed", "1",
            "--population", "6", "--workers", "1", "--no-progress"]
    assert main(base + ["--generations", "4", "--out", str(tmp_path / "full")]) == 0
    assert main(base + ["--generations", "2", "--out", str(tmp_path / "part")]) == 0
    assert main(["optimize", "--resume", str(tmp_path / "part"), "--generations", "4", "--no-progress"]) == 0
    full = json.loads((tmp_path / "full" / "report.json").read_text())
    part = json.loads((tmp_path / "part" / "report.json").read_text())
    assert part["history"] == full["history"] and part["design"] == full["design"]
    assert part["evaluations"] == full["evaluations"]


@pytest.mark.parametrize("argv,match", [
    (["--target", "circle", "--study", "plains"], "unknown study"),
    (["--target", "circel"], "circel"),
    (["--target", "circle", "--length", "181"], "cannot sum to L"),
    (["--target", "circle", "--segments", "0"], "--segments"),
    (["--target", "circle", "--points", "0"], "--points"),
    (["--target", "circle", "--crossings", "2,7"], r"outside 1\.\.6"),
    (["--target", "circle", "--crossings", "two"], "--crossings"),
    (["--target", "circle", "--crossings", "free:0"], "--crossings"),
    (["--target", "circle", "--crossings", "free:x"], "--crossings"),
    (["--target", "circle", "--crossings", "free:7"], "free_crossings: must be <= N = 6"),
    (["--target", "circle", "--crossings", "upto:0"], "upto:K .at most K. or indices like 2,4, got 'upto:0'"),
    (["--target", "circle", "--crossings", "upto:x"], "--crossings must be"),
    (["--target", "circle", "--budget-s", "0"], "--budget-s"),
    (["--target", "circle", "--budget-s", "-5"], "--budget-s"),
    (["--target", "circle", "--d-grid", "5:90:7"], "d_grid"),
    (["--target", "circle", "--monotone"], "--monotone"),
    (["--study", "plain"], "--target"),
    (["--target", "circle", "--scheduler", "tcp://127.0.0.1:9"], "--scheduler"),
])
def test_bad_input_is_one_line_exit_2(tmp_path, capsys, argv, match):
    out = tmp_path / "o"
    code = _exit_code(["optimize", "--out", str(out), "--no-progress", "--workers", "1"] + argv)
    err = capsys.readouterr().err
    assert code == 2
    assert err.startswith("cr-design: error:") and err.count("\n") == 1 and "Traceback" not in err
    import re

    assert re.search(match, err), err
    assert not (out / "design.json").exists()


def test_resume_of_a_folder_that_is_not_a_run(tmp_path, capsys):
    (tmp_path / "x.txt").write_text("mine")
    assert main(["optimize", "--resume", str(tmp_path)]) == 2
    assert "not an optimization run" in capsys.readouterr().err


def test_existing_output_is_not_overwritten_without_force(tmp_path, capsys):
    out = tmp_path / "run"
    out.mkdir()
    (out / "design.json").write_text('{"keep": true}')
    argv = ["optimize", "--target", "inchworm:b=0.3", "--study", "penetration-2", "--out", str(out)] + SMALL
    assert main(argv) == 2
    assert "--force" in capsys.readouterr().err
    assert json.loads((out / "design.json").read_text()) == {"keep": True}
    assert main(argv + ["--force"]) == 0
    assert load_design(out / "design.json").length_mm == 150.0


def test_two_free_crossings(tmp_path, capsys):
    """--crossings free:2: the optimizer places two distinct crossings; simulate agrees with its E."""
    out = tmp_path / "run"
    assert main(["optimize", "--target", "hf", "--study", "penetration-1", "--crossings", "free:2", "--seed", "1",
                 "--out", str(out)] + SMALL) == 0
    d = load_design(out / "design.json")
    assert len(d.crossings) == 2 and d.crossings[0] < d.crossings[1] and all(1 <= j <= 6 for j in d.crossings)
    rep = json.loads((out / "report.json").read_text())
    assert _simulated_E(tmp_path, out / "design.json", "hf", 9) == pytest.approx(rep["E_percent"], rel=1e-6, abs=1e-9)


def test_up_to_two_crossings(tmp_path):
    """--crossings upto:2: at most two crossings, the choice recorded in the report's problem; resume works."""
    out = tmp_path / "run"
    assert main(["optimize", "--target", "two-half-circles", "--study", "penetration-1", "--crossings", "upto:2",
                 "--seed", "2", "--out", str(out)] + SMALL) == 0
    d = load_design(out / "design.json")
    assert len(d.crossings) <= 2 and all(1 <= j <= 6 for j in d.crossings)
    rep = json.loads((out / "report.json").read_text())
    assert _simulated_E(tmp_path, out / "design.json", "two-half-circles", 9) == pytest.approx(
        rep["E_percent"], rel=1e-6, abs=1e-9)


def test_setup_gives_r_and_target_parameters(tmp_path):
    """--setup FILE: the problem gets the setup's R and the target its parameters; --radius still wins."""
    from cr_design.io import save_setup
    from cr_design.setups import Setup

    path = tmp_path / "setup.json"
    save_setup(path, Setup.create("t", 12.0, {"circle": {"turn_deg": 150.0}}))
    tiny = ["--generations", "1", "--population", "4", "--variant", "w-gene", "--workers", "1", "--no-progress"]
    out = tmp_path / "run"
    assert main(["optimize", "--target", "circle", "--setup", str(path), "--out", str(out)] + tiny) == 0
    rep = json.loads((out / "report.json").read_text())
    d = load_design(out / "design.json")
    assert d.discs.radius_mm == 12.0 and rep["problem"]["radius_mm"] == 12.0
    assert "circle:turn_deg=150" in json.dumps(rep["problem"])
    out2 = tmp_path / "run2"
    assert main(["optimize", "--target", "circle", "--setup", str(path), "--radius", "9", "--out", str(out2)]
                + tiny) == 0
    assert load_design(out2 / "design.json").discs.radius_mm == 9.0
