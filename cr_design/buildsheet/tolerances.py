"""The build sheet's tolerances: which ones matter for this design, and how tight the most important must be.

With an uncertainty (``cr-design build --tolerance ...`` or ``--uncertainty FILE``),
`tolerance_advice` ranks the uncertain parameters (one per ``--tolerance`` key, and mu) by
their total Sobol index of E at the commanded winding
([`cr_design.robustness`][cr_design.robustness]), then finds the loosest tolerance of the first
one that keeps the design's P95 of E within `LIMIT_FACTOR` times its nominal E, the other
tolerances as given: a bisection over that tolerance between 0 and the given value, each step
scored on the same fixed sample of `BISECTION_SAMPLES` robots (common random numbers, so the
steps compare like with like). For mu the tolerance is the half-width of its range around the
nominal mu.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

from cr_design.design import Design
from cr_design.robustness.analysis import Sensitivity
from cr_design.robustness.uncertainty import TOLERANCE_KEYS, FrictionRange, Uncertainty

#: The P95 of E that the design must keep, as a multiple of its nominal E.
LIMIT_FACTOR = 1.5
#: Robots of each bisection step and of the P95 at the given tolerances.
BISECTION_SAMPLES = 32
#: Base points of the ranking's Sobol sample (n_s (G + 2) robots).
RANKING_SAMPLES = 32
#: Bisection steps (the tolerance to 1/64 of the given one).
BISECTION_STEPS = 6


@dataclass(frozen=True)
class ToleranceAdvice:
    """What the build sheet says about the tolerances (module docstring)."""

    ranking: tuple[Sensitivity, ...]
    """Sobol indices per parameter, largest total index first."""
    nominal_E_percent: float | None
    """E of the nominal robot at the commanded winding, %."""
    p95_percent: float | None
    """P95 of E with the tolerances as given, %."""
    parameter: str | None
    """The most important parameter's ``--tolerance`` key (or ``mu``); None without indices."""
    given: float
    """Its tolerance as given (mm, a fraction, or mu's half-width)."""
    needed: float | None
    """The loosest tolerance of it that keeps P95 <= LIMIT_FACTOR x nominal E; None: none does."""
    needed_p95_percent: float | None
    """P95 at ``needed``, %."""
    unit: str
    """The tolerance's unit (``mm``, ``fraction`` or empty for mu)."""
    samples: int = BISECTION_SAMPLES
    ranking_samples: int = RANKING_SAMPLES
    note: str = ""

    @property
    def limit_percent(self) -> float | None:
        """LIMIT_FACTOR x the nominal E, %."""
        return None if self.nominal_E_percent is None else LIMIT_FACTOR * self.nominal_E_percent


def _tolerance(uncertainty: Uncertainty, key: str) -> float:
    if key == "mu":
        f = uncertainty.friction
        return 0.0 if f is None else max(f.high - f.centre, f.centre - f.low)
    return float(getattr(uncertainty.tolerances, TOLERANCE_KEYS[key][0]))


def _with(uncertainty: Uncertainty, key: str, value: float) -> Uncertainty:
    if key == "mu":
        c = uncertainty.friction.centre
        return replace(uncertainty, friction=FrictionRange(max(0.0, c - value), min(1.0, c + value), c,
                                                           uncertainty.friction.source))
    return replace(uncertainty, tolerances=replace(uncertainty.tolerances, **{TOLERANCE_KEYS[key][0]: value}))


def tolerance_advice(design: Design, target: Any, uncertainty: Uncertainty, seed: int = 0,
                     model: Any = None) -> ToleranceAdvice:
    """Rank the tolerances of ``design`` and bisect the most important one (module docstring)."""
    from cr_design.models import get_model
    from cr_design.robustness.run import robustness

    model = model if model is not None else get_model("reduced")

    def p95(unc: Uncertainty, n_s: int = 0):
        rep = robustness(design, target, unc, BISECTION_SAMPLES, None, seed, model=model, sensitivity_samples=n_s)
        return rep, rep.statistics.p95

    report, given_p95 = p95(uncertainty, RANKING_SAMPLES)
    ranking = tuple(sorted((s for s in report.sensitivities if s.total_order is not None),
                           key=lambda s: -(s.total_order or 0.0)))
    nominal = report.nominal_E_percent
    if not ranking or nominal is None or given_p95 is None:
        return ToleranceAdvice(ranking, nominal, given_p95, None, 0.0, None, None, "",
                               note=report.sensitivity_note or "the nominal robot did not converge")
    key = ranking[0].name
    given, limit = _tolerance(uncertainty, key), LIMIT_FACTOR * nominal
    unit = "" if key == "mu" else TOLERANCE_KEYS[key][2]
    if given_p95 <= limit:
        return ToleranceAdvice(ranking, nominal, given_p95, key, given, given, given_p95, unit,
                               note="the tolerances as given keep P95 within the limit")
    _, at_zero = p95(_with(uncertainty, key, 0.0))
    if at_zero is None or at_zero > limit:
        return ToleranceAdvice(ranking, nominal, given_p95, key, given, None, at_zero, unit,
                               note=f"even an exact {key} leaves P95 above the limit: tighten the others too")
    lo, hi, lo_p95 = 0.0, given, at_zero
    for _ in range(BISECTION_STEPS):
        mid = 0.5 * (lo + hi)
        _, value = p95(_with(uncertainty, key, mid))
        if value is not None and value <= limit:
            lo, lo_p95 = mid, value
        else:
            hi = mid
    return ToleranceAdvice(ranking, nominal, given_p95, key, given, lo, lo_p95, unit)


def markdown(advice: ToleranceAdvice, source: str) -> list[str]:
    """The sheet's section "Tolerances that matter" (Markdown lines)."""
    a = advice
    lines = ["", "## Tolerances that matter", "",
             f"From {source}, at the commanded winding: the Sobol indices of E on {a.ranking_samples} x "
             f"{len(a.ranking) + 2} robots as built, largest first (total: with all interactions).", ""]
    if not a.ranking:
        return lines + [f"No ranking: {a.note}."]
    lines += ["| parameter | first-order index | total index |", "|---|---:|---:|"]
    lines += [f"| {s.name} | {s.first_order:.3f} | {s.total_order:.3f} |" for s in a.ranking]
    fmt = (lambda v: f"+-{v:.3g} {a.unit}".rstrip()) if a.unit != "fraction" else (lambda v: f"+-{100 * v:.3g} %")
    lines += ["", f"Nominal E = {a.nominal_E_percent:.3f} %; the limit on P95 is {LIMIT_FACTOR:g} x that = "
              f"{a.limit_percent:.3f} %. With the tolerances as given, P95 = {a.p95_percent:.3f} % "
              f"({a.samples} robots)."]
    if a.needed is None:
        lines.append(f"Most important: {a.parameter} (given {fmt(a.given)}): {a.note}.")
    elif a.needed == a.given:
        lines.append(f"Most important: {a.parameter}; {fmt(a.given)} as given is enough.")
    else:
        lines.append(f"Most important: {a.parameter}: hold it to {fmt(a.needed)} (given {fmt(a.given)}; P95 = "
                     f"{a.needed_p95_percent:.3f} % there; a bisection of {BISECTION_STEPS} steps on the same "
                     f"{a.samples} robots, the other tolerances as given).")
    return lines
