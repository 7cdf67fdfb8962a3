"""One motion of the prototype, from a winding in mm to a logged outcome.

[`move_winding`][cr_design.hardware.motion.move_winding] sends the soft limits and the target, waits for the motion to end, and
appends one ``"motion"`` record to the experiment log whatever happened (reached, stall,
disconnect, Ctrl-C), flushed and fsynced before the error goes on up. Limits are checked by the
caller before the port is opened ([`cr_design.hardware.limits`][cr_design.hardware.limits]); here they only become the
controller's ``LIM`` so that the board refuses anything beyond them too.

[`move_windings`][cr_design.hardware.motion.move_windings] moves K motors together (one channel
each, its own calibration and limits) and appends one record with a ``"motors"`` list: per motor
the fields a one-motor record has at its top level (``motor``, ``commanded_winding_mm``,
``reached_winding_mm``, ``commanded_counts``, ``encoder_counts``, ``direction``,
``calibration``). With one motor it is `move_winding`, and the record is the one-motor record.
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass
from collections.abc import Sequence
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
                on_status=None, winding_mm: float | None = None, channel: int = 0) -> MotionResult:
    """[`move_winding`][cr_design.hardware.motion.move_winding] with the target in encoder counts (``hw calibrate``, ``hw home``).

    ``channel`` is the motor that moves; a record of another motor than 0 says which (``"motor"``).
    """
    target = int(target_counts)
    if winding_mm is None:
        winding_mm = calibration.counts_to_mm(target)
    last = ctl.last_statuses.get(channel)
    start = None if last is None else last.position_counts
    record = {**(record or {}), **({"motor": channel} if channel else {}),
              "direction": motion_direction(calibration, start, target)}
    args = (calibration, winding_mm, target)
    t0 = time.monotonic()
    try:
        ctl.set_limits(*limits_counts, channel=channel)
        ctl.move_to(target, channel=channel)
        final = ctl.wait_idle(timeout_s, on_status=on_status, channel=channel)
        return _result(*args, final, "ok", "reached", t0, log, record, ctl)
    except HardwareError as exc:
        _result(*args, exc.status or ctl.last_statuses.get(channel), exc.kind, str(exc), t0, log, record, ctl)
        raise
    except KeyboardInterrupt:
        message = "interrupted (Ctrl-C); motor stopped"
        try:
            ctl.stop()
            ctl.status(channel)  # where it stopped
        except HardwareError:
            message = "interrupted (Ctrl-C); STOP not acknowledged"
        _result(*args, ctl.last_statuses.get(channel), "interrupted", message, t0, log, record, ctl)
        raise


def move_windings(ctl: Controller, calibrations: Sequence[Calibration], windings_mm: Sequence[float], *,
                  limits_counts: Sequence[tuple[int, int]], timeout_s: float = 60.0,
                  log: str | os.PathLike | None = None, record: dict[str, Any] | None = None,
                  on_status: Callable[[int, Status], object] | None = None) -> tuple[MotionResult, ...]:
    """Move motors 0..K-1 to their windings together and wait for all; one logged record.

    Args:
        ctl: an open controller with at least K motors (InputError otherwise, before anything moves).
        calibrations: each motor's pulley calibration, length K.
        windings_mm: each motor's winding, mm, length K (already checked against the limits).
        limits_counts: each motor's (lo, hi) soft limits, counts, length K.
        timeout_s: longest time the motion may take, s.
        log: JSONL experiment log, or None.
        record: extra fields of the log record.
        on_status: called with (motor, Status) for every status read while waiting.

    Returns:
        One MotionResult per motor (the motion reached every target).

    Raises:
        HardwareError: after the record of the failed motion has been written (a fault on one
            motor stops them all).
        KeyboardInterrupt: after STOP and the record of the interrupted motion.
    """
    k = len(windings_mm)
    if not (len(calibrations) == len(limits_counts) == k) or k < 1:
        raise ValueError(f"move_windings: {k} windings, {len(calibrations)} calibrations, "
                         f"{len(limits_counts)} limits: expected one of each per motor")
    if k == 1:
        res = move_winding(ctl, calibrations[0], windings_mm[0], limits_counts=limits_counts[0], timeout_s=timeout_s,
                           log=log, record=record,
                           on_status=None if on_status is None else lambda st: on_status(0, st))
        return (res,)
    ctl.require_motors(k)
    targets = [min(max(cal.mm_to_counts(w), lo), hi) for cal, w, (lo, hi) in zip(calibrations, windings_mm, limits_counts)]
    starts = [None if ctl.last_statuses.get(m) is None else ctl.last_statuses[m].position_counts for m in range(k)]
    directions = [motion_direction(cal, st, t) for cal, st, t in zip(calibrations, starts, targets)]
    args = (calibrations, windings_mm, targets, directions)
    channels = tuple(range(k))
    t0 = time.monotonic()
    try:
        for m in channels:
            ctl.set_limits(*limits_counts[m], channel=m)
        for m in channels:
            ctl.move_to(targets[m], channel=m)
        finals = ctl.wait_all_idle(channels, timeout_s, on_status=on_status)
        return _results(*args, finals, "ok", "reached", t0, log, record, ctl)
    except HardwareError as exc:
        _results(*args, _last(ctl, k), exc.kind, str(exc), t0, log, record, ctl)
        raise
    except KeyboardInterrupt:
        message = "interrupted (Ctrl-C); motors stopped"
        try:
            ctl.stop()
            for m in channels:
                ctl.status(m)  # where each stopped
        except HardwareError:
            message = "interrupted (Ctrl-C); STOP not acknowledged"
        _results(*args, _last(ctl, k), "interrupted", message, t0, log, record, ctl)
        raise


def _last(ctl: Controller, k: int) -> list[Status | None]:
    return [ctl.last_statuses.get(m) for m in range(k)]


def _results(cals, windings, targets, directions, finals, status: str, message: str, t0: float, log, record,
             ctl: Controller) -> tuple[MotionResult, ...]:
    duration = time.monotonic() - t0
    out = []
    for cal, w, target, final in zip(cals, windings, targets, finals):
        reached = None if final is None else final.position_counts
        out.append(MotionResult(float(w), int(target), reached, None if reached is None else cal.counts_to_mm(reached),
                                status, message, duration))
    if log is not None:
        from cr_design.explog import append_record

        motors = [{"motor": m, "commanded_winding_mm": r.commanded_winding_mm, "reached_winding_mm": r.reached_winding_mm,
                   "commanded_counts": r.commanded_counts, "encoder_counts": r.reached_counts, "direction": d,
                   "calibration": cal.to_dict()}
                  for m, (r, d, cal) in enumerate(zip(out, directions, cals))]
        append_record(log, {"type": "motion", **(record or {}), "motors": motors, "status": status, "message": message,
                            "duration_s": round(duration, 3), "port": ctl.port, "controller": _controller_name(ctl)})
    return tuple(out)


def _controller_name(ctl: Controller) -> str | None:
    ident = ctl.identity
    return None if ident is None else f"{ident.name} fw {ident.firmware_version} protocol {ident.protocol_version}"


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
            "controller": _controller_name(ctl),
            "calibration": cal.to_dict(),
        })
    return res
