"""Inferring the paper's setup: the fit's residuals are Eq. 6, and refitting finds the best target."""

from __future__ import annotations

import numpy as np
import pytest

from cr_design import io
from cr_design.setups import Setup
from cr_design.studies.paper_data import published
from cr_design.studies.scoring import evaluate
from cr_design.studies.setup_fit import (
    FREE,
    SetupResiduals,
    fit_setup,
    model_factory,
    published_cases,
    refit_families,
    vector_setup,
)


def test_vector_setup_layout():
    x = np.array([11.0, *[(lo + hi) / 2 for _, _, lo, hi in FREE]])
    s = vector_setup(x)
    assert s.radius_mm == 11.0
    assert s.params("hf") == {k: (lo + hi) / 2 for f, k, lo, hi in FREE if f == "hf"}


def test_fit_errors_are_the_studies_errors():
    """One evaluation at the shipped setup: each E_i of the fit equals simulate + target_error (Eq. 6)."""
    shipped = io.load_setup(io.data_path("setups", "paper_inferred.json"))
    cases = published_cases(published())
    fit = fit_setup(cases, start=shipped, max_nfev=1)
    for p, e in zip(published(fit.setup), fit.E_percent):
        assert e == pytest.approx(evaluate(p.design, p.target, p.points).E_percent, rel=1e-6, abs=1e-9), p.key
    assert fit.objective == pytest.approx(sum(e * e for e in fit.E_percent), rel=1e-9)
    assert len(fit.names) == len(fit.values) == len(fit.sigma) == 1 + len(FREE)
    assert all(s >= 0 for s in fit.sigma)


def test_refit_finds_the_best_circle_turn():
    """At a fixed R the refitted circle turn beats every turn on a 1-degree grid around it; a larger R
    bends the design less at the same winding, so its best turn is smaller."""
    cases = [c for c in published_cases(published()) if c.family == "circle"]
    ev = SetupResiduals(cases, model_factory())
    turns = []
    for radius in (9.0, 11.0):
        st = refit_families(ev, radius, Setup())
        best = st.params("circle")["turn_deg"]
        e_best = ev.errors(st)[0]
        for turn in np.arange(round(best) - 5, round(best) + 6):
            other = Setup.create("g", radius, {"circle": {"turn_deg": float(turn)}})
            assert ev.errors(other)[0] >= e_best - 1e-6
        turns.append(best)
    assert turns[0] > turns[1] + 10.0


def test_stop_reason_is_words_for_every_least_squares_status():
    """The report says why the fit stopped in words, never scipy's raw message; an unknown code is named."""
    from cr_design.studies.setup_fit import stop_reason

    for status in (-1, 0, 1, 2, 3, 4):
        assert "status" not in stop_reason(status) and stop_reason(status)
    assert stop_reason(0).startswith("the fit stopped")
    assert stop_reason(2).startswith("converged")
    assert "status 7" in stop_reason(7)
