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


def test_the_quick_tables_polish_with_a_raised_solve_cap():
    """Quick mode's tables polish after the GA (4 starts, patience 24) with 12x the GA's solves; the
    other quick purposes (the two_crossings study's too) keep no polish, and the optimizer's default cap stays 2."""
    from cr_design.optimize import OptimizerConfig
    from cr_design.studies.presets import QUICK_POLISH_SOLVE_FACTOR

    p = Settings(quick=True).optimizer_config(Purpose.TABLE).polish
    assert (p.starts, p.patience, p.solve_factor) == (4, 24, QUICK_POLISH_SOLVE_FACTOR) == (4, 24, 12)
    assert Settings(quick=True).optimizer_config(Purpose.GAIT).polish.starts == 0
    assert Settings(quick=True).optimizer_config(Purpose.CROSSINGS).polish.starts == 0
    assert OptimizerConfig().polish.solve_factor == 2


@pytest.mark.parametrize("bad", [0, -1, 2.5, True])
def test_a_polish_solve_factor_below_one_is_an_input_error(bad):
    from cr_design.optimize import OptimizerConfig
    from cr_design.errors import InputError

    with pytest.raises(InputError, match="polish_solve_factor: expected an integer >= 1"):
        OptimizerConfig.from_settings(polish_solve_factor=bad)
