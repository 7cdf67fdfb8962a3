"""The JSON record of one benchmark run (``--json PATH`` of every benchmark that docs/benchmarks.md quotes).

A record holds the command line, the figures (label, value, unit), the machine (cores, CPU model,
load average at the start and the end), the date (UTC) and the run's wall and CPU seconds (this
process and its children). ``benchmarks/make_docs.py`` turns every ``benchmarks/results/*.json``
into docs/benchmarks.md, so the figures in the docs are regenerated, never copied by hand:

    rec = Record("bench_batch", "Batched solver throughput")
    ...
    rec.figure("batched, equilibria per CPU second", 85_000, "1/s")
    rec.write(args.json)            # does nothing when args.json is None
"""

from __future__ import annotations

import datetime as _dt
import json
import os
import platform
import resource
import sys
import time
from pathlib import Path
from typing import Any

SCHEMA_VERSION = 1
ROOT = Path(__file__).resolve().parents[1]


def cpu_model() -> str:
    """The CPU's model name (``/proc/cpuinfo``), else what ``platform`` says."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.lower().startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def _cpu_s() -> float:
    own, kids = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


def add_json_option(parser: Any) -> None:
    """``--json PATH`` on an argparse parser."""
    parser.add_argument("--json", metavar="PATH", type=Path, default=None,
                        help="also write the figures, the machine and the times as JSON "
                             "(benchmarks/results/NAME.json feeds docs/benchmarks.md)")


class Record:
    """Figures of one run, timed from construction to :meth:`write`."""

    def __init__(self, name: str, title: str, argv: list[str] | None = None) -> None:
        self.name = name
        self.title = title
        args = sys.argv[1:] if argv is None else argv
        # the command as it is re-run from the repository root, without the --json option
        kept, skip = [], False
        for a in args:
            if skip:
                skip = False
                continue
            if a == "--json":
                skip = True
                continue
            if a.startswith("--json="):
                continue
            kept.append(a)
        self.command = " ".join(["python", f"benchmarks/{Path(sys.argv[0]).name}", *kept])
        self.figures: list[dict[str, Any]] = []
        self._t0, self._c0 = time.perf_counter(), _cpu_s()
        self._load0 = os.getloadavg()
        self._date = _dt.datetime.now(_dt.timezone.utc).replace(microsecond=0).isoformat()

    def figure(self, label: str, value: float | int | str, unit: str = "", note: str = "") -> None:
        """One figure: ``label`` (what was measured), its value and unit, a note (how, on what)."""
        if isinstance(value, float):
            value = float(f"{value:.6g}")
        self.figures.append({"label": label, "value": value, "unit": unit, "note": note})

    def to_dict(self) -> dict[str, Any]:
        load1 = os.getloadavg()
        return {
            "schema_version": SCHEMA_VERSION,
            "name": self.name,
            "title": self.title,
            "command": self.command,
            "date": self._date,
            "machine": {"cores": os.cpu_count(), "cpu": cpu_model(), "python": platform.python_version(),
                        "load_average_start": [round(v, 2) for v in self._load0],
                        "load_average_end": [round(v, 2) for v in load1]},
            "wall_s": round(time.perf_counter() - self._t0, 2),
            "cpu_s": round(_cpu_s() - self._c0, 2),
            "figures": self.figures,
        }

    def write(self, path: Path | None) -> None:
        """Write the record to ``path`` (JSON, sorted as built); nothing when ``path`` is None."""
        if path is None:
            return
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(self.to_dict(), indent=2) + "\n")
        print(f"wrote {path}")
