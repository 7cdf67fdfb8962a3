"""`PlotAhead`: the optimize command's figures drawn by a child forked at its start."""

from __future__ import annotations

import os
import sys

import pytest

from cr_design.cli.plot_ahead import PlotAhead
from cr_design.errors import InputError


def _write_pid(path: str) -> None:
    with open(path, "w") as fh:
        fh.write(str(os.getpid()))


def _fail(what: str) -> None:
    raise InputError(f"{what}: cannot write")


@pytest.mark.skipif(sys.platform != "linux", reason="forks on Linux only")
def test_the_job_runs_in_the_child_and_its_error_is_raised_here(tmp_path):
    with PlotAhead() as plots:
        plots.run(_write_pid, str(tmp_path / "pid"))
    assert int((tmp_path / "pid").read_text()) != os.getpid()  # drawn by the child
    with PlotAhead() as plots, pytest.raises(InputError, match="shape.png: cannot write"):
        plots.run(_fail, "shape.png")


@pytest.mark.skipif(sys.platform != "linux", reason="forks on Linux only")
def test_a_dead_child_leaves_the_job_to_this_process(tmp_path):
    with PlotAhead() as plots:
        plots._proc.kill()
        plots._proc.join()
        plots.run(_write_pid, str(tmp_path / "pid"))
    assert int((tmp_path / "pid").read_text()) == os.getpid()
