"""Robots as built: the uncertainty model, its scenarios, and how E spreads over them.

- [`uncertainty`][cr_design.robustness.uncertainty]: what is uncertain (the friction's range, the
  build tolerances) and its file;
- [`scenarios`][cr_design.robustness.scenarios]: seeded QMC scenarios and the as-built designs;
- [`evaluation`][cr_design.robustness.evaluation]: E of a list of as-built designs (the one place
  that solves; batched where the batched solver covers the robots);
- [`analysis`][cr_design.robustness.analysis]: statistics and Sobol indices;
- [`run`][cr_design.robustness.run]: the analysis of one design (``cr-design robustness``,
  ``cr.robustness_report``), [`report`][cr_design.robustness.report]: its result.

Importing this package imports neither scipy nor CasADi.
"""

from __future__ import annotations

from cr_design.robustness.report import RobustnessReport
from cr_design.robustness.run import robustness
from cr_design.robustness.uncertainty import FrictionRange, Tolerances, Uncertainty

__all__ = ["FrictionRange", "RobustnessReport", "Tolerances", "Uncertainty", "robustness"]
