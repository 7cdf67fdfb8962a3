"""One motion of the prototype, from a winding in mm to a logged outcome.

[`move_winding`][cr_design.hardware.motion.move_winding] sends the soft limits and the target, waits for the motion to end, and
appends one ``"motion"`` record to the experiment log whatever happened (reached, stall,
disconnect, Ctrl-C), flushed and fsynced before the error goes on up. Limits are checked by the
caller before the port is opened ([`cr_design.hardware.limits`][cr_design.hardware.limits]); here they only become the
controller's ``LIM`` so that the board refuses anything beyond them too.
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass
from typing import Any, Callable

from cr_design.hardware.driver import Controller, HardwareError
from cr_design.hardware.protocol import Status
from cr_design.hardware.pulley import Calibration


@dataclass(frozen=True)
class MotionResult:
    """The outcome of one motion."""

    commanded_winding_mm: float
    commanded_counts: int
    reached_counts: int | None
    """Encoder position at the end (or at the last status before a fault), counts."""
    reached_winding_mm: float | None
    status: str
    """``ok``, or the HardwareError kind (``stall``, ``disconnect``, ...), or ``interrupted``."""
    message: str
    duration_s: float


def move_winding(ctl: Controller, calibration: Calibration, winding_mm: float, *,
                 limits_counts: tuple[int, int], timeout_s: float = 60.0,
                 log: str | os.PathLike | None = None, record: dict[str, Any] | None = None,
                 on_status: Callable[[Status], object] | None = None) -> MotionResult:
    """Move to a winding and wait; append a motion record to ``log`` (if given) in every case.

    Args:
        ctl: an open controller.
        calibration: mm <-> counts.
        winding_mm: the winding to reach, mm (already checked against the limits).
        limits_counts: (lo, hi) soft limits for the controller, counts.
        timeout_s: longest time the motion may take, s.
        log: JSONL experiment log, or None.
        record: extra fields of the log record (design, design_file, pose, ...).
        on_status: called with every Status while waiting (progress display).

    Returns:
        The MotionResult of a motion that reached its target.

    Raises:
        HardwareError: after the record of the failed motion has been written.
        KeyboardInterrupt: after STOP and the record of the interrupted motion.
    """
    lo, hi = limits_counts
    target = min(max(calibration.mm_to_counts(winding_mm), lo), hi)  # rounding at the very edge
    return move_counts(ctl, calibration, target, limits_counts=limits_counts, timeout_s=timeout_s,
                       log=log, record=record, on_status=on_status, winding_mm=winding_mm)


def move_counts(ctl: Controller, calibration: Calibration, target_counts: int, *,
                limits_counts: tuple[int, int], timeout_s: float = 60.0,
                log: str | os.PathLike | None = None, record: dict[str, Any] | None = None,
                on_status=None, winding_mm: float | None = None) -> MotionResult:
    """[`move_winding`][cr_design.hardware.motion.move_winding] with the target in encoder counts (``hw calibrate``, ``hw home``)."""
    target = int(target_counts)
    if winding_mm is None:
        winding_mm = calibration.counts_to_mm(target)
    start = None if ctl.last_status is None else ctl.last_status.position_counts
    record = {**(record or {}), "direction": motion_direction(calibration, start, target)}
    args = (calibration, winding_mm, target)
    t0 = time.monotonic()
    try:
        ctl.set_limits(*limits_counts)
        ctl.move_to(target)
        final = ctl.wait_idle(timeout_s, on_status=on_status)
        return _result(*args, final, "ok", "reached", t0, log, record, ctl)
    except HardwareError as exc:
        _result(*args, exc.status or ctl.last_status, exc.kind, str(exc), t0, log, record, ctl)
        raise
    except KeyboardInterrupt:
        message = "interrupted (Ctrl-C); motor stopped"
        try:
            ctl.stop()
            ctl.status()  # where it stopped
        except HardwareError:
            message = "interrupted (Ctrl-C); STOP not acknowledged"
        _result(*args, ctl.last_status, "interrupted", message, t0, log, record, ctl)
        raise


def motion_direction(calibration: Calibration, start_counts: int | None, target_counts: int) -> str | None:
    """``"wind"`` when a move from ``start_counts`` to ``target_counts`` winds the main tendon in,
    ``"release"`` when it pays it out, None when it does not move or the start is unknown."""
    if start_counts is None or start_counts == target_counts:
        return None
    dw = calibration.counts_to_mm(target_counts) - calibration.counts_to_mm(start_counts)
    return "wind" if dw > 0 else "release"


def _result(cal: Calibration, winding_mm: float, target: int, final: Status | None, status: str,
            message: str, t0: float, log, record, ctl: Controller) -> MotionResult:
    reached = None if final is None else final.position_counts
    res = MotionResult(
        commanded_winding_mm=float(winding_mm),
        commanded_counts=int(target),
        reached_counts=reached,
        reached_winding_mm=None if reached is None else cal.counts_to_mm(reached),
        status=status,
        message=message,
        duration_s=time.monotonic() - t0,
    )
    if log is not None:
        from cr_design.explog import append_record

        append_record(log, {
            "type": "motion",
            **(record or {}),
            "commanded_winding_mm": res.commanded_winding_mm,
            "reached_winding_mm": res.reached_winding_mm,
            "commanded_counts": res.commanded_counts,
            "encoder_counts": res.reached_counts,
            "status": res.status,
            "message": res.message,
            "duration_s": round(res.duration_s, 3),
            "port": ctl.port,
            "controller": None if ctl.identity is None else
            f"{ctl.identity.name} fw {ctl.identity.firmware_version} protocol {ctl.identity.protocol_version}",
            "calibration": cal.to_dict(),
        })
    return res
