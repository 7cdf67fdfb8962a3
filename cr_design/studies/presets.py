"""How thoroughly a reproduction runs (`Settings`) and the optimizer run of each purpose
(`Purpose`): a quick smoke run or the full run under a wall-time cap."""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum
from typing import Any

from cr_design.optimize.config import OptimizerConfig
from cr_design.setups import Setup


class Purpose(Enum):
    """What an optimization run of the studies is for; each has its own budget."""

    TABLE = "table"
    """A design of Tables 2-4 (and the figures and studies that reuse it)."""
    CROSSINGS = "crossings"
    """A design of the two_crossings study (two free crossings; as TABLE, without quick mode's polish)."""
    CONVERGENCE = "convergence"
    """A run of the convergence study."""
    GAIT = "gait"
    """The gait study's one body for three poses (a larger search)."""
    SETUP = "setup"
    """The paper_setup study's rerun of the nine targets under the inferred setup."""
    ROBUST = "robust"
    """The robustness study's friction-aware and robust designs of the nine targets."""
    MULTI = "multi"
    """The multi_tendon study's one body for three targets with 1-3 motors (one seed each)."""


#: The quick tables' polish cap, in multiples of the GA's equilibrium solves (the optimizer's default: 2).
#: After quick mode's 16 x 12 GA (seed 0, 4 starts, patience 24) the polish ends at the grid optimum
#: of 6 of the nine published problems at 5, 8 of 9 at 8 (inchworm b = 0.912 42 % above), 9 of 9 at
#: 12 (14 CPU s for the nine beyond the GA's 3.6 s; 9 of 9 at 20: 23 CPU s).
QUICK_POLISH_SOLVE_FACTOR = 12

#: Wall-time budget of a full run per purpose, s.
FULL_BUDGET_S = {Purpose.TABLE: 75.0, Purpose.CROSSINGS: 75.0, Purpose.CONVERGENCE: 75.0, Purpose.GAIT: 120.0,
                 Purpose.SETUP: 75.0, Purpose.ROBUST: 40.0,
                 Purpose.MULTI: 150.0}


@dataclass(frozen=True)
class Settings:
    """How thoroughly a reproduction runs.

    The optimizer budgets below are per optimization run. Quick mode is a smoke run (a few
    generations of a small population); the full run uses the optimizer's defaults (the paper's
    stop rule) with a wall-time cap, so that the whole reproduction stays under 30 minutes on a
    2-core machine.
    """

    quick: bool = False
    """Smoke run: small population, few generations."""
    workers: int | None = None
    """Worker processes for the optimizer's fitness evaluations (None: its default)."""
    seed: int = 0
    """First seed of every optimization; the full run also uses the next two (best of three)."""
    setup: Setup | None = None
    """R and target parameters of every design and target (None: the defaults of NOTES.md)."""

    @property
    def seeds(self) -> tuple[int, ...]:
        """Seeds of each optimization: best of three in the full run, one in a quick run."""
        return (self.seed,) if self.quick else (self.seed, self.seed + 1, self.seed + 2)

    def optimizer_config(self, purpose: Purpose = Purpose.TABLE) -> OptimizerConfig:
        """The optimizer's settings for a run of ``purpose``."""
        if not isinstance(purpose, Purpose):
            raise TypeError(f"purpose: expected a Purpose, got {purpose!r}")
        if self.quick and purpose is Purpose.SETUP:
            # the paper_setup study's rerun of nine targets: a smaller smoke run still
            kw: dict[str, Any] = {"population": 8, "generations": 3, "workers": 1, "polish_starts": 0,
                                  "variant": "w-gene"}
        elif self.quick and purpose is Purpose.ROBUST:
            # the robustness study's two runs for each of nine targets (a robust candidate costs its
            # scenarios' re-windings): a small smoke run, capped by generations only
            kw = {"population": 8, "generations": 4, "workers": 1, "polish_starts": 0}
        elif self.quick and purpose is Purpose.MULTI:
            # several motors solve one design at a time (no batched solver; about 1 s a solve and a few
            # seconds per new body): a smaller smoke run, capped by generations only, without the
            # windings' search after the GA
            kw = {"population": 4, "generations": 2, "min_generations": 2, "workers": 1, "polish_starts": 0}
        elif self.quick:
            # a smoke run: a small population for a few generations, in this process (no pool
            # start-up); it stops on the generation cap alone, never on wall time, so that a quick
            # run writes the same tables on a busy machine as on an idle one
            kw = {"population": 16, "generations": 12, "workers": 1, "polish_starts": 0}
            if purpose is Purpose.TABLE:
                # then the polish (descents from the 4 best designs, kicks until 24 in a row find
                # nothing better): its cap is QUICK_POLISH_SOLVE_FACTOR times the GA's solves, as
                # 2 leaves too few after so short a GA to reach the grid optima
                kw.update(polish_starts=4, polish_patience=24, polish_solve_factor=QUICK_POLISH_SOLVE_FACTOR)
        else:
            kw = {"budget_s": FULL_BUDGET_S[purpose]}
        if self.workers is not None:
            kw["workers"] = self.workers
        return OptimizerConfig.from_settings(**kw)

    def to_dict(self) -> dict[str, Any]:
        return {"quick": self.quick, "seed": self.seed,
                "setup": None if self.setup is None else self.setup.to_dict()}
