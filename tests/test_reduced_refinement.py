"""Discretization error of the Hencky chain: second order, and < 0.1 % of L at the default resolution."""

from __future__ import annotations

import numpy as np
import pytest

from cr_design.io import data_path, load_design
from cr_design.models import ReducedConfig, ReducedModel
from cr_design.models.reduced.grid import intervals_per_segment, station_grid


def _shape(d, res):
    sh = ReducedModel(ReducedConfig(resolution_mm=res)).solve(d)
    assert sh.converged, sh.message
    return sh


def _distance(a, b) -> float:
    """Largest distance between two centrelines at the coarser one's stations, mm."""
    coarse, fine = (a, b) if len(a.s_mm) <= len(b.s_mm) else (b, a)
    return float(np.linalg.norm(coarse.xy_mm - fine.point_at(coarse.s_mm), axis=1).max())


@pytest.mark.slow
@pytest.mark.parametrize("name", ["table4_b0606", "table2_lemniscate"])  # the two with the largest error
def test_halving_the_default_resolution_moves_the_centreline_less_than_0p1_percent(name):
    d = load_design(data_path("designs", f"{name}.json"))
    h = ReducedConfig().resolution_mm
    coarse, fine, finer = _shape(d, 2 * h), _shape(d, h), _shape(d, h / 2)
    L = d.length_mm
    assert _distance(fine, finer) < 1e-3 * L
    # Second order: halving the spacing divides the change by about four.
    ratio = _distance(coarse, fine) / _distance(fine, finer)
    assert 3.3 < ratio < 4.7
    assert _distance(fine, finer) < 0.3e-3 * L  # and the default is well inside the bound


@pytest.mark.parametrize("segments", [(50, 15, 20, 25, 30, 40), (5, 5, 90, 80), (12.5, 17.5, 150), (7.3, 3.3, 101.1)])
@pytest.mark.parametrize("crossings", [(), (1,), (2, 3)])
def test_discs_and_crossing_midpoints_are_stations(segments, crossings):
    from cr_design.design import Design

    d = Design(segments_mm=segments, crossings=crossings)
    for res in (1.25, 2.5, 3.0, 7.0):
        g = station_grid(d, res)
        assert np.allclose(g.s_mm[g.disc_index], d.disc_positions_mm, atol=1e-12)
        assert np.allclose(g.s_mm[g.crossing_index], d.crossing_positions_mm, atol=1e-12)
        assert g.spacing_mm.max() <= res + 1e-12 and g.spacing_mm.min() > 0
        on_grid = all(abs(s / 5.0 - round(s / 5.0)) < 1e-12 for s in segments)
        if on_grid and res in (1.25, 2.5):
            assert np.ptp(g.spacing_mm) < 1e-12  # a design on the 5 mm grid gets uniform stations
        assert sum(intervals_per_segment(d.segments_mm, d.crossings, res)) == g.n_intervals
