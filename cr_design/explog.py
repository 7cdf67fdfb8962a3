"""The JSONL experiment log: one JSON object per line, appended, flushed and fsynced.

Motions (hardware driver) and measurements (photo / points import) go into the same log, so a
crash never loses a record already written. Every record has ``"type"`` (``"motion"``,
``"measurement"``, ...) and ``"time"`` (ISO 8601, UTC); the rest depends on the type.
"""

from __future__ import annotations

import json
import os
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

from cr_design.errors import InputError
from cr_design.io import dumps
from cr_design.reading import MAX_JSON_DEPTH, json_depth, read_text

#: Largest experiment log read, bytes (a motion record is about 300 bytes: some 200,000 records).
MAX_LOG_BYTES = 64 * 2**20


def now_iso() -> str:
    """The current time, ISO 8601 in UTC with milliseconds."""
    return datetime.now(timezone.utc).isoformat(timespec="milliseconds")


def append_record(path: str | os.PathLike, record: dict[str, Any]) -> dict[str, Any]:
    """Append one record (``time`` is added when missing) and make it durable before returning."""
    rec = {"time": now_iso(), **record}
    if "type" not in rec:
        raise ValueError("experiment log record needs a 'type'")
    line = json.dumps(json.loads(dumps(rec)), separators=(",", ":")) + "\n"
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    with open(p, "a", encoding="utf-8") as fh:
        fh.write(line)
        fh.flush()
        os.fsync(fh.fileno())
    return rec


def read_records(path: str | os.PathLike) -> list[dict[str, Any]]:
    """All records of a log, in order. A torn last line (a crash mid-write) is skipped."""
    p = Path(path)
    lines = read_text(p, "log", MAX_LOG_BYTES).splitlines()
    out = []
    for i, line in enumerate(lines):
        if not line.strip():
            continue
        if json_depth(line) > MAX_JSON_DEPTH:
            raise InputError(f"log: {p}: line {i + 1} is nested deeper than {MAX_JSON_DEPTH} levels")
        try:
            rec = json.loads(line)
        except json.JSONDecodeError:
            if i == len(lines) - 1:
                continue
            raise InputError(f"log: {p}: line {i + 1} is not valid JSON") from None
        except (ValueError, RecursionError):
            raise InputError(f"log: {p}: line {i + 1} is not valid JSON (a number out of range)") from None
        if not isinstance(rec, dict):
            raise InputError(f"log: {p}: line {i + 1} is not a JSON object (a record is {{\"type\": ..., ...}})")
        out.append(rec)
    return out


#: The per-motor fields of a motion record (top level in a one-motor record, one object per
#: motor in the ``"motors"`` list of a K-motor one).
MOTOR_FIELDS = ("commanded_winding_mm", "reached_winding_mm", "commanded_counts", "encoder_counts", "direction",
                "calibration")


def motion_motors(record: dict[str, Any]) -> list[dict[str, Any]]:
    """Each motor's fields of a ``"motion"`` record, in motor order, as ``{"motor": m, ...}``.

    A one-motor record (the format of every log written before several motors, and still the one
    of a one-motor motion) gives one entry, motor 0, from its top-level fields.
    """
    motors = record.get("motors")
    if motors is None:
        return [{"motor": 0, **{k: record.get(k) for k in MOTOR_FIELDS}}]
    if not isinstance(motors, list) or not all(isinstance(m, dict) for m in motors):
        raise InputError("log: a motion record's 'motors' must be a list of objects, one per motor")
    return [{"motor": m.get("motor", i), **{k: m.get(k) for k in MOTOR_FIELDS}} for i, m in enumerate(motors)]
