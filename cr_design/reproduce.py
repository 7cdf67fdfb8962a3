"""Run every study of the paper's reproduction and write ``report.md`` and ``report.html``.

``reproduce(out_dir, quick=...)`` runs the studies of `cr_design.studies` in order, with a
progress bar that names the running study, and writes into ``out_dir``::

    report.md, report.html     the report (tables, figures embedded in the HTML)
    reproduce.json             run settings, wall time per study, the nine targets' numbers
    figures/*.png, *.pdf       every figure (PDF is vector), figures/gait.gif the animation
    tables/*.csv, *.json       every table with raw numbers
    designs/*.json             our optimized designs (``cr-design simulate`` reads them)
    results/*.json             optimizer results (history, report) shared by the studies
    studies/*.json             one summary per study
    setups/paper_inferred.json the setup that the paper_setup study inferred

A study that fails is reported (its section says why) and the others still run.
"""

from __future__ import annotations

import platform
import time
import traceback
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path

from cr_design import __version__, io
from cr_design.errors import InputError
from cr_design.progress import Progress
from cr_design.studies import DEFAULT_STUDIES, STUDY_NAMES, StudyOutput, Table, run_study
from cr_design.studies.common import write_output

#: Files and folders that a reproduction writes; ``force`` replaces only these.
OUTPUTS = ("report.md", "report.html", "reproduce.json", "figures", "tables", "designs", "results", "studies",
           "setups")


@dataclass(frozen=True)
class ReproduceResult:
    """What a reproduction produced."""

    out_dir: Path
    """The output folder."""
    report_md: Path
    report_html: Path
    outputs: tuple[StudyOutput, ...]
    """One per study that ran (a failed one carries its error as a note)."""
    failed: tuple[str, ...]
    """Names of the studies that raised."""
    wall_s: float
    """Total wall time, s."""
    failed_solves: tuple[str, ...] = ()
    """Solves that results rest on and that failed (``study: design (who, model): reason``)."""


def _clear_previous(p: Path) -> None:
    """Remove the cached optimizer results of a previous run (everything else is overwritten)."""
    results = p / "results"
    if results.is_dir():
        for f in results.glob("*.json"):
            f.unlink()


def _failed_output(name: str, exc: BaseException, wall_s: float) -> StudyOutput:
    last = traceback.format_exception_only(type(exc), exc)[-1].strip()
    return StudyOutput(name, f"{name} (failed)", (), (), (f"This study failed: {last}",), wall_s,
                       {"error": last})


#: The paper's tables: every other study reads their optimized designs (cached under results/).
TABLES = ("table2", "table3", "table4")
#: Studies that a quick run on two or more CPUs runs in a second process once the tables are done,
#: beside the others (each depends only on the tables' results): about half of the quick run's CPU
#: time after the tables (benchmarks/bench_wall.py reproduce prints the studies' times).
SECOND_STREAM = ("gait", "sim_to_real")


def streams(names: tuple[str, ...], quick: bool, workers: int | None) -> tuple[list[str], list[str]]:
    """(the studies this process runs, those a forked second process runs beside them).

    Two streams only in a quick run (its optimizations run in the study's process; a full run's
    use every CPU themselves) with two or more CPUs (``workers``; default all), all three tables
    among ``names`` (they run first, in this process) and a process that may fork (no other threads).
    """
    import multiprocessing as mp
    import threading

    from cr_design.optimize.parallel import default_workers

    second = [n for n in names if n in SECOND_STREAM]
    first = [n for n in names if n not in SECOND_STREAM]
    if (not quick or (workers or default_workers()) < 2 or set(TABLES) - set(first) or not second
            or len(first) == len(TABLES) or "fork" not in mp.get_all_start_methods() or threading.active_count() > 1):
        return list(names), []
    return first, second


def _run_one(name: str, root: Path, quick: bool, workers: int | None, setup) -> tuple[StudyOutput, bool]:
    """(the study's output, whether it failed); a failed study is reported, the others still run."""
    ts = time.perf_counter()
    try:
        return run_study(name, root, quick=quick, workers=workers, setup=setup), False
    except InputError:
        raise
    except Exception as exc:  # noqa: BLE001 - reported in its section of the report
        return _failed_output(name, exc, time.perf_counter() - ts), True


def _stream(conn, names: list[str], root: Path, quick: bool, workers: int | None, setup) -> None:
    """The second process: run ``names`` in order, send {name: (output, failed)} (or the InputError)."""
    try:
        conn.send({n: _run_one(n, root, quick, workers, setup) for n in names})
    except InputError as exc:
        conn.send(exc)
    finally:
        conn.close()


def _fork_stream(names: list[str], root: Path, quick: bool, workers: int | None, setup):
    """Start `_stream` in a forked process (it inherits this one's caches: the tables' designs,
    their solved shapes, the models built); returns (process, receiving end)."""
    import multiprocessing as mp

    ctx = mp.get_context("fork")
    recv, send = ctx.Pipe(duplex=False)
    # not a daemon: its studies may start process pools of their own (--workers 2 and more)
    proc = ctx.Process(target=_stream, args=(send, names, root, quick, workers, setup))
    proc.start()
    send.close()
    return proc, recv


def _collect(child, names: list[str]) -> dict[str, tuple[StudyOutput, bool]]:
    """The second process's outputs (its studies failed, where it ended without sending them)."""
    proc, recv = child
    try:
        got = recv.recv()
    except EOFError:
        got = None
    proc.join()
    if isinstance(got, InputError):
        raise got
    if got is None:
        err = RuntimeError(f"the process running {', '.join(names)} ended without results (exit code {proc.exitcode})")
        return {n: (_failed_output(n, err, 0.0), True) for n in names}
    return got


#: The gap (% of the optimum's E) below which our design counts as the grid optimum: the same
#: design's E, recomputed, differs by rounding only.
AT_OPTIMUM_GAP_PERCENT = 1e-3


def at_optimum(gap_percent: float | None) -> str:
    """``yes`` where our E is the grid optimum's (a gap below `AT_OPTIMUM_GAP_PERCENT`), else
    ``no, N % above``; ``-`` where the grid is not enumerated yet."""
    if gap_percent is None:
        return "-"
    return "yes" if gap_percent < AT_OPTIMUM_GAP_PERCENT else f"no, {gap_percent:.1f} % above"


def summary_table(outputs: dict[str, StudyOutput]) -> Table | None:
    """The nine targets in one table: our E (both models), the grid optimum's E and our gap to it, the
    paper's design's E, the bound."""
    rows = []
    for name in ("table2", "table3", "table4"):
        out = outputs.get(name)
        if out is None or not out.tables:
            continue
        t = out.tables[0]
        col = {c: i for i, c in enumerate(t.columns)}
        for r in t.rows:
            ours, paper, bound = r[col["E reduced (%)"]], r[col["paper design E reduced (%)"]], r[col["paper bound (%)"]]
            gap = r[col["gap to the optimum (% of it)"]]
            rows.append((r[0], int(name[-1]), ours, r[col["E Exudyn (%)"]], r[col["grid optimum E reduced (%)"]],
                         gap, at_optimum(gap), paper, r[col["constant curvature E (%)"]],
                         bound, "yes" if bound is not None and ours is not None and ours <= bound else "no"))
    if not rows:
        return None
    return Table("summary", "All nine targets: shape error E",
                 ("target", "table", "ours, reduced (%)", "ours, Exudyn (%)", "grid optimum, reduced (%)",
                  "gap to the optimum (% of it)", "at the grid optimum", "paper's design, our model (%)",
                  "constant curvature (%)", "paper's bound (%)", "ours within bound"),
                 tuple(rows), ("s", "d", ".2f", ".2f", ".4f", ".1f", "s", ".2f", ".2f", "g", "s"),
                 note="Grid optimum: the certified best E of the study's whole grid (data/grid_optima.json); "
                      "'at the grid optimum' says 'no, N % above' where our design is not it. "
                      "Constant curvature: the best single circular arc of length L for the target (its curvature "
                      "optimized), the baseline the paper's conclusion compares with.")


def reproduce(out_dir: str | Path, quick: bool = False, workers: int | None = None, force: bool = False,
              studies: tuple[str, ...] | None = None, progress: bool = True, setup=None) -> ReproduceResult:
    """Run the studies and write the report.

    Args:
        out_dir: output folder (created); must be empty unless ``force``.
        quick: smoke run (few generations, small populations), a few minutes.
        workers: optimizer worker processes (None: the optimizer's default); a quick run with two
            or more (default: all CPUs) runs `SECOND_STREAM` in a second process beside the
            other studies once the tables are done (`streams`).
        force: overwrite a previous reproduction in ``out_dir``.
        studies: run only these (names of `cr_design.studies.STUDY_NAMES`); default
            `cr_design.studies.DEFAULT_STUDIES` (all but those run on request).
        progress: draw a progress bar on stderr.
        setup: a [`cr_design.setups.Setup`][cr_design.setups.Setup] (R and target parameters) for every study; None:
            the defaults of NOTES.md. The ``paper_setup`` study infers its own.
    """
    names = DEFAULT_STUDIES if studies is None else tuple(studies)
    for n in names:
        if n not in STUDY_NAMES:
            raise InputError(f"--only: unknown study {n!r}; known: {', '.join(STUDY_NAMES)}")
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
        raise InputError(f"--workers: must be an integer >= 1, got {workers!r}")
    root = io.check_out_dir(out_dir, force, "report")
    root.mkdir(parents=True, exist_ok=True)
    if force:
        _clear_previous(root)
    t0 = time.perf_counter()
    runs: dict[str, tuple[StudyOutput, bool]] = {}
    mine, second = streams(names, quick, workers)
    child = None
    with Progress(len(names), "reproduce", enabled=progress) as bar:
        for name in mine:
            if second and child is None and not set(TABLES) - set(runs):
                child = _fork_stream(second, root, quick, workers, setup)
            bar.update(0, f"running {name}")
            runs[name] = _run_one(name, root, quick, workers, setup)
            bar.update(1, f"{name} done in {runs[name][0].wall_s:.0f} s")
        if child is not None:
            bar.update(0, f"waiting for {', '.join(second)}")
            runs.update(_collect(child, second))
            bar.update(len(second), f"{', '.join(second)} done")
        else:  # the tables came last: nothing to run beside them
            for name in second:
                runs[name] = _run_one(name, root, quick, workers, setup)
                bar.update(1, f"{name} done in {runs[name][0].wall_s:.0f} s")
    outputs = {n: runs[n][0] for n in names}
    failed = [n for n in names if runs[n][1]]
    wall = time.perf_counter() - t0
    failed_solves = [f"{n}: {f}" for n in names for f in outputs[n].failed_solves]
    summary = summary_table(outputs)
    ordered = [outputs[n] for n in names]
    if summary is not None:
        ordered.insert(0, write_output(StudyOutput("summary", "Summary: the nine targets", (summary,), (), (), 0.0),
                                       root))
    mode = "quick smoke run (few generations, small populations)" if quick else "full run"
    intro = [
        "Reproduction of Yoshikawa, Shimizu, Umedachi, \"A single motor-driven continuum robot that can be designed "
        "to deform into a complex shape with curvature distribution\", ROBOMECH Journal 10:18 (2023): its Tables 2-4 "
        "and Figures 7-12 recomputed with this project's reduced and Exudyn models and optimizer, plus model "
        "agreement, optimizer convergence, timing and a single-body inchworm gait.",
        f"cr-design {__version__}, {mode}, {datetime.now(timezone.utc).strftime('%Y-%m-%d %H:%M UTC')}, "
        f"Python {platform.python_version()}; total {wall:.0f} s. Setup: "
        + (f"{setup.name} ({setup.describe()})" if setup is not None else "the defaults of NOTES.md (R = 10 mm, "
           "the library's target constants)") + "."
        + (f" Failed studies: {', '.join(failed)}." if failed else ""),
    ]
    from cr_design.studies.report import write_report

    md, page = write_report(root, "cr_design: reproduction of the paper", intro, ordered)
    io.write_json(root / "reproduce.json", {
        "schema_version": 1, "version": __version__, "quick": quick, "workers": workers, "wall_s": wall,
        "setup": setup.to_dict() if setup is not None else None,
        "studies": {o.name: {"wall_s": o.wall_s, "data": o.data} for o in ordered},
        "failed": failed,
        "failed_solves": failed_solves,
        "summary": summary.to_dict() if summary is not None else None,
    })
    return ReproduceResult(root, md, page, tuple(ordered), tuple(failed), wall, tuple(failed_solves))


def format_summary(result: ReproduceResult) -> str:
    """A few lines for the terminal: where the report is, the nine targets' E."""
    lines = [f"report: {result.report_md} and {result.report_html} ({result.wall_s:.0f} s)"]
    for o in result.outputs:
        if o.name == "summary":
            t = o.tables[0]
            lines.append(f"{'target':<22s} {'ours %':>8s} {'Exudyn %':>9s} {'optimum %':>10s} {'gap %':>7s} "
                         f"{'paper %':>8s} {'arc %':>8s} {'bound %':>8s}  at the optimum")
            for i, r in enumerate(t.rows):
                lines.append(f"{r[0]:<22s} {t.cell_text(i, 2):>8s} {t.cell_text(i, 3):>9s} {t.cell_text(i, 4):>10s} "
                             f"{t.cell_text(i, 5):>7s} {t.cell_text(i, 7):>8s} {t.cell_text(i, 8):>8s} "
                             f"{t.cell_text(i, 9):>8s}  {t.cell_text(i, 6)}")
    if result.failed:
        lines.append(f"failed studies: {', '.join(result.failed)}")
    for f in result.failed_solves:
        lines.append(f"failed solve: {f}")
    return "\n".join(lines)
