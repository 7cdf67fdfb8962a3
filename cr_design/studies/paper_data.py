"""The paper's data: its three studies' labels and tables, its nine published designs
(data/published.json and data/designs/) and the errors it reports for them."""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

from cr_design import io
from cr_design.reading import read_json
from cr_design.design import Design
from cr_design.optimize.studies import STUDIES
from cr_design.setups import Setup

#: The paper's three studies (NOTES.md, [`cr_design.optimize.STUDIES`][cr_design.optimize.STUDIES]): M, the number of
#: representative points, and the largest w of the grid.
STUDY_POINTS = {name: study.points for name, study in STUDIES.items()}
STUDY_W_MAX_MM = {name: study.w_grid.maximum for name, study in STUDIES.items()}
STUDY_LABEL = {"plain": "plain", "penetration-1": "penetration (i)", "penetration-2": "penetration (ii)"}
TABLE_STUDY = {2: "plain", 3: "penetration-1", 4: "penetration-2"}
#: The paper's figure numbers: shapes and bar charts per table.
TABLE_FIGURES = {2: (7, 8), 3: (9, 10), 4: (11, 12)}


@dataclass(frozen=True)
class Published:
    """One published design of the paper (data/published.json) with its design file."""

    key: str
    """Design name (``table2_circle``), also the file stem in data/designs/."""
    target: str
    """Target spec."""
    study: str
    """Study name (``plain``, ``penetration-1``, ``penetration-2``)."""
    table: int
    """The paper's table number."""
    design: Design
    """The paper's design in this project's convention."""
    sim_bound_E_percent: float | None
    """The paper's bound on E in simulation, %."""
    prototype_bound_E_percent: float | None
    """The paper's bound on E on the prototype, %."""

    @property
    def points(self) -> int:
        """M of the study."""
        return STUDY_POINTS[self.study]

    @property
    def label(self) -> str:
        """A short target label for tables and plots."""
        return self.target.replace("inchworm:", "inchworm ")


@lru_cache(maxsize=8)
def published(setup: Setup | None = None) -> tuple[Published, ...]:
    """The nine published designs in the paper's order (under ``setup``: its R and target parameters,
    each design at the paper's winding in the paper's convention)."""
    obj = read_json(io.data_path("published.json"), "published.json")
    out = []
    for rec in obj["designs"]:
        design = io.load_design(io.data_path("designs", f"{rec['design']}.json"))
        target = rec["target"]
        if setup is not None:
            design, target = setup.apply(design), setup.target_spec(target)
        out.append(Published(rec["design"], target, rec["study"], int(rec["table"]), design,
                             rec.get("sim_bound_E_percent"), rec.get("prototype_bound_E_percent")))
    return tuple(out)


def published_for_table(table: int, setup: Setup | None = None) -> tuple[Published, ...]:
    """The published designs of one of the paper's tables (2, 3 or 4), under ``setup`` if given."""
    return tuple(p for p in published(setup) if p.table == table)
