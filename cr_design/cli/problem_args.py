"""The options that state a design problem, shared by ``cr-design optimize`` and ``exhaustive``:
the grids, the crossings, friction, and the run folder they write."""

from __future__ import annotations

import argparse
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

from cr_design.errors import InputError

if TYPE_CHECKING:
    from cr_design.optimize.grid import Grid

CROSSINGS_HELP = ("auto, none, free, free:K (K crossings placed by the optimizer), upto:K (at most K) "
                  "or indices like 2,4")


def grid(option: str) -> Callable[[str], Grid]:
    """An argparse type for ``option`` (``--d-grid``): ``MIN:MAX:STEP`` (or ``MIN:MAX/STEP``) in mm,
    a [`Grid`][cr_design.optimize.grid.Grid] named after the option (``d_grid``)."""

    def parse(text: str) -> Grid:
        from cr_design.optimize.grid import Grid

        parts = text.replace("/", ":").split(":")
        try:
            lo, hi, st = (float(p) for p in parts)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{option} must be MIN:MAX:STEP in mm, got {text!r}") from None
        try:
            return Grid(lo, hi, st, name=option.lstrip("-").replace("-", "_"))
        except InputError as exc:
            raise argparse.ArgumentTypeError(str(exc)) from None

    return parse


def crossings(text: str) -> str | tuple:
    """An argparse type for ``--crossings``: ``auto`` | ``none`` -> that word; ``free`` (one free
    crossing) | ``free:K`` | ``upto:K`` -> ("free", K) or ("upto", K); ``2,4`` -> (2, 4)."""
    t = text.strip().lower()
    if t in ("auto", "none"):
        return t
    if t == "free" or t.startswith("free:") or t.startswith("upto:"):
        try:
            k = int(t.partition(":")[2] or 1)
        except ValueError:
            k = 0
        if k < 1:
            raise argparse.ArgumentTypeError(f"--crossings must be {CROSSINGS_HELP}, got {text!r}")
        return (t.partition(":")[0], k)
    try:
        return tuple(int(v) for v in t.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"--crossings must be {CROSSINGS_HELP}, got {text!r}") from None


def crossing_settings(value: str | tuple) -> dict:
    """The problem settings of a parsed ``--crossings``: ``{}`` for ``auto`` (the study's),
    ``{"crossings": "free", "free_crossings": K}`` for ``free:K``, else ``{"crossings": value}``."""
    if value == "auto":
        return {}
    if isinstance(value, tuple) and value and value[0] in ("free", "upto"):
        return {"crossings": value[0], "free_crossings": value[1]}
    return {"crossings": value}


def check_out(out: Path, force: bool) -> None:
    """``--out``: a folder that does not exist yet, an empty one, or any with ``force``."""
    if out.exists() and not out.is_dir():
        raise InputError(f"--out: {str(out)!r} exists and is not a folder")
    if out.is_dir() and any(out.iterdir()) and not force:
        raise InputError(f"--out: {str(out)!r} exists and is not empty; use --force to overwrite it or --resume to continue")


def friction_coefficient(mu: float) -> float:
    """``--friction`` checked as the tendon's friction coefficient (one line naming the option)."""
    from cr_design.design import Tendon

    try:
        return Tendon(mu).friction_coefficient
    except InputError as exc:
        raise InputError(str(exc).replace("tendon.friction_coefficient", "--friction")) from None

