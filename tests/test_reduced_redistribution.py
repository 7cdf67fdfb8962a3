"""The paper's tension redistribution (Eqs. 3-4) converges to the reduced model's equilibrium."""

from __future__ import annotations

import numpy as np
import pytest

from cr_design.design import Design
from cr_design.errors import InputError
from cr_design.models import ReducedConfig, ReducedModel
from cr_design.models.reference.redistribution import redistribute, segment_rest_lengths_mm


@pytest.mark.parametrize(("segments", "crossings", "w"), [((40, 30, 50, 20), (), 15.0), ((40, 30, 50, 20), (2,), 10.0)])
def test_redistribution_converges_to_equal_tensions_and_the_nlp_shape(segments, crossings, w):
    d = Design(segments_mm=segments, crossings=crossings, winding_mm=w)
    k = 20.0
    r = redistribute(d, stiffness_N_mm=k, resolution_mm=5.0, tol_N=1e-7)
    assert r.converged and r.iterations > 10  # the start L_n(0) is not the equilibrium
    spread0 = np.ptp(r.history_N[0])
    assert spread0 > 1e-3 and np.ptp(r.tension_N) < 2e-7
    assert r.natural_mm.sum() == pytest.approx(d.tendon_length_mm - w, abs=1e-9)  # length is only moved
    # N springs k in series = one tendon of stiffness k / N in the frictionless NLP.
    ref = ReducedModel(ReducedConfig(resolution_mm=5.0, tendon="spring", tendon_stiffness_N_mm=k / len(segments),
                                     antagonist=False)).solve(d)
    assert ref.converged
    assert r.tension_N.mean() == pytest.approx(ref.tension_N, rel=1e-5)
    assert np.abs(r.xy_mm - ref.xy_mm).max() < 1e-4 * d.length_mm


def test_redistribution_starts_from_the_scaled_rest_lengths():
    d = Design(segments_mm=(40, 30, 50, 20), crossings=(2,), winding_mm=10.0)
    rest = segment_rest_lengths_mm(d)
    assert rest.sum() == pytest.approx(d.tendon_length_mm)
    assert rest[1] == pytest.approx(np.hypot(30.0, 20.0))
    r = redistribute(d, resolution_mm=5.0, max_iter=0)
    assert not r.converged and r.iterations == 0
    assert np.allclose(r.natural_mm, (1 - 10.0 / d.tendon_length_mm) * rest)


def test_redistribution_needs_a_winding():
    with pytest.raises(InputError, match="winding_mm"):
        redistribute(Design(segments_mm=(40, 30)))
