"""The paper's studies, tables and figures, regenerated (``cr-design reproduce``).

Each study is a function ``(out_dir, quick=False, workers=None) -> StudyOutput`` that reads only
data/ (through [`cr_design.io`][cr_design.io]), uses fixed seeds, and writes only under ``out_dir``. The thin
scripts in the repository's ``studies/`` folder call these functions; `cr_design.reproduce`
runs them all and writes the report.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from pathlib import Path

from cr_design.studies.common import Figure, StudyOutput, Table

#: Study name -> (module under cr_design.studies, function, positional arguments before out_dir).
_REGISTRY: dict[str, tuple[str, str, tuple]] = {
    "table2": ("tables", "run", (2,)),
    "table3": ("tables", "run", (3,)),
    "table4": ("tables", "run", (4,)),
    "fig7_9_11": ("figures", "run_shapes", ()),
    "fig8_10_12": ("figures", "run_bars", ()),
    "two_crossings": ("crossings", "run", ()),
    "paper_setup": ("paper_setup", "run", ()),
    "model_agreement": ("agreement", "run", ()),
    "convergence": ("convergence", "run", ()),
    "timing": ("timing", "run", ()),
    "gait": ("gait", "run", ()),
    "sim_to_real": ("sim_to_real", "run", ()),
    "robustness": ("robustness", "run", ()),
    "multi_tendon": ("multi_tendon", "run", ()),
}

#: Every study, in the order the report shows them.
STUDY_NAMES: tuple[str, ...] = tuple(_REGISTRY)

#: Studies that `reproduce` runs only when asked for (``--only``): multi_tendon solves several
#: tendons on the single-design model (about 1 s a solve), so even its quick mode takes many minutes.
ON_REQUEST: tuple[str, ...] = ("multi_tendon",)

#: The studies `reproduce` runs by default.
DEFAULT_STUDIES: tuple[str, ...] = tuple(n for n in STUDY_NAMES if n not in ON_REQUEST)


def study_function(name: str) -> Callable[..., StudyOutput]:
    """The function of study ``name``: ``f(out_dir, quick=False, workers=None, setup=None) -> StudyOutput``."""
    from cr_design.errors import InputError

    if name not in _REGISTRY:
        raise InputError(f"study: unknown study {name!r}; known: {', '.join(STUDY_NAMES)}")
    module, func, pre = _REGISTRY[name]
    fn = getattr(importlib.import_module(f"cr_design.studies.{module}"), func)

    def run(out_dir: str | Path, quick: bool = False, workers: int | None = None, setup=None) -> StudyOutput:
        return fn(*pre, out_dir, quick=quick, workers=workers, setup=setup)

    run.__name__ = name
    run.__doc__ = fn.__doc__
    return run


def run_study(name: str, out_dir: str | Path, quick: bool = False, workers: int | None = None,
              setup=None) -> StudyOutput:
    """Run one study into ``out_dir`` (under ``setup``, a [`cr_design.setups.Setup`][cr_design.setups.Setup], if given)."""
    return study_function(name)(out_dir, quick=quick, workers=workers, setup=setup)


def script_main(name: str, argv: list[str] | None = None) -> int:
    """Command line of the thin script ``studies/<name>.py``: ``OUT_DIR [--quick] [--workers K] [--setup FILE]``.

    Bad input is one line on stderr and exit code 2, as on ``cr-design``.
    """
    import argparse
    import sys

    from cr_design.errors import InputError

    ap = argparse.ArgumentParser(prog=f"studies/{name}.py", description=f"Run the study {name!r} into OUT_DIR.")
    ap.add_argument("out_dir", metavar="OUT_DIR", help="output folder (results already there are reused)")
    ap.add_argument("--quick", action="store_true", help="the quick settings of `cr-design reproduce --quick`")
    ap.add_argument("--workers", type=int, default=None, metavar="K", help="worker processes (default: all cores)")
    ap.add_argument("--setup", metavar="FILE", help="setup file: R and target parameters (default: NOTES.md's)")
    args = ap.parse_args(argv)
    if args.workers is not None and args.workers < 1:
        ap.error(f"--workers must be >= 1, got {args.workers}")
    try:
        from cr_design.io import load_setup

        setup = load_setup(args.setup) if args.setup else None
        out = run_study(name, args.out_dir, quick=args.quick, workers=args.workers, setup=setup)
    except InputError as exc:
        print(f"{ap.prog}: error: {exc}", file=sys.stderr)
        return 2
    print(f"{out.name}: {len(out.tables)} tables, {len(out.figures)} figures in {out.wall_s:.1f} s -> {args.out_dir}")
    for f in out.failed_solves:
        print(f"{ap.prog}: failed solve: {f}", file=sys.stderr)
    return 1 if out.failed_solves else 0


__all__ = ["DEFAULT_STUDIES", "ON_REQUEST", "STUDY_NAMES", "Figure", "StudyOutput", "Table", "run_study", "script_main", "study_function"]
