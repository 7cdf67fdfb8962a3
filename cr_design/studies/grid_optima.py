"""The certified grid optima of the nine paper problems (data/grid_optima.json) for the tables.

Each entry is the optimum of ``cr-design exhaustive`` over the whole grid of the problem's study
(every segmentation, crossing choice and winding), keyed like data/published.json
(``table4_inchworm_b0606``); the file also holds the command that regenerates an entry. A problem
whose grid has not been enumerated yet has no entry, and the tables show '-' for it.
"""

from __future__ import annotations

import functools

from cr_design.io import data_path
from cr_design.reading import read_json


@functools.lru_cache(maxsize=1)
def grid_optima() -> dict[str, dict]:
    """The entries of data/grid_optima.json by design key (empty if the file is missing)."""
    path = data_path("grid_optima.json")
    if not path.is_file():
        return {}
    return dict(read_json(path, "grid_optima.json")["optima"])


def optimum_E_percent(key: str) -> float | None:
    """E (%) of the grid optimum of the published problem ``key``, or None if not enumerated."""
    entry = grid_optima().get(key)
    return None if entry is None else float(entry["E_percent"])


def gap_percent(E_percent: float | None, key: str) -> float | None:
    """How far E lies above the grid optimum, relative, in percent (None if either is unknown)."""
    opt = optimum_E_percent(key)
    if E_percent is None or opt is None or opt <= 0:
        return None
    return 100.0 * (E_percent - opt) / opt
