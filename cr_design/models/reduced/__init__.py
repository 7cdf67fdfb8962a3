"""The reduced spring model: the Hencky bar chain of rod, discs and tendon, in CasADi, solved by
shooting Newton (the fast path) or IPOPT.

The chain, in the order that a solve runs through it: `grid` (stations) and
`kinematics` (plain physics kernels); `topology` (the NLP's structure and parameter
vector) -> `symbols` (CasADi expressions) -> `lifted` (the sparse NLP for IPOPT) and
`shooting` (the condensed Newton system) -> `compiled` (the functions of one topology,
cached) -> `problem` (one prepared design, a solver state) -> `solvers`,
`continuation`, `reach` -> `assemble` (the Shape of a state) and `outcome`
(why a solve failed) -> `model` (`ReducedModel`). With friction: `friction`
(one tension per tendon piece) -> `hysteresis` (slip branches, sweeps with stick).
"""

from __future__ import annotations

from cr_design.models.reduced.config import ReducedConfig
from cr_design.models.reduced.model import ReducedModel

__all__ = ["ReducedConfig", "ReducedModel"]
