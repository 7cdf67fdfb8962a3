"""The design optimizer: a mixed-integer GA over d_n, j and w with reduced-model solves inside.

Problem, config, algorithm and result are separate objects joined by one free function::

    from cr_design.optimize import OptimizerConfig, Termination, optimize, study_problem

    problem = study_problem("plain", "circle")
    result = optimize(problem, OptimizerConfig(termination=Termination(generations=60)), seed=1)
    result.design, result.E_percent

The pipeline ([`cr_design.optimize.optimizer`][cr_design.optimize.optimizer]): a fitness that declares its capabilities, the
GA, the polish (for a fitness with grid-best windings), a termination, a result.

CasADi is imported only when a fitness is evaluated, never at package import.
"""

from __future__ import annotations

from cr_design.optimize.config import (
    VARIANTS,
    FitnessConfig,
    GAConfig,
    OptimizerConfig,
    PolishConfig,
    Termination,
)
from cr_design.optimize.fitness import Capabilities, Fitness, FunctionFitness
from cr_design.optimize.grid import Grid
from cr_design.optimize.optimizer import minimize
from cr_design.optimize.problem import DesignProblem, MultiTargetProblem
from cr_design.optimize.result import OptimizationResult, PoseResult
from cr_design.optimize.run import optimize
from cr_design.optimize.state import Callback, Generation
from cr_design.optimize.studies import STUDIES, Study, study_problem

__all__ = [
    "Callback",
    "Capabilities",
    "DesignProblem",
    "Fitness",
    "FitnessConfig",
    "FunctionFitness",
    "GAConfig",
    "Generation",
    "Grid",
    "MultiTargetProblem",
    "OptimizationResult",
    "OptimizerConfig",
    "PolishConfig",
    "PoseResult",
    "STUDIES",
    "Study",
    "Termination",
    "VARIANTS",
    "minimize",
    "optimize",
    "study_problem",
]
