"""What every study produces (tables, figures, notes) and how it is written under ``out_dir``.

A study returns a `StudyOutput`; `write_output` stores its tables as CSV and JSON
(``out_dir/tables/``) and the study summary as ``out_dir/studies/<name>.json``; figures are saved
as PNG and vector PDF by `write_figure` (``out_dir/figures/``). The report
(`cr_design.studies.report`) renders these objects only; studies never write Markdown.
"""

from __future__ import annotations

import csv
import io as _io
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from cr_design import io


@dataclass(frozen=True)
class Table:
    """A table of a study: raw values per row, rendered with one format per column."""

    key: str
    """File stem (``table2``); the table is written to ``tables/<key>.csv`` and ``.json``."""
    title: str
    """Caption."""
    columns: tuple[str, ...]
    """Column headers (units in the header, e.g. ``E reduced (%)``)."""
    rows: tuple[tuple[Any, ...], ...]
    """One tuple per row, one value per column (numbers, strings, None for 'not available')."""
    formats: tuple[str, ...] = ()
    """Per column a ``format`` spec for numbers (``".2f"``); empty means ``"g"`` everywhere."""
    note: str = ""
    """A sentence printed under the table."""

    def __post_init__(self) -> None:
        rows = tuple(tuple(r) for r in self.rows)
        for r in rows:
            if len(r) != len(self.columns):
                raise ValueError(f"table {self.key}: row {r!r} has {len(r)} cells, expected {len(self.columns)}")
        object.__setattr__(self, "rows", rows)
        if self.formats and len(self.formats) != len(self.columns):
            raise ValueError(f"table {self.key}: {len(self.formats)} formats for {len(self.columns)} columns")

    def cell_text(self, row: int, col: int) -> str:
        """The displayed text of one cell ('-' for a missing or non-finite number)."""
        return format_value(self.rows[row][col], self.formats[col] if self.formats else "g")

    def to_csv(self) -> str:
        """The table as CSV text (raw values, full precision)."""
        buf = _io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(self.columns)
        for r in self.rows:
            w.writerow(["" if v is None else _csv_value(v) for v in r])
        return buf.getvalue()

    def to_dict(self) -> dict[str, Any]:
        """JSON object: key, title, columns, rows (raw), note."""
        return {"key": self.key, "title": self.title, "columns": list(self.columns),
                "rows": [list(r) for r in self.rows], "note": self.note}


def _csv_value(v: Any) -> Any:
    if isinstance(v, (list, tuple)):
        return " ".join(format_value(x, "g") for x in v)
    if isinstance(v, float):
        return format(v, ".12g")  # 12 significant digits: no 69.00000000000001 from unit conversions
    return v


def format_value(v: Any, spec: str = "g") -> str:
    """Format one cell: numbers with ``spec``, lists joined by spaces, None or NaN as '-'."""
    if v is None:
        return "-"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, (list, tuple)):
        return " ".join(format_value(x, "g") for x in v) if v else "-"
    if isinstance(v, (int, float)) or hasattr(v, "__float__"):
        try:
            f = float(v)
        except (TypeError, ValueError):
            return str(v)
        if not math.isfinite(f):
            return "-"
        if spec in ("d", "s") or (isinstance(v, int) and spec == "g"):
            return str(int(f)) if f.is_integer() else format(f, "g")
        try:
            return format(f, spec)
        except ValueError:
            return format(f, "g")
    return str(v)


@dataclass(frozen=True)
class Figure:
    """A figure of a study, saved as PNG and PDF (paths relative to ``out_dir``)."""

    key: str
    """File stem (``fig7``)."""
    caption: str
    """Caption."""
    png: str
    """``figures/<key>.png``."""
    pdf: str | None = None
    """``figures/<key>.pdf`` (None for an animation)."""


@dataclass(frozen=True)
class StudyOutput:
    """Everything a study produced, for the report."""

    name: str
    """Study name (``table2``)."""
    title: str
    """Section title in the report."""
    tables: tuple[Table, ...] = ()
    figures: tuple[Figure, ...] = ()
    notes: tuple[str, ...] = ()
    """Paragraphs of text (findings, settings) shown above the tables."""
    wall_s: float = 0.0
    """Wall time of the study, s."""
    data: dict[str, Any] = field(default_factory=dict)
    """Key numbers for machines (written into ``studies/<name>.json``)."""
    failed_solves: tuple[str, ...] = ()
    """Solves that the study's results rest on and that failed: design, model and reason."""


def write_figure(fig, out_dir: str | Path, key: str, caption: str, pdf: bool = True) -> Figure:
    """Save a study's matplotlib figure as ``figures/<key>.png`` (`STUDY_DPI`)
    and vector ``.pdf`` under ``out_dir`` (`cr_design.plotting.save_figure`); close it."""
    from cr_design.plotting import STUDY_DPI, save_figure

    save_figure(fig, Path(out_dir) / "figures" / f"{key}.png", dpi=STUDY_DPI, pdf=pdf)
    return Figure(key, caption, f"figures/{key}.png", f"figures/{key}.pdf" if pdf else None)


def write_output(out: StudyOutput, out_dir: str | Path) -> StudyOutput:
    """Write a study's tables (CSV, JSON) and its summary JSON under ``out_dir``; returns ``out``."""
    root = Path(out_dir)
    for t in out.tables:
        io.write_text_atomic(root / "tables" / f"{t.key}.csv", t.to_csv())
        io.write_json(root / "tables" / f"{t.key}.json", t.to_dict())
    summary = {
        "schema_version": 1,
        "name": out.name,
        "title": out.title,
        "wall_s": out.wall_s,
        "notes": list(out.notes),
        "tables": [t.key for t in out.tables],
        "figures": [{"key": f.key, "caption": f.caption, "png": f.png, "pdf": f.pdf} for f in out.figures],
        "data": out.data,
        "failed_solves": list(out.failed_solves),
    }
    io.write_json(root / "studies" / f"{out.name}.json", summary)
    return out
