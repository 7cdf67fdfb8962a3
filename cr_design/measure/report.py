"""The E table of an experiment log: every measurement, and a summary per design and winding.

Reads only the log's records (`cr_design.explog.read_records`); records of other types
(``motion``, ...) are counted and skipped, and a measurement record with missing fields shows
``-`` where a value is missing.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np


@dataclass(frozen=True)
class ReportRow:
    """One measurement of the log."""

    index: int
    """1-based position of the record in the log."""
    time: str
    design: str
    pose: int | None
    target: str | None
    winding_mm: float | None
    points: int | None
    source: str
    model: str | None
    E_target_percent: float | None
    E_simulation_percent: float | None

    @property
    def key(self) -> tuple[str, float | None]:
        """What groups repeated measurements: design and winding."""
        return self.design, None if self.winding_mm is None else round(self.winding_mm, 6)


def _num(v: Any) -> float | None:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        return None
    return float(v)


def _design_name(rec: dict[str, Any]) -> str:
    name = rec.get("design_name")
    if isinstance(name, str) and name:
        return name
    design = rec.get("design")
    if isinstance(design, dict) and isinstance(design.get("segments_mm"), list):
        segs = "-".join(f"{v:g}" for v in design["segments_mm"] if isinstance(v, (int, float)))
        cross = design.get("crossings") or []
        return f"d={segs}" + (f" j={','.join(str(j) for j in cross)}" if cross else "")
    return "?"


def measurement_records(records: list[dict[str, Any]]) -> list[tuple[int, dict[str, Any]]]:
    """The measurement records of a log with their 1-based positions."""
    return [(i, r) for i, r in enumerate(records, start=1) if isinstance(r, dict) and r.get("type") == "measurement"]


def report_rows(records: list[dict[str, Any]]) -> list[ReportRow]:
    """One row per measurement record, in log order."""
    rows = []
    for i, r in measurement_records(records):
        sim = r.get("simulation") if isinstance(r.get("simulation"), dict) else {}
        pts = r.get("points")
        rows.append(ReportRow(
            i, str(r.get("time", "")), _design_name(r), r.get("pose") if isinstance(r.get("pose"), int) else None,
            r.get("target") if isinstance(r.get("target"), str) else None, _num(r.get("winding_mm")),
            pts if isinstance(pts, int) and not isinstance(pts, bool) else None, str(r.get("source", "?")),
            sim.get("model") if isinstance(sim.get("model"), str) else None,
            _num(r.get("E_target_percent")), _num(r.get("E_simulation_percent"))))
    return rows


def _f(v: float | None, fmt: str) -> str:
    return "-" if v is None else format(v, fmt)


def format_table(rows: list[ReportRow]) -> str:
    """The E table, one line per measurement, then the summary per design and winding."""
    head = f"{'#':>4}  {'time':19}  {'design':24} {'pose':>4}  {'target':18} {'w mm':>8} {'M':>3}  {'source':6}  {'E target %':>10}  {'E sim %':>8}"
    lines = [head, "-" * len(head)]
    for r in rows:
        lines.append(f"{r.index:>4}  {r.time[:19]:19}  {r.design[:24]:24} {_f(r.pose, 'd'):>4}  {(r.target or '-')[:18]:18} "
                     f"{_f(r.winding_mm, '.2f'):>8} {_f(r.points, 'd'):>3}  {r.source[:6]:6}  "
                     f"{_f(r.E_target_percent, '.2f'):>10}  {_f(r.E_simulation_percent, '.2f'):>8}")
    lines += ["", "summary (mean and max over repeated measurements)",
              f"{'design':24} {'w mm':>8} {'n':>3}  {'E target % mean/max':>20}  {'E sim % mean/max':>17}"]
    for (design, w), n, et, es in summarize(rows):
        lines.append(f"{design[:24]:24} {_f(w, '.2f'):>8} {n:>3}  {et:>20}  {es:>17}")
    return "\n".join(lines)


def summarize(rows: list[ReportRow]) -> list[tuple[tuple[str, float | None], int, str, str]]:
    """Per (design, winding): count and 'mean / max' of E vs target and E vs simulation."""
    groups: dict[tuple[str, float | None], list[ReportRow]] = {}
    for r in rows:
        groups.setdefault(r.key, []).append(r)

    def stat(values: list[float | None]) -> str:
        v = [x for x in values if x is not None]
        return f"{np.mean(v):.2f} / {np.max(v):.2f}" if v else "-"

    return [(key, len(g), stat([r.E_target_percent for r in g]), stat([r.E_simulation_percent for r in g]))
            for key, g in groups.items()]


def group_records(records: list[dict[str, Any]]) -> dict[tuple[str, float | None], list[dict[str, Any]]]:
    """Measurement records grouped by (design, winding), in log order (for the report's plot)."""
    rows = report_rows(records)
    out: dict[tuple[str, float | None], list[dict[str, Any]]] = {}
    for row, (_, rec) in zip(rows, measurement_records(records)):
        out.setdefault(row.key, []).append(rec)
    return out
