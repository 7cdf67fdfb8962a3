"""Helpers shared by the sub-commands: argument types and output."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from cr_design.errors import InputError
from cr_design.plotting import save_figure  # noqa: F401 - the sub-commands import the figure writer from here


class Parser(argparse.ArgumentParser):
    """An ArgumentParser whose usage errors are one line (``cr-design: error: ...``), exit 2."""

    def error(self, message: str) -> None:  # noqa: D401 - argparse API
        where = self.prog.removeprefix("cr-design").strip()
        self.exit(2, f"cr-design: error: {where + ': ' if where else ''}{_once(message)}\n")


def _once(message: str) -> str:
    """argparse's ``argument --x: --x must be ...`` as ``--x must be ...``: our argument types'
    messages name their option already."""
    head, sep, rest = message.partition(": ")
    if sep and head.startswith("argument "):
        option = head.removeprefix("argument ").split("/")[-1]
        if rest.startswith(option):
            return rest
    return message


def _number(name: str, allowed: str, ok):
    """An argparse type: a finite float for which ``ok(v)`` holds (the error names the option and ``allowed``)."""

    def parse(text: str) -> float:
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be a number, got {text!r}") from None
        if not math.isfinite(v) or not ok(v):
            raise argparse.ArgumentTypeError(f"{name} must be {allowed}, got {text!r}")
        return v

    return parse


def positive_float(name: str):
    """An argparse type: a finite number > 0 (the error names the option)."""
    return _number(name, "a finite number > 0", lambda v: v > 0)


def non_negative_float(name: str):
    """An argparse type: a finite number >= 0."""
    return _number(name, "a finite number >= 0", lambda v: v >= 0)


def finite_float(name: str):
    """An argparse type: a finite number."""
    return _number(name, "finite", lambda v: True)


def positive_int(name: str):
    """An argparse type: an integer >= 1."""
    return _integer(name, 1)


def non_negative_int(name: str):
    """An argparse type: an integer >= 0."""
    return _integer(name, 0)


def _integer(name: str, low: int):
    def parse(text: str) -> int:
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be an integer, got {text!r}") from None
        if v < low:
            raise argparse.ArgumentTypeError(f"{name} must be >= {low}, got {v}")
        return v

    return parse


def output_path(option: str, path: str) -> Path:
    """Check that an output file can be written (its folder exists or can be made)."""
    p = Path(path)
    if p.exists() and p.is_dir():
        raise InputError(f"{option}: {path!r} is a folder; expected a file path")
    return p


def load_run_design(args):
    """The design of a ``simulate``/``verify`` run: ``args.design`` loaded, its output paths
    (``--json``, ``--plot``) checked before any work, then ``--pose K`` and ``--winding MM`` applied."""
    from cr_design.io import load_design

    design = apply_model_calibration(load_design(args.design), getattr(args, "calibration", None))
    if args.json and args.json != "-":
        output_path("--json", args.json)
    if args.plot:
        output_path("--plot", args.plot)
    if args.pose is not None:
        design = design.at_pose(args.pose)
    if args.winding is not None:
        design.check_winding(args.winding, field_name="--winding")
        design = design.with_winding(args.winding)
    return design


def add_calibration_argument(p, pulley: bool = False) -> None:
    """``--calibration FILE``: a model calibration (``cr-design calibrate``); with ``pulley`` also
    a pulley calibration (``hw calibrate``), the option then given once per file."""
    if pulley:
        p.add_argument("--calibration", action="append", metavar="FILE",
                       help="calibration file: the pulley's (hw calibrate) and/or the model's (cr-design calibrate: "
                            "friction, winding offset and scale); repeat for both")
    else:
        p.add_argument("--calibration", metavar="FILE",
                       help="model calibration file (cr-design calibrate): friction, rigid discs, E, disc mass")


def apply_model_calibration(design, path: str | None):
    """``design`` with the model calibration file ``path`` applied (unchanged for None)."""
    if path is None:
        return design
    from cr_design.calibration import apply_calibration, load_calibration_files

    _, cal = load_calibration_files(path, pulley=False)
    return apply_calibration(design, cal)


def announce_first_compile(kernels: list | None = None) -> None:
    """One line on stderr when a batched kernel the command needs is about to be compiled (once per
    installation): ``kernels`` (Numba dispatchers; default the frictionless sweep's)."""
    import sys

    from cr_design.models.batch.shapes import kernel_cached

    if kernels is None:
        from cr_design.models.batch.sweep_kernel import sweep_many

        kernels = [sweep_many]
    if not all(kernel_cached(k) for k in kernels):
        print("cr-design: compiling the batched solver for this installation (once; about 1-3 min) ...",
              file=sys.stderr, flush=True)
