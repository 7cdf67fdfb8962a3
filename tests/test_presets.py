"""The reproduction's run presets: a quick run is deterministic (no wall-time budget anywhere)."""

from __future__ import annotations

import pytest

from cr_design.studies.presets import Purpose, Settings


@pytest.mark.parametrize("purpose", list(Purpose))
def test_a_quick_run_stops_on_its_generation_cap_not_on_wall_time(purpose):
    cfg = Settings(quick=True).optimizer_config(purpose)
    assert cfg.termination.budget_s is None
    assert cfg.termination.generations <= 12


@pytest.mark.parametrize("purpose", list(Purpose))
def test_a_full_run_keeps_its_wall_time_cap(purpose):
    assert Settings(quick=False).optimizer_config(purpose).termination.budget_s > 0


def test_a_purpose_must_be_a_purpose():
    with pytest.raises(TypeError, match="purpose"):
        Settings(quick=True).optimizer_config("table")
