"""Robust optimization's settings and results: what risk of E over robots as built is minimized.

A [`RobustConfig`][cr_design.optimize.robust.RobustConfig] says what is uncertain (an
[`Uncertainty`][cr_design.robustness.uncertainty.Uncertainty]), over how many scenarios the optimizer scores
each candidate (``samples``, the same scenarios for every candidate: common random numbers),
which risk measure of their E it minimizes (`RiskMeasure`: ``mean``, ``pXX``, ``cvar:A``,
``worst``), and whether each robot is re-wound to its own best winding (``retune_mm``). Its
fitness is `cr_design.optimize.robust_fitness.RobustFitness`; the winner is re-scored on a fresh,
larger sample (``fresh_samples``, another seed), and [`RobustSummary`][cr_design.optimize.robust.RobustSummary]
holds both scores (``report.json``'s ``"robust"``).

A robot that fails (no equilibrium at any of its windings) counts with E = `FAILED_E_PERCENT`
in the risk measure (worse than any robot that converged), and is counted apart in the
statistics.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from cr_design.errors import InputError
from cr_design.robustness.uncertainty import Uncertainty

#: The risk measures' forms (``--robust``).
MEASURES = ("mean", "p90", "cvar:0.95", "worst")
#: E of a failed robot in a risk measure, %: that of the failed-solve penalty 4 M L^2 (Eq. 6: 200 %).
FAILED_E_PERCENT = 200.0
#: Scenarios of the fresh re-score, and the offset of its seed from the optimizer's.
FRESH_SAMPLES = 256
FRESH_SEED_OFFSET = 1_000_003


#: Kicks of the polish in a robust run (``polish_patience``) unless given: none, descents only.
#: Plain circle, rigid 3 mm discs, 32 scenarios, 24 x 100 (benchmarks/bench_robust.py), before and
#: after calibration: the GA alone and the GA with the full polish (24 descents, then kicks until 40
#: in a row find nothing) end at the same design; the kicks took 145-200 CPU s of the 223-263 s
#: run, the descents 20 s (the robust landscape is flat before calibration: of 4,000 random
#: designs and 10 descents on P95 directly, none beats the GA's by more than 0.03 points).
ROBUST_POLISH_PATIENCE = 0


def robust_settings(settings: dict[str, Any]) -> dict[str, Any]:
    """The optimizer settings of a robust run (`OptimizerConfig.from_settings`'s names):
    ``settings`` with ``polish_patience`` = `ROBUST_POLISH_PATIENCE` unless it gives one."""
    return {"polish_patience": ROBUST_POLISH_PATIENCE, **settings}


@dataclass(frozen=True)
class RiskMeasure:
    """A risk measure of E over N robots: ``mean``, ``pXX`` (the XX % quantile, linear, as
    ``numpy.quantile``), ``cvar:A`` (the mean of the worst ceil((1 - A) N) robots, at least one:
    the analysis's CVaR) or ``worst``."""

    kind: str
    """``mean``, ``quantile``, ``cvar`` or ``worst``."""
    level: float = 0.0
    """The quantile or the CVaR's level, in (0, 1) (0 for ``mean`` and ``worst``)."""

    def __post_init__(self) -> None:
        if self.kind not in ("mean", "quantile", "cvar", "worst"):
            raise InputError(f"risk measure: kind must be mean, quantile, cvar or worst, got {self.kind!r}")
        if self.kind in ("quantile", "cvar") and not 0.0 < self.level < 1.0:
            raise InputError(f"risk measure: the level must be in (0, 1), got {self.level!r}")

    @classmethod
    def parse(cls, text: str, option: str = "--robust") -> RiskMeasure:
        """``mean``, ``worst``, ``p90`` (any pXX, 0 < XX < 100) or ``cvar:0.95`` (any level in (0, 1))."""
        t = str(text).strip().lower()
        bad = InputError(f"{option}: expected mean, pXX (e.g. p90), cvar:A (e.g. cvar:0.95) or worst, got {text!r}")
        if t in ("mean", "worst"):
            return cls(t)
        try:
            if t.startswith("p"):
                q = float(t[1:])
                if not 0.0 < q < 100.0:
                    raise bad
                return cls("quantile", q / 100.0)
            if t.startswith("cvar:"):
                a = float(t[5:])
                if not 0.0 < a < 1.0:
                    raise bad
                return cls("cvar", a)
        except ValueError:
            raise bad from None
        raise bad

    @property
    def name(self) -> str:
        """The form `parse` reads back (``cvar:0.95``, ``p90``, ``mean``, ``worst``)."""
        if self.kind == "quantile":
            return f"p{100.0 * self.level:g}"
        return f"cvar:{self.level:g}" if self.kind == "cvar" else self.kind

    def __call__(self, e_percent: NDArray[np.float64]) -> float:
        """The measure of E (shape (N,) or (C, N): one value per row), % (NaN: a failed robot,
        counted at `FAILED_E_PERCENT`)."""
        e = np.where(np.isfinite(e_percent), e_percent, FAILED_E_PERCENT)
        return float(self.of_rows(np.atleast_2d(e))[0]) if np.ndim(e) == 1 else self.of_rows(e)

    def of_rows(self, e: NDArray[np.float64]) -> Any:
        """The measure of each row of E, shape (C,) (no NaN)."""
        if self.kind == "mean":
            return e.mean(axis=1)
        if self.kind == "worst":
            return e.max(axis=1)
        if self.kind == "quantile":
            return np.quantile(e, self.level, axis=1)
        k = max(1, math.ceil((1.0 - self.level) * e.shape[1] - 1e-9))
        return np.sort(e, axis=1)[:, -k:].mean(axis=1)


@dataclass(frozen=True)
class RobustConfig:
    """What a robust optimization minimizes (module docstring)."""

    uncertainty: Uncertainty
    """What is uncertain about the robot as built (mu's range, the tolerances)."""
    measure: RiskMeasure = field(default_factory=lambda: RiskMeasure("cvar", 0.95))
    """The risk measure of E over the scenarios that the GA and the polish minimize."""
    samples: int = 32
    """Scenarios each candidate is scored on (the same for every candidate), >= 2."""
    retune_mm: float | None = None
    """None: each robot at the design's winding (mapped by its offset and scale). A span, mm: each
    robot re-wound to its own best commanded winding within +- the span of the design's (steps of
    ``retune_step_mm``, as ``cr-design robustness --retune``); the design keeps its nominal winding."""
    retune_step_mm: float = 0.5
    """The re-winding's step, mm."""
    seed: int = 0
    """The scenarios' seed."""
    method: str = "sobol"
    """``sobol`` or ``lhs`` (`cr_design.robustness.scenarios.METHODS`)."""
    fresh_samples: int = FRESH_SAMPLES
    """Robots of the winner's fresh re-score (0: none)."""
    fresh_seed: int | None = None
    """The fresh re-score's seed; None: ``seed + FRESH_SEED_OFFSET`` (never the optimizer's)."""

    def __post_init__(self) -> None:
        from cr_design.robustness.run import check_settings
        from cr_design.robustness.scenarios import METHODS

        if not isinstance(self.uncertainty, Uncertainty):
            raise InputError(f"uncertainty: expected an Uncertainty, got {type(self.uncertainty).__name__}")
        if isinstance(self.measure, str):
            object.__setattr__(self, "measure", RiskMeasure.parse(self.measure, "measure"))
        if not isinstance(self.measure, RiskMeasure):
            raise InputError(f"measure: expected a RiskMeasure or one of {', '.join(MEASURES)}")
        check_settings(self.samples, 0, self.retune_mm, self.retune_step_mm)
        if self.method not in METHODS:
            raise InputError(f"method: expected one of {', '.join(METHODS)}, got {self.method!r}")
        for name in ("seed", "fresh_samples"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 0:
                raise InputError(f"{name}: expected an integer >= 0, got {v!r}")
        if self.fresh_samples == 1:
            raise InputError("fresh_samples: must be 0 (no re-score) or >= 2, got 1")
        if self.fresh_seed is not None and (isinstance(self.fresh_seed, bool) or not isinstance(self.fresh_seed, int)
                                            or self.fresh_seed < 0 or self.fresh_seed == self.seed):
            raise InputError(f"fresh_seed: an integer >= 0 other than seed = {self.seed}, got {self.fresh_seed!r}")

    @property
    def rescore_seed(self) -> int:
        """The fresh re-score's seed."""
        return self.seed + FRESH_SEED_OFFSET if self.fresh_seed is None else self.fresh_seed

    def to_dict(self) -> dict[str, Any]:
        """JSON form (``report.json``)."""
        return {"measure": self.measure.name, "samples": self.samples, "retune_mm": self.retune_mm,
                "retune_step_mm": self.retune_step_mm, "seed": self.seed, "method": self.method,
                "fresh_samples": self.fresh_samples, "fresh_seed": self.rescore_seed,
                "uncertainty": self.uncertainty.to_dict()}

    @classmethod
    def from_dict(cls, obj: dict[str, Any]) -> RobustConfig:
        """Inverse of `to_dict`."""
        return cls(Uncertainty.from_dict(obj["uncertainty"]), RiskMeasure.parse(obj["measure"], "measure"),
                   int(obj["samples"]), obj["retune_mm"], float(obj["retune_step_mm"]), int(obj["seed"]),
                   str(obj["method"]), int(obj["fresh_samples"]), int(obj["fresh_seed"]))


@dataclass(frozen=True)
class RobustScore:
    """The risk and the statistics of one design's E on one sample of robots as built."""

    samples: int
    """Robots."""
    seed: int
    """The scenarios' seed."""
    risk_percent: float
    """The config's risk measure of E, % (a failed robot at `FAILED_E_PERCENT`)."""
    statistics: dict[str, Any]
    """Median, P90, P95, CVaR95, worst, mean (over the converged robots) and the counts
    ([`cr_design.robustness.analysis.Statistics`][cr_design.robustness.analysis.Statistics] as a dict)."""
    wall_s: float = 0.0
    cpu_s: float = 0.0


@dataclass(frozen=True)
class RobustSummary:
    """A robust run's winner scored in-sample (the optimizer's scenarios) and on a fresh sample."""

    config: RobustConfig
    in_sample: RobustScore
    """On the scenarios the optimizer minimized over (its own luck included)."""
    fresh: RobustScore | None
    """On ``fresh_samples`` new robots (another seed); None when ``fresh_samples`` is 0."""

    def to_dict(self) -> dict[str, Any]:
        """``report.json``'s ``"robust"`` object."""
        from dataclasses import asdict

        return {"config": self.config.to_dict(), "in_sample": asdict(self.in_sample),
                "fresh": None if self.fresh is None else asdict(self.fresh)}

    @classmethod
    def from_dict(cls, obj: dict[str, Any]) -> RobustSummary:
        """Inverse of `to_dict`."""
        fresh = obj.get("fresh")
        return cls(RobustConfig.from_dict(obj["config"]), RobustScore(**obj["in_sample"]),
                   None if fresh is None else RobustScore(**fresh))
