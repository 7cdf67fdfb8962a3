"""Several tendons: the reduced model and the Exudyn model (started from the straight rod) agree.

Ten random two- and three-tendon designs (seeded): N = 6 segments on the 5 mm grid, each tendon on a
random side with a random crossing and end disc, on its own motor or sharing one, wound by a few
mm. Goal (issue 25): the centrelines within 0.15 % of L; the tensions per tendon within 0.5 %.
"""

from __future__ import annotations

import numpy as np
import pytest

from cr_design.design import Design, TendonRoute
from cr_design.models.exudyn.model import ExudynModel
from cr_design.models.reduced import ReducedModel
from cr_design.verify import compare_shapes

TOLERANCE_PERCENT = 0.15


def random_design(seed: int) -> Design:
    """A random two- (even seeds) or three-tendon (odd seeds) design."""
    rng = np.random.default_rng(seed)
    segs = tuple(float(v) for v in rng.choice(np.arange(20.0, 45.0, 5.0), size=6))
    n_tendons = 2 + seed % 2
    motors = [0, 1] if n_tendons == 2 else [0, 1, int(rng.integers(1, 3))]
    tendons = []
    for t in range(n_tendons):
        end = int(rng.integers(3, 7))
        cross = (int(rng.integers(2, end + 1)),) if rng.random() < 0.5 else ()
        side = 1.0 if t == 0 else float(rng.choice([-1.0, 1.0]))
        tendons.append(TendonRoute(side * float(rng.choice([8.0, 10.0])), cross, end, None, motors[t]))
    k = len(set(motors))
    windings = tuple(float(v) for v in rng.uniform(1.0, 6.0, size=k))
    if k == 1:
        return Design(segs, tendons=tuple(tendons), winding_mm=windings[0])
    return Design(segs, tendons=tuple(tendons), windings_mm=windings)


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(10))
def test_reduced_and_exudyn_agree_on_random_several_tendon_designs(seed):
    d = random_design(seed)
    reduced = ReducedModel().solve(d)
    exudyn = ExudynModel(start="straight").solve(d)
    assert reduced.converged, reduced.message
    assert exudyn.converged and exudyn.info["start"] == "straight", exudyn.message
    c = compare_shapes(reduced, exudyn, TOLERANCE_PERCENT)
    assert c.agree, c.verdict
    scale = max(float(np.max(reduced.tensions_N)), 1e-9)
    assert np.max(np.abs(exudyn.tensions_N - reduced.tensions_N)) / scale < 5e-3
    assert np.array_equal(reduced.tensions_N > 1e-6, exudyn.tensions_N > 1e-6)  # the same tendons taut
