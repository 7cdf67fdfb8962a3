"""The result of a robustness analysis: [`RobustnessReport`][cr_design.robustness.report.RobustnessReport], its JSON and its table."""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from cr_design.robustness.analysis import Sensitivity, Statistics
from cr_design.robustness.scenarios import Parameter
from cr_design.robustness.uncertainty import Uncertainty

SCHEMA_VERSION = 1


@dataclass(frozen=True, eq=False)
class RobustnessReport:
    """E of a design on N robots as built, its statistics and its sensitivities."""

    target: str
    """The target spec."""
    points: int
    """M, the representative points of E."""
    uncertainty: Uncertainty
    """What was uncertain."""
    parameters: tuple[Parameter, ...]
    """The uncertain parameters, in the scenarios' column order."""
    samples: int
    """N, the robots of the statistics."""
    seed: int
    """The seed of the scenarios (and of the sensitivity sample and its bootstrap)."""
    method: str
    """How the scenarios were drawn (``sobol``, ``lhs``; ``nominal`` when nothing is uncertain)."""
    retune_span_mm: float | None
    """None: each robot at the commanded winding; else re-wound to its best winding within +- this span."""
    retune_step_mm: float
    """Step of the re-winding's windings, mm."""
    commanded_winding_mm: float
    """The design's winding, mm."""
    nominal_E_percent: float | None
    """E of the nominal robot (re-wound too with ``retune``), %; None if its solve failed."""
    nominal_winding_mm: float | None
    """The nominal robot's winding of that E, mm."""
    statistics: Statistics
    """E over the N robots."""
    E_percent: NDArray[np.float64]
    """E of each robot, shape (N,), %; NaN where it failed."""
    kinds: tuple[str, ...]
    """Each robot's outcome: ``ok`` or its failure kind."""
    winding_mm: NDArray[np.float64]
    """Each robot's winding of its E (the model's w: offset + scale * commanded), mm."""
    sensitivities: tuple[Sensitivity, ...]
    """Sobol indices per group of parameters (empty when nothing is uncertain)."""
    sensitivity_samples: int
    """n_s, the base points of the sensitivity sample (n_s (G + 2) robots; 0: not computed)."""
    sensitivity_note: str
    """What to know about the indices (failures filled in, undefined)."""
    model: str
    """The model and its settings, in words."""
    at_span_edge: int = 0
    """Re-wound robots whose best winding lies at the edge of the span (a wider span may do better)."""
    wall_s: float = 0.0
    """Wall time of the analysis, s."""
    cpu_s: float = 0.0
    """CPU time of the analysis (this process), s."""

    def to_dict(self) -> dict[str, Any]:
        """Every number and the scenario settings, as JSON (``--json``)."""
        st = self.statistics
        return {
            "schema_version": SCHEMA_VERSION, "kind": "robustness", "target": self.target, "points": self.points,
            "model": self.model, "uncertainty": self.uncertainty.to_dict(),
            "parameters": [asdict(p) for p in self.parameters],
            "scenarios": {"samples": self.samples, "seed": self.seed, "method": self.method,
                          "common_random_numbers": True},
            "retune": None if self.retune_span_mm is None else {"span_mm": self.retune_span_mm,
                                                                 "step_mm": self.retune_step_mm,
                                                                 "at_span_edge": self.at_span_edge},
            "commanded_winding_mm": self.commanded_winding_mm,
            "nominal": {"E_percent": self.nominal_E_percent, "winding_mm": self.nominal_winding_mm},
            "statistics": {**asdict(st), "share_beyond_reach": st.share_beyond_reach, "share_failed": st.share_failed,
                           "over": "the converged robots", "intervals": "distribution-free 95 % (order statistics)"},
            "sensitivity": {"samples": self.sensitivity_samples, "method": "scipy.stats.sobol_indices (Saltelli 2010)"
                            ", 95 % BCa bootstrap", "note": self.sensitivity_note,
                            "indices": [asdict(s) for s in self.sensitivities]},
            "robots": {"E_percent": [None if not np.isfinite(v) else float(v) for v in self.E_percent],
                       "outcome": list(self.kinds),
                       "winding_mm": [None if not np.isfinite(v) else float(v) for v in self.winding_mm]},
            "time": {"wall_s": self.wall_s, "cpu_s": self.cpu_s},
        }


def _pct(v: float | None) -> str:
    return "      -" if v is None else f"{v:7.3f}"


def table(report: RobustnessReport) -> str:
    """The terminal summary: the statistics and the indices, one line each."""
    st, r = report.statistics, report
    mode = ("commanded winding" if r.retune_span_mm is None
            else f"re-wound within +-{r.retune_span_mm:g} mm ({r.retune_step_mm:g} mm steps)")
    params = _ranges(r)
    lines = [f"robustness  {r.samples} robots as built ({r.method}, seed {r.seed}), {mode}, target {r.target}, "
             f"M = {r.points}, {r.model}",
             f"uncertain   {params or 'nothing (every robot is the nominal one)'}",
             f"nominal     E = {_pct(r.nominal_E_percent).strip()} % at w = "
             f"{'-' if r.nominal_winding_mm is None else f'{r.nominal_winding_mm:g}'} mm",
             f"converged   {st.converged} of {st.robots} (beyond reach {st.beyond_reach}, failed {st.failed}); "
             "statistics over the converged robots",
             "E (%)        median     P90     P95  CVaR95   worst    mean"]
    lines.append("            " + " ".join(_pct(v) for v in (st.median, st.p90, st.p95, st.cvar95, st.worst, st.mean)))
    if st.median_ci95 is not None:
        lines.append(f"95 % (order statistics)  median {st.median_ci95[0]:.3f}..{st.median_ci95[1]:.3f}, "
                     f"P95 {st.p95_ci95[0]:.3f}..{st.p95_ci95[1]:.3f}")
    if r.retune_span_mm is not None and r.at_span_edge:
        lines.append(f"note        {r.at_span_edge} robots re-wound to the edge of the span")
    if r.sensitivities:
        lines.append(f"sensitivity Sobol indices on {r.sensitivity_samples} x {len(r.sensitivities) + 2} robots "
                     "(95 % bootstrap)")
        lines.append("  parameter   first   (95 %)            total   (95 %)")
        for s in sorted(r.sensitivities, key=lambda s: -(s.total_order or 0.0)):
            lines.append(f"  {s.name:9s} {_idx(s.first_order, s.first_order_ci95)}  {_idx(s.total_order, s.total_order_ci95)}")
    if r.sensitivity_note:
        lines.append(f"note        {r.sensitivity_note}")
    lines.append(f"time        {r.wall_s:.1f} s wall, {r.cpu_s:.1f} s CPU")
    return "\n".join(lines)


def _ranges(report: RobustnessReport) -> str:
    """The uncertain parameters in words: mu's range, then each kind's tolerance."""
    u, out = report.uncertainty, []
    names = {p.kind for p in report.parameters}
    if "mu" in names:
        out.append(f"mu {u.friction.low:g}..{u.friction.high:g}")
    tol = u.tolerances
    for kind, value, unit in (("d", tol.segment_mm, " mm each d_n"), ("R", tol.radius_mm, " mm"),
                              ("E", 100 * tol.modulus_fraction, " %"), ("t", tol.thickness_mm, " mm"),
                              ("mass", 100 * tol.mass_fraction, " %"), ("offset", tol.winding_offset_mm, " mm"),
                              ("scale", 100 * tol.winding_scale_fraction, " %")):
        if kind in names:
            out.append(f"{kind} +-{value:g}{unit}")
    return ", ".join(out)


def _idx(v: float | None, ci: tuple[float, float] | None) -> str:
    if v is None:
        return f"{'-':>7s} {'':17s}"
    c = "" if ci is None else f"{ci[0]:.3f}..{ci[1]:.3f}"
    return f"{v:7.3f} {c:17s}"
