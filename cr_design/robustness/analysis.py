"""The statistics of E over robots as built and its sensitivity to each uncertain parameter.

Statistics (`statistics`) are over the robots that converged (a failed robot is counted, by its
kind, and left out; the report says how many): median, P90, P95 (``numpy.quantile``, linear),
CVaR95 (the mean of the worst 5 %, at least one robot), the worst, the mean. The median's, P90's
and P95's sampling error is a distribution-free 95 % interval from the order statistics (the
binomial law of the number of robots below the quantile); for randomized QMC points it is
conservative.

Sensitivities (`sensitivities`): first-order and total Sobol indices of E by
``scipy.stats.sobol_indices`` (the Saltelli 2010 estimator) on a separate Saltelli sample of
n_s base points (a power of 2): matrices A and B from one scrambled Sobol sequence of 2D
dimensions and, per group of parameters, A with that group's columns taken from B, so
n_s (G + 2) robots for G groups. A group is one ``--tolerance`` key (every d_n together is ``d``),
or one parameter each with ``per_segment``. Their 95 % intervals are scipy's BCa bootstrap
(seeded). A failed robot of that sample gets the largest E of the sample's converged robots (a
failure is at least as bad as the worst); their number is reported.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

#: Confidence level of every interval of the report.
CONFIDENCE = 0.95
#: Bootstrap resamples of the Sobol indices' intervals.
BOOTSTRAP_RESAMPLES = 999


@dataclass(frozen=True)
class Statistics:
    """E over N robots as built, % (over the converged ones; None when fewer than one converged)."""

    robots: int
    """N."""
    converged: int
    """Robots with an E."""
    beyond_reach: int
    """Robots past their reach (no equilibrium at the winding)."""
    failed: int
    """Other failures (slack tendon, solver failure)."""
    median: float | None
    p90: float | None
    p95: float | None
    cvar95: float | None
    """Mean of the worst 5 % of E."""
    worst: float | None
    mean: float | None
    median_ci95: tuple[float, float] | None
    """Distribution-free 95 % interval of the median (order statistics)."""
    p90_ci95: tuple[float, float] | None
    p95_ci95: tuple[float, float] | None

    @property
    def share_beyond_reach(self) -> float:
        """Share of robots past the reach."""
        return self.beyond_reach / self.robots

    @property
    def share_failed(self) -> float:
        """Share of robots that failed otherwise."""
        return self.failed / self.robots


def quantile_interval(sorted_e: NDArray[np.float64], p: float, level: float = CONFIDENCE) -> tuple[float, float]:
    """A distribution-free interval of the p-quantile from the sorted sample (coverage >= ``level``).

    The number K of sample values below the true quantile is binomial (n, p); the interval runs
    from the order statistic X_(k_lo) to X_(k_hi + 1) with k_lo, k_hi its (1 - level)/2 and
    (1 + level)/2 quantiles (clamped to the sample).
    """
    from scipy.stats import binom

    n = len(sorted_e)
    a = (1 - level) / 2
    lo = int(binom.ppf(a, n, p)) - 1
    hi = int(binom.ppf(1 - a, n, p))
    return float(sorted_e[max(lo, 0)]), float(sorted_e[min(hi, n - 1)])


def statistics(e_percent: NDArray[np.float64], kinds: tuple[str, ...]) -> Statistics:
    """The `Statistics` of E (shape (N,), NaN where a robot failed) and the robots' outcome kinds."""
    e = np.asarray(e_percent, dtype=float)
    ok = np.sort(e[np.isfinite(e)])
    reach = sum(k == "beyond reach" for k in kinds)
    failed = len(e) - len(ok) - reach
    if len(ok) == 0:
        return Statistics(len(e), 0, reach, failed, *([None] * 9))
    tail = ok[-max(1, math.ceil(0.05 * len(ok))):]
    q = np.quantile(ok, [0.5, 0.9, 0.95])
    return Statistics(len(e), len(ok), reach, failed, float(q[0]), float(q[1]), float(q[2]), float(tail.mean()),
                      float(ok[-1]), float(ok.mean()), quantile_interval(ok, 0.5), quantile_interval(ok, 0.9),
                      quantile_interval(ok, 0.95))


@dataclass(frozen=True)
class Sensitivity:
    """The Sobol indices of E for one group of parameters."""

    name: str
    """The group: a ``--tolerance`` key (``d``, ``R``, ``E``, ...), ``mu``, or one parameter (``d_3``)."""
    parameters: tuple[str, ...]
    """The parameters it holds."""
    first_order: float | None
    """First-order index S_i (share of Var E explained by the group alone); None: undefined."""
    total_order: float | None
    """Total index S_Ti (with all its interactions)."""
    first_order_ci95: tuple[float, float] | None
    total_order_ci95: tuple[float, float] | None


def groups(names: tuple[str, ...], kinds: tuple[str, ...], per_segment: bool = False) -> list[tuple[str, list[int]]]:
    """The parameter groups of the indices: (name, column indices), in the parameters' order."""
    if per_segment:
        return [(n, [i]) for i, n in enumerate(names)]
    out: dict[str, list[int]] = {}
    for i, k in enumerate(kinds):
        out.setdefault(k, []).append(i)
    return list(out.items())


def saltelli_points(n_base: int, dims: int, grouping: list[tuple[str, list[int]]], seed: int
                    ) -> tuple[NDArray[np.float64], NDArray[np.float64], list[NDArray[np.float64]]]:
    """A, B (each (n_base, D)) and, per group, A with the group's columns from B."""
    from cr_design.robustness.scenarios import unit_points

    ab = unit_points(n_base, 2 * dims, seed, "sobol")
    a, b = ab[:, :dims], ab[:, dims:]
    mixed = []
    for _, cols in grouping:
        m = a.copy()
        m[:, cols] = b[:, cols]
        mixed.append(m)
    return a, b, mixed


def sensitivities(f_a: NDArray[np.float64], f_b: NDArray[np.float64], f_ab: NDArray[np.float64],
                  grouping: list[tuple[str, list[int]]], names: tuple[str, ...], seed: int
                  ) -> tuple[tuple[Sensitivity, ...], str]:
    """Sobol indices from E on A (n,), B (n,) and the mixed matrices (G, n); NaN = a failed robot.

    Returns:
        The indices per group and a note (how many failures were filled in, or why the indices
        are undefined).
    """
    from scipy.stats import sobol_indices

    f_a, f_b, f_ab = (np.array(x, dtype=float) for x in (f_a, f_b, f_ab))
    every = np.concatenate([f_a, f_b, f_ab.ravel()])
    finite = every[np.isfinite(every)]
    bad = int(every.size - finite.size)
    members = [tuple(names[i] for i in cols) for _, cols in grouping]
    undefined = tuple(Sensitivity(g, m, None, None, None, None) for (g, _), m in zip(grouping, members))
    if finite.size == 0:
        return undefined, "every robot of the sensitivity sample failed: indices undefined"
    if np.ptp(finite) <= 1e-9 * max(1.0, float(np.abs(finite).max())) and bad == 0:
        return undefined, "E does not vary over the sensitivity sample (variance 0): indices undefined"
    worst = float(finite.max())
    f_a, f_b, f_ab = (np.where(np.isfinite(x), x, worst) for x in (f_a, f_b, f_ab))
    # one group: scipy squeezes its indices to a scalar and then fails to index it; the group twice
    # gives the same estimator per copy
    mixed = f_ab if len(grouping) > 1 else np.vstack([f_ab, f_ab])
    res = sobol_indices(func={"f_A": f_a[None, :], "f_B": f_b[None, :], "f_AB": mixed[:, None, :]}, n=len(f_a))
    first, total = np.atleast_1d(res.first_order), np.atleast_1d(res.total_order)
    lo1 = hi1 = lot = hit = [None] * len(grouping)
    state = np.random.get_state()
    try:  # scipy's bootstrap of the indices takes numpy's global generator: seed it, then restore it
        np.random.seed(seed)
        with warnings.catch_warnings(), np.errstate(all="ignore"):
            warnings.simplefilter("ignore")
            boot = res.bootstrap(confidence_level=CONFIDENCE, n_resamples=BOOTSTRAP_RESAMPLES)
        lo1, hi1 = (np.atleast_1d(v) for v in boot.first_order.confidence_interval)
        lot, hit = (np.atleast_1d(v) for v in boot.total_order.confidence_interval)
    except (ValueError, FloatingPointError):  # a degenerate bootstrap distribution: no interval
        pass
    finally:
        np.random.set_state(state)

    def ci(lo, hi, k):
        return None if lo[k] is None or not (math.isfinite(lo[k]) and math.isfinite(hi[k])) else (float(lo[k]), float(hi[k]))

    out = tuple(Sensitivity(g, m, float(first[k]), float(total[k]), ci(lo1, hi1, k), ci(lot, hit, k))
                for k, ((g, _), m) in enumerate(zip(grouping, members)))
    note = f"{bad} failed robots of the sensitivity sample counted at its worst E ({worst:.3f} %)" if bad else ""
    return out, note
