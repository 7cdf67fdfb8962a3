"""The procedures of ``cr-design hw`` on the prototype: calibrate the pulley, go home, wind to a design.

Each works on an open [`Controller`][cr_design.hardware.driver.Controller] (or, for a winding, plans
what one will be sent) and returns what happened; every motion goes through
[`move_counts`][cr_design.hardware.motion.move_counts] into the experiment log. The command line
(`cr_design.cli.hw`) parses the options, opens the port, asks the user and prints.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from cr_design.design import Design
from cr_design.hardware.controller import LIM_DEFAULT
from cr_design.hardware.driver import Controller
from cr_design.hardware.limits import WindingLimits, check_winding, counts_range
from cr_design.hardware.motion import MotionResult, move_counts
from cr_design.hardware.pulley import DEFAULT_COUNTS_PER_REV, Calibration, radius_from_measurement

if TYPE_CHECKING:
    from cr_design.calibration import ModelCalibration

#: Most output revolutions a pulley calibration turns.
MAX_CALIBRATION_TURNS = 5.0


def calibrate_pulley(ctl: Controller, turns: float, measure: Callable[[float, int], float], *,
                     counts_per_rev: float = DEFAULT_COUNTS_PER_REV, timeout_s: float = 60.0,
                     log: str | os.PathLike | None = None) -> Calibration:
    """Measure the pulley: turn it, take the tendon length wound in, turn it back.

    The pulley turns ``turns`` output revolutions from where it stands (soft limits one count
    beyond the turn), then ``measure(turned_revolutions, turned_counts)`` gives the tendon length
    wound in during the turn (mm; negative: paid out), from which
    [`radius_from_measurement`][cr_design.hardware.pulley.radius_from_measurement] finds the radius and direction.
    The pulley returns to its start in every case, also when ``measure`` raises or its answer
    is refused. Both motions are logged (``"calibrate"``, ``"calibrate-return"``).

    Args:
        ctl: an open controller.
        turns: output revolutions to turn (positive counts), at most `MAX_CALIBRATION_TURNS`.
        measure: the length wound in, mm, given the revolutions and counts really turned.
        counts_per_rev: encoder counts per output revolution.
        timeout_s: longest time one motion may take, s.
        log: JSONL experiment log, or None.

    Returns:
        The pulley calibration.
    """
    nominal = Calibration(counts_per_output_rev=counts_per_rev)  # for the log's winding in mm only
    turn_counts = int(round(turns * counts_per_rev))
    start = ctl.status().position_counts
    lim = (min(start, start + turn_counts) - 1, max(start, start + turn_counts) + 1)
    res = move_counts(ctl, nominal, start + turn_counts, limits_counts=lim, timeout_s=timeout_s, log=log,
                      record={"command": "calibrate"})
    turned_counts = res.reached_counts - start
    turned = turned_counts / counts_per_rev
    try:
        radius, direction = radius_from_measurement(measure(turned, turned_counts), turned)
    finally:  # the pulley goes back even when the answer is refused
        move_counts(ctl, nominal, start, limits_counts=lim, timeout_s=timeout_s, log=log,
                    record={"command": "calibrate-return"})
    return Calibration(radius, counts_per_rev, direction)


def home(ctl: Controller, calibration: Calibration, *, timeout_s: float = 60.0,
         log: str | os.PathLike | None = None) -> MotionResult:
    """Move back to position 0 (the straight rod) within the controller's default limits; logged as ``"home"``."""
    return move_counts(ctl, calibration, 0, limits_counts=(-LIM_DEFAULT, LIM_DEFAULT), timeout_s=timeout_s,
                       log=log, record={"command": "home"})


@dataclass(frozen=True)
class WindPlan:
    """What ``hw wind`` sends, checked before the port is opened."""

    calibration: Calibration
    """The pulley calibration (mm <-> counts)."""
    winding_mm: float
    """The winding the motor makes, mm (the model's, through the model calibration's offset and scale)."""
    model_winding_mm: float
    """The calibrated model's winding, mm."""
    limits_counts: tuple[int, int]
    """Soft limits for the controller, counts."""
    target_counts: int
    """Encoder target of the winding, counts."""
    record: dict[str, Any]
    """The fields of the motion's log record (command, design, design file, pose, model calibration)."""


def plan_wind(design: Design, pulley: Calibration | None, model_cal: ModelCalibration | None, *,
              winding_mm: float | None = None, pose: int | None = None, limits: WindingLimits = WindingLimits(),
              design_file: str | None = None) -> WindPlan:
    """Plan a winding of ``design``: check it against the design's limit and ``limits`` (InputError
    naming the field) and work out its encoder target.

    Args:
        design: the design, at its pose ``pose`` when one is given.
        pulley: the pulley calibration, or None (the defaults).
        model_cal: the model calibration (its winding offset and scale turn the model's winding into
            the one commanded; its friction etc. go into the log), or None.
        winding_mm: the model's winding, mm (default: the design's, or the pose's).
        pose: the pose (1-based) of a multi-pose design that ``design`` is at, or None (the command
            line refuses both ``pose`` and ``winding_mm``).
        limits: the configured winding range.
        design_file: the design's file, for the log.
    """
    from cr_design.calibration import apply_calibration
    from cr_design.io import design_to_dict

    cal = pulley or Calibration()
    model_winding = design.winding_mm if winding_mm is None else winding_mm
    winding = model_winding if model_cal is None else model_cal.commanded_winding_mm(model_winding)
    field = "--winding" if winding_mm is not None else (f"poses[{pose}]" if pose else "winding_mm")
    if model_cal is not None and model_cal.maps_winding:
        field += f" (commanded {winding:g} mm after the calibration's winding offset and scale)"
    check_winding(design, winding, limits, field=field)
    lim = counts_range(design, cal, limits)
    record = {"command": "wind", "design": design_to_dict(apply_calibration(design, model_cal).with_winding(model_winding)),
              "design_file": design_file, "pose": pose}
    if model_cal is not None:
        record["model_calibration"] = {k: v for k, v in model_cal.to_dict().items() if k != "fit"}
    return WindPlan(cal, winding, model_winding, lim, cal.mm_to_counts(winding), record)
