"""The one set of value checks behind every validated dataclass (designs, problems, configs).

Each check returns the value in its plain Python type or raises
[`InputError`][cr_design.errors.InputError] with a message that names the field and what is allowed:
``"rod.diameter_mm: must be > 0, got -1"``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from numbers import Integral, Real

from cr_design.errors import InputError


def number(name: str, value: object) -> float:
    """A finite real number (not a bool)."""
    if isinstance(value, bool) or not isinstance(value, Real):
        raise InputError(f"{name}: expected a number, got {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise InputError(f"{name}: must be finite, got {value!r}")
    return value


def above(name: str, value: object, low: float, strict: bool = True) -> float:
    """A finite number > ``low`` (``strict``) or >= ``low``."""
    value = number(name, value)
    if value <= low if strict else value < low:
        raise InputError(f"{name}: must be {'>' if strict else '>='} {low:g}, got {value:g}")
    return value


def positive(name: str, value: object) -> float:
    """A finite number > 0."""
    return above(name, value, 0.0)


def non_negative(name: str, value: object) -> float:
    """A finite number >= 0."""
    return above(name, value, 0.0, strict=False)


def integer(name: str, value: object, low: int) -> int:
    """An integer >= ``low`` (not a bool)."""
    if isinstance(value, bool) or not isinstance(value, Integral) or int(value) < low:
        raise InputError(f"{name}: expected an integer >= {low}, got {value!r}")
    return int(value)


def flag(name: str, value: object) -> bool:
    """A bool."""
    if not isinstance(value, bool):
        raise InputError(f"{name}: expected true or false, got {value!r}")
    return value


def choice(name: str, value: object, allowed: Sequence[str]) -> str:
    """One of ``allowed``."""
    if value not in allowed:
        raise InputError(f"{name}: expected one of {', '.join(allowed)}, got {value!r}")
    return value  # type: ignore[return-value]
