"""Several tendons: the condensed Newton path (several_shooting) solves the full system's equations.

Seeded random two- and three-tendon designs, each solved by the condensed path (the default first
path of `several_solve.solve`) and by the full Newton on all chain variables (``condensed=False``,
the independent reference): frictionless, with friction winding and releasing, tendons ending
mid-rod, slack tendons and gravity. Both at tol 1e-12, so that the comparison sees the equations,
not the tolerance: the centrelines within 1e-9 mm, every piece's tension within 1e-9 of the
largest. (Tendons that share a motor start on one side: one motor winding tendons on both sides
compresses the rod, which may then have several equilibria, and which one a cold solve finds
depends on how it is continued.)
"""

from __future__ import annotations

import numpy as np
import pytest

from cr_design.design import Design, TendonRoute
from cr_design.models.reduced import ReducedConfig, several, several_solve
from cr_design.models.reduced.several_shooting import build, condensed_topology, z_of

XY_MM = 1e-9
TENSION_REL = 1e-9

#: (seed, tendons, what: "plain", "wind" / "release" (friction), "mid" (ending mid-rod), "slack", "gravity")
CASES = [(0, 2, "plain"), (1, 3, "plain"), (2, 2, "wind"), (3, 3, "release"), (4, 2, "mid"), (5, 3, "mid"),
         (6, 2, "slack"), (7, 3, "slack"), (8, 2, "gravity"), (9, 3, "wind")]


def random_case(seed: int, n_tendons: int, what: str) -> tuple[Design, ReducedConfig, str]:
    """A random design of ``n_tendons`` (N = 5 or 6, 20-40 mm segments, R 8 or 10 mm, at most one crossing each)."""
    rng = np.random.default_rng(seed)
    n = int(rng.integers(5, 7))
    segs = tuple(float(v) for v in rng.choice(np.arange(20.0, 45.0, 5.0), size=n))
    motors = list(range(n_tendons)) if n_tendons == 2 or rng.random() < 0.5 else [0, 1, 1]
    tendons = []
    for t in range(n_tendons):
        end = int(rng.integers(2, n)) if what == "mid" or (t > 0 and rng.random() < 0.4) else n
        cross = (int(rng.integers(2, end + 1)),) if rng.random() < 0.5 else ()
        mu = float(rng.uniform(0.05, 0.3)) if what in ("wind", "release") else None
        side = 1.0 if t == 0 else float(rng.choice([-1.0, 1.0]))
        if motors[t] in motors[:t]:  # one motor winding tendons on both sides compresses the rod, which then
            side = float(np.sign(tendons[motors.index(motors[t])].offset_mm))  # may have several equilibria
        tendons.append(TendonRoute(side * float(rng.choice([8.0, 10.0])), cross, end, mu, motors[t]))
    w = rng.uniform(1.5, 5.0, size=max(motors) + 1)
    if what == "slack":
        w[-1] = -float(rng.uniform(0.5, 2.0))  # the last motor unwinds: its tendon goes slack (or is pulled taut)
    cfg = ReducedConfig(resolution_mm=2.5, tol=1e-12, gravity=what == "gravity")
    return Design(segs, tendons=tuple(tendons), windings_mm=tuple(float(v) for v in w)), cfg, \
        "release" if what == "release" else "wind"


def _agree(fast, full) -> None:
    assert fast.converged and full.converged, (fast.message, full.message)
    assert np.abs(fast.xy_mm - full.xy_mm).max() <= XY_MM
    scale = max(float(np.abs(b).max()) for b in full.tendon_piece_tensions_N)
    for a, b in zip(fast.tendon_piece_tensions_N, full.tendon_piece_tensions_N):
        assert np.abs(a - b).max() <= TENSION_REL * scale  # (a taut tendon at 0 N is a slack one)


@pytest.mark.slow
@pytest.mark.parametrize(("seed", "n_tendons", "what"), CASES)
def test_condensed_path_is_the_full_newton_solution(seed, n_tendons, what):
    d, cfg, direction = random_case(seed, n_tendons, what)
    fast = several_solve.solve(d, cfg, direction, {})
    full = several_solve.solve(d, cfg, direction, {}, condensed=False)
    assert fast.info["solver"] == "shooting" and full.info["solver"] == "newton"
    _agree(fast, full)
    if what == "slack":
        assert not all(fast.info["taut"]) or fast.tensions_N.min() > 0.0
    if what in ("wind", "release"):  # the capstan law acts on every taut tendon
        for tens in fast.tendon_piece_tensions_N:
            if tens[0] > 1e-6:
                assert np.all(tens[1:] < tens[:-1]) if direction == "wind" else np.all(tens[1:] > tens[:-1])


@pytest.mark.parametrize(("seed", "n_tendons", "what"), [(0, 2, "plain"), (2, 2, "wind"), (8, 2, "gravity")])
def test_condensed_solution_zeroes_the_full_systems_residual(seed, n_tendons, what):
    """The condensed state, expanded to all chain variables, is a root of `several.system`'s F and vice versa."""
    d, cfg, direction = random_case(seed, n_tendons, what)
    memory: dict = {}
    shape = several_solve.solve(d, cfg, direction, memory)
    assert shape.converged and shape.info["solver"] == "shooting", shape.message
    prep = several.SeveralPrepared(d, cfg, direction)
    p = prep.params(np.array(d.windings_mm), np.array(shape.info["taut"]))
    fn = several.system(prep.topology)
    v = next(iter(memory.values())).v
    assert np.abs(np.asarray(fn["F"](v, p))).max() < 1e-11
    # the other way: the full system's root is a root of the condensed residual
    reference: dict = {}
    several_solve.solve(d, cfg, direction, reference, condensed=False)
    v_full = next(iter(reference.values())).v
    topo = condensed_topology(prep)
    read = fn["read"](v_full, p)
    z = z_of(prep, topo, float(v_full[0]), v_full[prep.topology.n_core:],
             [np.asarray(read[5 + t]) for t in range(len(prep.layout))])
    assert np.abs(build(topo).resid(z, p)).max() < 1e-11


@pytest.mark.slow
def test_a_warm_sweep_is_the_cold_solve():
    """Warm from the last windings (the solver's memory) or cold from the straight rod: the same state."""
    d, cfg, direction = random_case(1, 3, "plain")
    memory: dict = {}
    w = np.array(d.windings_mm)
    for f in (0.25, 0.5, 0.75, 1.0):
        warm = several_solve.solve(d.with_windings(tuple(f * w)), cfg, direction, memory)
        assert warm.converged and warm.info["solver"] == "shooting", warm.message
    cold = several_solve.solve(d, cfg, direction, {})
    full = several_solve.solve(d, cfg, direction, {}, condensed=False)
    _agree(warm, cold)
    _agree(warm, full)
