"""The one mesher (cr_design.models.discretization): its geometry, and that both models mesh with it.

The stations are checked against the design itself (cumulative d_n, crossing midpoints, disc
faces at s_n +- t/2), not against the mesher's own parameters.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from cr_design.design import Design, Discs
from cr_design.errors import InputError
from cr_design.models.discretization import divisions, stations
from cr_design.models.exudyn.build import make_mesh
from cr_design.models.exudyn.rigid import rigid_mesh
from cr_design.models.reduced.grid import station_grid


@st.composite
def designs(draw):
    n = draw(st.integers(1, 9))
    segments = tuple(draw(st.lists(st.integers(1, 18), min_size=n, max_size=n)))
    crossings = tuple(sorted(draw(st.lists(st.integers(1, n), max_size=min(3, n), unique=True))))
    rigid = draw(st.booleans())
    return Design(segments_mm=tuple(5.0 * s + 1.0 for s in segments), crossings=crossings,
                  discs=Discs(thickness_mm=3.0, rigid=rigid))


@settings(max_examples=60, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(designs(), st.sampled_from([1.25, 2.5, 4.0, 7.0]), st.sampled_from([1, 2]))
def test_stations_sit_where_the_design_says(d, h, minimum):
    st_ = stations(d, h, minimum=minimum)
    s = st_.s_mm
    edges = np.concatenate([[0.0], np.cumsum(d.segments_mm)])
    assert np.all(np.diff(s) > 0) and s[0] == 0.0 and s[-1] == d.length_mm
    np.testing.assert_allclose(s[st_.disc_index], edges, atol=1e-12)
    mids = [0.5 * (edges[j - 1] + edges[j]) for j in d.crossings]
    np.testing.assert_allclose(s[st_.crossing_index], mids, atol=1e-12)
    t = d.discs.thickness_mm if d.discs.rigid else 0.0
    free = np.diff(edges) - t
    assert all(m >= minimum and (m % 2 == 0 if n in d.crossings else True)
               for n, m in enumerate(st_.per_segment, start=1))
    for n, m in enumerate(st_.per_segment):  # equal intervals of at most h in each free part
        assert free[n] / m <= h + 1e-9
        np.testing.assert_allclose(np.diff(s)[sum(st_.per_segment[:n]) + (2 * n + 1 if d.discs.rigid else 0):][:m], free[n] / m)
    if d.discs.rigid:
        faces = [0.5 * t] + [e + sgn * 0.5 * t for e in edges[1:-1] for sgn in (-1.0, 1.0)] + [d.length_mm - 0.5 * t]
        np.testing.assert_allclose(s[st_.face_index], faces, atol=1e-12)
        spans = np.diff(s)[st_.rigid_intervals]
        np.testing.assert_allclose(spans, 0.5 * t, atol=1e-12)
    else:
        assert st_.face_index is None and len(st_.rigid_intervals) == 0


@settings(max_examples=30, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(designs(), st.sampled_from([2.5, 5.0]))
def test_both_models_mesh_with_it(d, h):
    grid = station_grid(d, h)
    ref = stations(d, h, minimum=1)
    np.testing.assert_array_equal(grid.s_mm, ref.s_mm)
    np.testing.assert_array_equal(grid.guides, ref.face_index if d.discs.rigid else ref.disc_index)
    mesh = rigid_mesh(d, h) if d.discs.rigid else make_mesh(d, h)
    exu = stations(d, h, minimum=2)
    np.testing.assert_array_equal(mesh.s_mm, exu.s_mm)
    assert mesh.disc_nodes == tuple(exu.disc_index) and mesh.crossing_nodes == tuple(exu.crossing_index)
    assert mesh.rigid_elements == tuple(exu.rigid_intervals)


def test_a_fixed_count_is_even_in_a_crossing_segment():
    assert divisions((10.0, 10.0, 10.0), (2,), 1.0, fixed=3) == (3, 4, 3)
    assert divisions((10.0, 1.0), (2,), 5.0, minimum=1) == (2, 2)


@pytest.mark.parametrize("h", [0.0, -1.0, float("nan"), float("inf")])
def test_a_bad_spacing_is_refused(h):
    with pytest.raises(InputError, match="resolution_mm"):
        stations(Design(segments_mm=(10.0, 10.0)), h)


def test_rigid_discs_need_a_free_part():
    with pytest.raises(InputError, match="segments_mm: with discs.rigid"):
        stations(Design(segments_mm=(10.0, 3.0), discs=Discs(thickness_mm=3.0, rigid=True)), 1.0)
