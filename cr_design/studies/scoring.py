"""The error of a design under one of the models, as the studies report it (`evaluate`)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

from cr_design.design import Design
from cr_design.metrics import target_error
from cr_design.shape import Shape


@dataclass(frozen=True)
class ModelScore:
    """A design simulated by one model and scored against a target."""

    shape: Shape | None
    """The [`cr_design.shape.Shape`][cr_design.shape.Shape], or None when the model raised instead of returning one."""
    E_percent: float
    """E (Eq. 6), %; NaN when the solve failed."""
    z_mm2: float
    """z (Eq. 5), mm^2; NaN when the solve failed."""
    message: str = "ok"
    """The solver's message, or the error that the model raised."""

    @property
    def converged(self) -> bool:
        return self.shape is not None and bool(self.shape.converged)


def error_against(shape: Shape | None, target_spec: str, points: int) -> tuple[float, float]:
    """(E %, z mm^2) of a shape against a target with M = ``points``; NaN for a failed solve."""
    from cr_design.targets import make_target

    if shape is None or not shape.converged:
        return math.nan, math.nan
    err = target_error(shape, make_target(target_spec, shape.length_mm), points)
    return err.E_percent, err.z_mm2


@lru_cache(maxsize=256)
def evaluate(design: Design, target_spec: str, points: int, model: str = "reduced") -> ModelScore:
    """Simulate ``design`` with ``model`` (``"reduced"`` or ``"exudyn"``) and score it.

    Memoized: the studies of one run share the (frozen) designs, so each shape is solved once. A
    model that raises (rather than returning a failed Shape) gives a ModelScore without a shape
    whose message names the error, so that one bad solve does not end a whole study.
    """
    from cr_design.models import simulate

    try:
        shape = simulate(design, model=model)
    except Exception as exc:  # noqa: BLE001 - recorded and shown in the report
        return ModelScore(None, math.nan, math.nan, f"{model} model raised {type(exc).__name__}: {exc}")
    e, z = error_against(shape, target_spec, points)
    return ModelScore(shape, e, z, shape.message)
