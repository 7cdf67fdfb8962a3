"""The robustness study (issue 24, item 6) in quick mode: the three designs of a target on the same
robots as built, its table and figure, and the same numbers on a second run (quick mode is capped by
generations, never by wall time).

Cost (this machine, 2 cores shared, Numba's cache warm): about 20-40 s (one target, twice).
"""

from __future__ import annotations

import json

import pytest

from cr_design.studies import robustness as study
from cr_design.studies.paper_data import published


@pytest.fixture
def one_target(monkeypatch):
    circle = tuple(p for p in published() if p.key == "table2_circle")
    monkeypatch.setattr(study, "published", lambda setup=None: circle)


def test_quick_study_is_deterministic_and_complete(tmp_path, one_target):
    a = study.run(tmp_path / "a", quick=True)
    b = study.run(tmp_path / "b", quick=True)
    (table,) = a.tables
    assert [r[1] for r in table.rows] == list(study.KINDS)
    assert all(r[-1] == study.QUICK_ROBOTS for r in table.rows)
    assert table.rows == b.tables[0].rows  # the same designs and the same robots: the same numbers
    for kind in study.KINDS:
        v = a.data["table2_circle"][kind]
        assert 0 < v["median_percent"] <= v["p95_percent"] < 20
    assert (tmp_path / "a" / "figures" / "robustness.png").stat().st_size > 10_000
    summary = json.loads((tmp_path / "a" / "studies" / "robustness.json").read_text())
    assert summary["figures"][0]["key"] == "robustness"
    assert (tmp_path / "a" / "designs" / "robustness_table2_circle_robust.json").is_file()
