"""What the reduced model remembers between solves, and how its helpers see it.

`WarmStarts` holds the last solution per topology (frictionless) and per (topology, direction)
(with friction), with the design it belongs to: under loads only a solution of the same design is
a warm start (see `cr_design.models.reduced.model.ReducedModel`). `SolverHost` is the part of the
model that the friction procedure (`cr_design.models.reduced.hysteresis`) and the failure
explanation (`cr_design.models.reduced.outcome`) use: public methods, no private state.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, Protocol

from cr_design.design import Design
from cr_design.models.reduced.config import ReducedConfig
from cr_design.models.reduced.problem import Prepared, SolverState
from cr_design.models.reduced.topology import Topology
from cr_design.shape import Shape


def design_identity(design: Design) -> tuple:
    """What makes two designs the same robot (their winding aside)."""
    return (design.segments_mm, design.crossings, design.rod, design.discs)


class WarmStarts:
    """The last solutions of one model: frictionless per topology, with friction per (topology, direction)."""

    def __init__(self) -> None:
        self._states: dict[Any, Any] = {}
        self._of: dict[Any, tuple] = {}

    def get(self, key: Any, prob: Prepared | None = None, same_design: bool = False) -> Any:
        """The state remembered under ``key``; None if there is none or (``same_design``) it is not
        of ``prob``'s design."""
        state = self._states.get(key)
        if state is not None and same_design and (prob is None or self._of.get(key) != design_identity(prob.design)):
            return None
        return state

    def put(self, key: Any, prob: Prepared, state: Any) -> None:
        """Remember ``state`` of ``prob``'s design under ``key``."""
        self._states[key] = state
        self._of[key] = design_identity(prob.design)


class SolverHost(Protocol):
    """The reduced model as its friction and failure procedures use it."""

    config: ReducedConfig

    def with_config(self, config: ReducedConfig) -> SolverHost:
        """A fresh model of the same kind with other settings."""
        ...

    def solve(self, design: Design, initial: Shape | None = None, *, direction: str = "wind") -> Shape:
        """A design's equilibrium at its winding."""
        ...

    def sweep(self, design: Design, windings_mm: Sequence[float], *, direction: str = "wind") -> list[Shape]:
        """Equilibria along windings, by continuation."""
        ...

    def solve_prepared(self, prob: Prepared, start: SolverState | None, fallback: bool = True,
                       retry_cold: bool = True) -> Shape:
        """The frictionless solve of a prepared design with the configured solvers."""
        ...

    def state_from_shape(self, prob: Prepared, shape: Shape) -> SolverState | None:
        """The solver state of a converged Shape of the same topology, else None."""
        ...

    def remember(self, prob: Prepared, state: SolverState) -> None:
        """Keep ``state`` as the warm start of its topology."""
        ...

    def remembered(self, topology: Topology) -> SolverState | None:
        """The last frictionless solution of ``topology``, if any."""
        ...

    def friction_start(self, prob: Prepared, direction: str) -> Any:
        """The last friction state of ``prob``'s topology on the slip branch ``direction``, if usable."""
        ...

    def remember_friction(self, prob: Prepared, direction: str, state: Any) -> None:
        """Keep a friction state as the warm start of its topology and direction."""
        ...
