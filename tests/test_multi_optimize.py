"""Several motors in the optimizer: the gene layout, K = 1 as today, bad --motors, and that two
motors reach what one cannot (on grids small enough to certify)."""

from __future__ import annotations


import numpy as np
import pytest

from cr_design.cli import main
from cr_design.optimize import Grid, OptimizerConfig, optimize, study_problem
from cr_design.optimize.fitness import layout_for
from cr_design.optimize.ga import GeneticAlgorithm
from cr_design.optimize.config import GAConfig
from cr_design.optimize.motors import Body, encode, motor_values, pose_design

THREE = ["circle", "two-half-circles", "sine"]


def _canonical(lay, genome):
    """The genome with each tendon's crossings above its end disc dropped (they are no crossing)."""
    g = np.asarray(genome, dtype=np.int64).copy()
    d, j, _ = lay.split(g)
    r = lay.routes(g)
    for t, block in enumerate(lay.j_blocks):
        jb = j[block]
        jb[jb > r[2 * t + 1]] = 0
        j[block] = np.sort(jb)
    return tuple(int(v) for v in g)


@pytest.mark.parametrize("motors", [2, 3, 4])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_genome_design_genome_round_trip(motors, seed, tmp_path):
    from cr_design.io import load_design, save_design

    problem = study_problem("penetration-1", THREE, motors=motors)
    lay = layout_for(problem, "w-gene")
    assert (lay.n_j, lay.j_block, lay.n_w, lay.n_r) == (motors, 1, 3 * motors, 2 * motors)
    ga = GeneticAlgorithm(lay, GAConfig(), np.random.default_rng(seed))
    for _ in range(20):
        g = ga.mutate(ga.random_genome())
        assert lay.is_valid(g)
        body = Body(problem, lay, g)
        windings = [body.windings_mm(row) for row in body.w_genes]
        design = pose_design(problem, body.segments_mm, body.routes, windings, problem.targets)
        assert design.n_motors == motors and len(design.tendons) == motors
        assert [p.windings_mm for p in design.poses] == windings
        save_design(tmp_path / "d.json", design)
        again = load_design(tmp_path / "d.json")
        assert encode(problem, lay, again)[0] == _canonical(lay, g)


def test_a_genome_decodes_to_the_tendons_it_names():
    problem = study_problem("penetration-1", THREE, motors=2)
    lay = layout_for(problem, "w-gene")
    zero = int(np.flatnonzero(motor_values(problem) == 0.0)[0])
    w30 = int(np.flatnonzero(motor_values(problem) == 30.0)[0])
    wm20 = int(np.flatnonzero(motor_values(problem) == -20.0)[0])
    # d = 30 x 6 (k = 5), tendon 0 crosses in 3, tendon 1 none; windings per target; routes
    g = (5,) * 6 + (3, 0) + (w30, zero, zero, w30, wm20, w30) + (0, 6, 1, 4)
    body = Body(problem, lay, g)
    a, b = body.routes
    assert (a.offset_mm, a.crossings, a.end_disc, a.motor) == (10.0, (3,), 6, 0)
    assert (b.offset_mm, b.crossings, b.end_disc, b.motor) == (-10.0, (), 4, 1)
    l0_a = 150.0 + np.hypot(30.0, 20.0)  # five plain segments and one crossing, to the tip
    assert body.windings_mm((w30, wm20)) == pytest.approx((30.0 * l0_a / 180.0, -20.0 * 120.0 / 180.0))


def test_one_motor_is_todays_problem_and_run():
    """K = 1 is today's problem (its record has no motors), layout and run (the first pinned case)."""
    from tests.test_optimize_pinned import CASES

    (study, target, overrides), settings, want = CASES["plain circle, batched w-sweep, polish"]
    today = study_problem(study, target, **overrides)
    one = study_problem(study, target, motors=1, **overrides)
    assert one == today and "motors" not in one.to_dict()
    assert layout_for(one, "w-sweep") == layout_for(today, "w-sweep") and layout_for(one, "w-sweep").n_r == 0
    r = optimize(one, OptimizerConfig.from_settings(**settings), seed=0, progress=False)
    assert r.design.segments_mm == want["segments_mm"] and r.design.tendons == ()
    assert r.E_percent == pytest.approx(want["E_percent"], rel=1e-12)
    assert r.history == pytest.approx(want["history"], rel=1e-12)


@pytest.mark.parametrize("argv, match", [
    (["--motors", "0"], "--motors"),
    (["--motors", "5"], "--motors"),
    (["--motors", "two"], "--motors"),
    (["--motors", "2", "--monotone", "--target", "sine"], "--monotone"),
])
def test_bad_motors_is_one_line_exit_2(tmp_path, capsys, argv, match):
    try:
        code = main(["optimize", "--target", "circle", "--out", str(tmp_path / "o"), "--no-progress"] + argv)
    except SystemExit as exc:
        code = int(exc.code)
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1 and match in err, err


#: A grid small enough to certify in a test: N = 2, d = 60 + 120 or 120 + 60, no crossings, the
#: motor grid -60, -30, 0, 30, 60: 2 segmentations x (2 sides x 2 end discs)^2 = 32 bodies x 25
#: winding pairs. One motor winds its tendon (and the antagonist) over w = 30, 60.
SMALL = dict(n_segments=2, points=6, d_grid=Grid(60, 120, 60), w_grid=Grid(30, 60, 30), crossings="none")
TWO = ["circle", "two-half-circles"]


@pytest.mark.slow
def test_two_motors_beat_the_one_motor_body_and_reach_the_certified_optimum():
    """The run's result (recomputed as simulate does) is within 1 % of the certified optimum, whose
    poses are confirmed the same way; two motors beat the one-motor body on the same grid."""
    from cr_design.optimize.motor_exhaustive import certify

    settings = dict(population=8, generations=4, min_generations=4, workers=1, polish_starts=1)
    one = optimize(study_problem("plain", TWO, **SMALL), OptimizerConfig.from_settings(**settings), seed=0,
                   progress=False)
    two_problem = study_problem("plain", TWO, motors=2, **SMALL)
    two = optimize(two_problem, OptimizerConfig.from_settings(**settings), seed=0, progress=False)
    assert len(two.design.tendons) == 2 and all(len(p.windings_mm) == 2 for p in two.design.poses)
    best = certify(two_problem)
    assert (best.bodies, best.solves - best.confirmed) == (32, 32 * 25)
    assert best.z_mm2 < 0.5 * one.z_mm2  # a second motor gains
    assert two.z_mm2 <= best.z_mm2 * 1.01


def test_verify_prints_every_motors_winding(tmp_path, capsys):
    """verify's header names each motor's winding of the pose, not only motor 0's."""
    import json

    design = {"schema_version": 1, "segments_mm": [60, 60, 60],
              "tendons": [{"offset_mm": 10.0, "motor": 0}, {"offset_mm": -10.0, "end_disc": 2, "motor": 1}],
              "windings_mm": [12.0, 0.0], "poses": [{"target": "circle", "windings_mm": [12.0, 3.5]}]}
    path = tmp_path / "d.json"
    path.write_text(json.dumps(design))
    main(["verify", str(path), "--pose", "1", "--resolution", "5", "--element-length", "10"])
    assert "winding       12 3.5 mm (one per motor), L = 180 mm" in capsys.readouterr().out


def test_exhaustive_takes_the_problems_point_count(tmp_path):
    """`exhaustive --points M` certifies the problem with M representative points (as optimize
    --points does): another M gives another optimum, and the report records it."""
    import json

    args = ["exhaustive", "--motors", "2", "--target", "circle", "--target", "two-half-circles", "--segments", "2",
            "--d-grid", "60:120:60", "--w-grid", "30:60:30", "--crossings", "none", "--no-progress"]
    z = {}
    for m in (6, 9):
        assert main([*args, "--points", str(m), "--out", str(tmp_path / str(m))]) == 0
        report = json.loads((tmp_path / str(m) / "report.json").read_text())
        assert report["problem"]["points"] == m
        z[m] = report["z_mm2"]
    assert abs(z[6] / z[9] - 1.0) > 0.01
