"""The compiled walk of the batched hysteresis sweeps (`cr_design.models.batch.path_kernel.walk`)
equals the Python walk it replaced (`cr_design.models.reference.hysteresis_walk`) bit for bit:
points, piece and run tensions, statuses, stuck guides and evaluation counts, with friction alone,
under gravity (each run from the rod settled under its weight), with a spring tendon and per-guide
friction factors, thin and rigid discs, reversals and windings past the reach."""

from __future__ import annotations

import numpy as np
import pytest

from cr_design.design import Design
from cr_design.models import ReducedConfig
from cr_design.models.batch.hysteresis import sweep_path
from cr_design.models.reference.hysteresis_walk import sweep_path_python
from tests.test_batch_friction import _with_mu
from tests.test_batch_gravity import _gravity, _heavy
from tests.test_batch_rigid import _rigid
from tests.test_batch_spring import factors_of, spring

LOOP = np.concatenate([np.arange(2.0, 31.0, 4.0), np.arange(26.0, 0.0, -4.0), np.arange(6.0, 19.0, 4.0)])
PLAIN = Design(segments_mm=(45.0, 10.0, 20.0, 50.0, 30.0, 25.0), crossings=(4,))
CROSSED = Design(segments_mm=(25.0, 25.0, 45.0, 35.0, 20.0), crossings=(2, 4))


def _cases():
    """(name, designs, rows, config, keyword arguments) of the paths compared."""
    past = np.concatenate([np.arange(86.0, 104.0, 2.0), np.arange(102.0, 85.0, -2.0)])
    mixed = np.concatenate([LOOP, [0.0], -LOOP[:8], LOOP[:3]])
    two = [_with_mu(PLAIN, 0.2), _with_mu(PLAIN, 0.3)]
    factors = np.stack([np.linspace(0.6, 1.4, len(factors_of(PLAIN))), np.linspace(1.3, 0.7, len(factors_of(PLAIN)))])
    return [
        ("friction", two, np.stack([mixed, mixed[::-1]]), ReducedConfig(), {}),
        ("past the reach", [_with_mu(Design(segments_mm=(50.0, 15.0, 20.0, 25.0, 30.0, 40.0)), 0.2)], past[None],
         ReducedConfig(), {}),
        ("gravity", [_heavy(CROSSED, 0.2), _heavy(CROSSED, 0.3)], np.stack([LOOP, -LOOP[::-1]]), _gravity(-75.0), {}),
        ("gravity, rigid", [_heavy(PLAIN, 0.3, rigid=True)], LOOP[None], _gravity(-90.0), {}),
        ("gravity, unsettled", [_heavy(PLAIN, 0.3, rigid=True)], -LOOP[None], _gravity(-90.0), {}),
        ("spring, factors", two, np.stack([LOOP, -LOOP]), spring(1.0, factors_of(PLAIN, 3)), {}),
        ("spring, rigid", [_rigid(_with_mu(PLAIN, 0.25), 0.25)], -LOOP[None], spring(1.0, factors_of(_rigid(PLAIN), 3)),
         {}),
        ("own k and factors", two, np.stack([LOOP, LOOP[::-1]]), spring(1.0),
         {"tendon_stiffness_N_mm": np.array([0.8, 2.0]), "guide_factors": factors}),
    ]


@pytest.mark.parametrize("case", _cases(), ids=lambda c: c[0])
def test_the_compiled_walk_equals_the_python_walk(case):
    _, designs, rows, config, kw = case
    s = np.linspace(0.0, designs[0].length_mm, 9)
    a, sa = sweep_path(designs, rows, s, "wind", config, **kw)
    b, sb = sweep_path_python(designs, rows, s, "wind", config, **kw)
    c, sc = sweep_path(designs, rows, s, "wind", config, memo_rows=0, **kw)  # each halving solved again
    for x, y in ((a.points_mm, b.points_mm), (a.tension_N, b.tension_N), (a.run_tension_N, b.run_tension_N),
                 (a.status, b.status), (sa, sb), (c.points_mm, b.points_mm), (c.status, b.status),
                 (c.evaluations, b.evaluations)):
        assert x.shape == y.shape and np.array_equal(x, y, equal_nan=True)
    assert np.all(a.evaluations <= b.evaluations)  # the table of halvings: fewer where a step failed
    if case[0] == "gravity, unsettled":  # the antagonist does not settle taut under this weight: no run starts
        assert not a.converged.any() and a.evaluations.sum() > 0
    else:
        assert a.converged.mean() >= 0.4 and a.converged[0, 0]
