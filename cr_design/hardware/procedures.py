"""The procedures of ``cr-design hw`` on the prototype: calibrate the pulley, go home, wind to a design.

Each works on an open [`Controller`][cr_design.hardware.driver.Controller] (or, for a winding, plans
what one will be sent) and returns what happened; every motion goes through
[`move_counts`][cr_design.hardware.motion.move_counts] into the experiment log. The command line
(`cr_design.cli.hw`) parses the options, opens the port, asks the user and prints.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from cr_design.design import Design
from cr_design.errors import InputError
from cr_design.hardware.controller import LIM_DEFAULT
from cr_design.hardware.driver import Controller
from cr_design.hardware.limits import WindingLimits, check_winding, check_windings, counts_range
from cr_design.hardware.motion import MotionResult, move_counts
from cr_design.hardware.pulley import DEFAULT_COUNTS_PER_REV, Calibration, radius_from_measurement

if TYPE_CHECKING:
    from cr_design.calibration import ModelCalibration

#: Most output revolutions a pulley calibration turns.
MAX_CALIBRATION_TURNS = 5.0


def calibrate_pulley(ctl: Controller, turns: float, measure: Callable[[float, int], float], *,
                     counts_per_rev: float = DEFAULT_COUNTS_PER_REV, timeout_s: float = 60.0,
                     log: str | os.PathLike | None = None, motor: int = 0) -> Calibration:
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
        motor: the motor (channel) whose pulley is measured.

    Returns:
        The pulley calibration.
    """
    nominal = Calibration(counts_per_output_rev=counts_per_rev)  # for the log's winding in mm only
    turn_counts = int(round(turns * counts_per_rev))
    start = ctl.status(motor).position_counts
    lim = (min(start, start + turn_counts) - 1, max(start, start + turn_counts) + 1)
    res = move_counts(ctl, nominal, start + turn_counts, limits_counts=lim, timeout_s=timeout_s, log=log,
                      record={"command": "calibrate"}, channel=motor)
    turned_counts = res.reached_counts - start
    turned = turned_counts / counts_per_rev
    try:
        radius, direction = radius_from_measurement(measure(turned, turned_counts), turned)
    finally:  # the pulley goes back even when the answer is refused
        move_counts(ctl, nominal, start, limits_counts=lim, timeout_s=timeout_s, log=log,
                    record={"command": "calibrate-return"}, channel=motor)
    return Calibration(radius, counts_per_rev, direction)


def home(ctl: Controller, calibration: Calibration, *, timeout_s: float = 60.0,
         log: str | os.PathLike | None = None, motor: int = 0) -> MotionResult:
    """Move ``motor`` back to position 0 (the straight rod) within the controller's default limits;
    logged as ``"home"``."""
    return move_counts(ctl, calibration, 0, limits_counts=(-LIM_DEFAULT, LIM_DEFAULT), timeout_s=timeout_s,
                       log=log, record={"command": "home"}, channel=motor)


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


@dataclass(frozen=True)
class MotorsWindPlan:
    """What ``hw wind`` sends to a design of K motors, checked before the port is opened (per motor, length K)."""

    calibrations: tuple[Calibration, ...]
    """Each motor's pulley calibration."""
    windings_mm: tuple[float, ...]
    """The windings the motors make, mm (the model's, through the model calibration's winding map)."""
    model_windings_mm: tuple[float, ...]
    """The calibrated model's windings, mm."""
    limits_counts: tuple[tuple[int, int], ...]
    """Each motor's soft limits, counts."""
    target_counts: tuple[int, ...]
    """Each motor's encoder target, counts."""
    record: dict[str, Any]
    """The fields of the motion's log record (command, design, design file, pose, model calibration)."""


def plan_wind_motors(design: Design, pulleys: Sequence[Calibration | None], model_cal: ModelCalibration | None, *,
                     windings_mm: Sequence[float] | None = None, pose: int | None = None,
                     limits: WindingLimits = WindingLimits(), design_file: str | None = None) -> MotorsWindPlan:
    """`plan_wind` for every motor of ``design``: each motor's winding checked against its own limit
    (its tendons' l0) and ``limits`` (InputError naming ``windings_mm[k]``), and its encoder target.

    Args:
        design: the design, at its pose ``pose`` when one is given.
        pulleys: each motor's pulley calibration (None: the defaults), length K.
        model_cal: the model calibration; its winding offset and scale map every motor's winding.
        windings_mm: the model's windings, mm, length K (default: the design's, or the pose's).
        pose: the pose (1-based) that ``design`` is at, or None.
        limits: the configured winding range, for every motor.
        design_file: the design's file, for the log.
    """
    from cr_design.calibration import apply_calibration
    from cr_design.io import design_to_dict

    k = design.n_motors
    if len(pulleys) != k:
        raise InputError(f"--calibration: expected a pulley calibration (or none) for each of the {k} motors, got {len(pulleys)}")
    cals = tuple(p or Calibration() for p in pulleys)
    model = tuple(design.windings_mm if windings_mm is None else windings_mm)
    commanded = model if model_cal is None else tuple(model_cal.commanded_winding_mm(w) for w in model)
    field = "--windings" if windings_mm is not None else (f"poses[{pose}].windings_mm" if pose else "windings_mm")
    if model_cal is not None and model_cal.maps_winding:
        field += " (commanded, after the calibration's winding offset and scale)"
    check_windings(design, commanded, limits, field=field)
    lims = tuple(counts_range(design, cal, limits, motor=m) for m, cal in enumerate(cals))
    targets = tuple(min(max(cal.mm_to_counts(w), lo), hi) for cal, w, (lo, hi) in zip(cals, commanded, lims))
    record = {"command": "wind", "design": design_to_dict(apply_calibration(design, model_cal).with_windings(model)),
              "design_file": design_file, "pose": pose}
    if model_cal is not None:
        record["model_calibration"] = {k: v for k, v in model_cal.to_dict().items() if k != "fit"}
    return MotorsWindPlan(cals, commanded, model, lims, targets, record)
