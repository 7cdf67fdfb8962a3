"""Same seed, same result: three small real optimizations end at the designs and errors that the
optimizer gave before it became a pipeline of stages (recorded from the code of commit 99ba453).

Every run is capped by generations (never by wall time), in this process (``workers=1``), so the
results do not depend on the machine's load. The numbers are what the runs printed; E, z and the
winding are compared to 1e-12 relative, the segments and crossings exactly.

Re-pinned counts (designs, E, z and history unchanged): the two polished runs' evaluations and
solves, since from the GA's second generation on and in the polish each candidate is marched up to a
ceiling of the best windings only, the polish kicks with block reversals too, its budget counts
those shorter marches, and it solves its best once more over the whole w grid (plain circle 189 ->
227 evaluations, 23,625 -> 13,569 solves, 37 -> 27 failed; sine 132 -> 133, 9,900 -> 7,913).
"""

from __future__ import annotations

import pytest

from cr_design.optimize import FunctionFitness, OptimizerConfig, optimize, study_problem
from cr_design.optimize.fitness import evaluate_each

#: The single-design (CasADi) fitness, one genome at a time: since the batched solver took over
#: friction, the default fitness no longer runs this path for the friction case, so it is asked for.
SINGLE_DESIGN = FunctionFitness(evaluate_each)

CASES = {
    # the batched w-sweep fitness, then the polish (descents and kicks)
    "plain circle, batched w-sweep, polish": (
        ("plain", "circle", {}),
        dict(population=12, generations=6, min_generations=6, workers=1, polish_starts=4, polish_patience=8),
        dict(segments_mm=(40.0, 5.0, 40.0, 35.0, 5.0, 55.0), crossings=(), winding_mm=38.0,
             E_percent=0.10507998915235699, z_mm2=0.21465267209784394, evaluations=227, solves=13569,
             failed_solves=27, stop_reason="z-threshold", variant="w-sweep",
             history=(0.4897789889242889, 0.34985417324245793, 0.34985417324245793, 0.20784856444157385,
                      0.10507998918006208, 0.10507998918006208)),
    ),
    # a free crossing (j gene), the batched w-sweep fitness and the polish
    "penetration-1 sine, free crossing, polish": (
        ("penetration-1", "sine", {}),
        dict(population=10, generations=5, min_generations=5, workers=1, polish_starts=3, polish_patience=4),
        dict(segments_mm=(30.0, 50.0, 20.0, 50.0, 15.0, 15.0), crossings=(3,), winding_mm=41.84094916610265,
             E_percent=4.855200195522302, z_mm2=687.3877742495702, evaluations=133, solves=7913,
             failed_solves=0, stop_reason="generations", variant="w-sweep",
             history=(7.08960032070509, 6.817409149546931, 6.628312333477986, 6.41124354184236,
                      4.855200195229967)),
    ),
    # friction: the single-design (CasADi) path, w as a gene, no polish
    "plain circle, friction 0.1, w-gene": (
        ("plain", "circle", {"friction_coefficient": 0.1}),
        dict(population=6, generations=3, min_generations=3, workers=1, variant="w-gene"),
        dict(segments_mm=(5.0, 20.0, 5.0, 60.0, 25.0, 65.0), crossings=(), winding_mm=42.0,
             E_percent=4.268550113017058, z_mm2=354.2069101090496, evaluations=14, solves=14,
             failed_solves=0, stop_reason="generations", variant="w-gene",
             history=(14.0918177835843, 5.46756355143391, 4.268550113017058)),
    ),
}


@pytest.mark.parametrize("name", list(CASES))
def test_a_seeded_run_ends_where_it_ended_before(name):
    (study, target, overrides), settings, want = CASES[name]
    problem = study_problem(study, target, **overrides)
    fitness = SINGLE_DESIGN if "friction" in name else None
    r = optimize(problem, OptimizerConfig.from_settings(**settings), seed=0, progress=False, fitness=fitness)
    assert r.design.segments_mm == want["segments_mm"] and r.design.crossings == want["crossings"]
    assert r.design.winding_mm == pytest.approx(want["winding_mm"], rel=1e-12)
    assert r.E_percent == pytest.approx(want["E_percent"], rel=1e-12)
    assert r.z_mm2 == pytest.approx(want["z_mm2"], rel=1e-12)
    assert (r.evaluations, r.solves, r.failed_solves) == (want["evaluations"], want["solves"], want["failed_solves"])
    assert r.stop_reason == want["stop_reason"] and r.config.fitness.variant == want["variant"]
    assert r.history == pytest.approx(want["history"], rel=1e-12)
