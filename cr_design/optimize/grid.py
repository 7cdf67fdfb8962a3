"""A uniform grid of values (segment lengths, windings) on which the optimizer searches."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from cr_design.errors import InputError
from cr_design.validate import number


@dataclass(frozen=True)
class Grid:
    """A uniform grid ``minimum, minimum + step, ..., maximum`` (mm)."""

    minimum: float
    """Smallest value, mm (> 0)."""
    maximum: float
    """Largest value, mm (>= minimum, on the grid)."""
    step: float
    """Spacing, mm (> 0)."""
    name: str = "grid"
    """Field name used in error messages (``d_grid``, ``w_grid``)."""

    def __post_init__(self) -> None:
        lo = number(f"{self.name}.minimum", self.minimum)
        hi = number(f"{self.name}.maximum", self.maximum)
        st = number(f"{self.name}.step", self.step)
        if lo <= 0:
            raise InputError(f"{self.name}: minimum must be > 0 mm, got {lo:g}")
        if st <= 0:
            raise InputError(f"{self.name}: step must be > 0 mm, got {st:g}")
        if hi < lo:
            raise InputError(f"{self.name}: maximum {hi:g} must be >= minimum {lo:g}")
        k = (hi - lo) / st
        if abs(k - round(k)) > 1e-6:
            raise InputError(f"{self.name}: (maximum - minimum) / step must be an integer, got {lo:g}..{hi:g}/{st:g}")
        object.__setattr__(self, "minimum", lo)
        object.__setattr__(self, "maximum", hi)
        object.__setattr__(self, "step", st)

    @property
    def size(self) -> int:
        """Number of grid values."""
        return int(round((self.maximum - self.minimum) / self.step)) + 1

    @property
    def values(self) -> NDArray[np.float64]:
        """All grid values, shape (size,), mm."""
        return self.minimum + self.step * np.arange(self.size, dtype=float)

    def value(self, index: int) -> float:
        """The grid value at ``index`` (0-based), mm."""
        return float(self.minimum + self.step * int(index))

    def index_of(self, value: float) -> int:
        """The index of a value on the grid; InputError if it is off the grid."""
        k = (float(value) - self.minimum) / self.step
        if abs(k - round(k)) > 1e-6 or not 0 <= round(k) < self.size:
            raise InputError(f"{self.name}: {value:g} is not on the grid {self}")
        return int(round(k))

    def __str__(self) -> str:
        return f"{self.minimum:g}..{self.maximum:g}/{self.step:g}"

    def to_dict(self) -> dict[str, float]:
        """JSON form: ``{"min", "max", "step"}``."""
        return {"min": self.minimum, "max": self.maximum, "step": self.step}

    @classmethod
    def from_dict(cls, obj: dict, name: str) -> Grid:
        """Inverse of [`to_dict`][cr_design.optimize.grid.Grid.to_dict]."""
        try:
            return cls(obj["min"], obj["max"], obj["step"], name=name)
        except (KeyError, TypeError):
            raise InputError(f"{name}: expected {{min, max, step}}, got {obj!r}") from None
