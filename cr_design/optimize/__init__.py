"""The design optimizer: a mixed-integer GA over d_n, j and w with reduced-model solves inside.

Problem, config, algorithm and result are separate objects joined by one free function::

    from cr_design.optimize import OptimizerConfig, optimize, study_problem

    problem = study_problem("plain", "circle")
    result = optimize(problem, OptimizerConfig(generations=60), seed=1)
    result.design, result.E_percent

CasADi is imported only when a fitness is evaluated, never at package import.
"""

from __future__ import annotations

from cr_design.optimize.config import VARIANTS, OptimizerConfig
from cr_design.optimize.optimizer import Callback, Generation, minimize
from cr_design.optimize.problem import DesignProblem, Grid, MultiTargetProblem
from cr_design.optimize.result import OptimizationResult, PoseResult
from cr_design.optimize.run import optimize
from cr_design.optimize.studies import STUDIES, Study, study_problem

__all__ = [
    "Callback",
    "DesignProblem",
    "Generation",
    "Grid",
    "MultiTargetProblem",
    "OptimizationResult",
    "OptimizerConfig",
    "PoseResult",
    "STUDIES",
    "Study",
    "VARIANTS",
    "minimize",
    "optimize",
    "study_problem",
]
