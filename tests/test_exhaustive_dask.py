"""`cr-design exhaustive` on a real Dask cluster: a scheduler and two worker processes over TCP on
this machine, started here; one worker is killed mid-run. The run must end at the certified
optimum of the grid (data/grid_optima.json) with every point evaluated and none failed.
"""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

distributed = pytest.importorskip("distributed")

ROOT = Path(__file__).resolve().parents[1]
KEY, TARGET, STUDY = "table4_b0606", "inchworm:b=0.606", "penetration-2"


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _start(args: list[str], log: Path) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", *args], stdout=log.open("w"), stderr=subprocess.STDOUT,
                            start_new_session=True)


def _wait_for_workers(address: str, n: int, timeout_s: float = 60.0) -> None:
    with distributed.Client(address, timeout=timeout_s) as client:
        client.wait_for_workers(n, timeout=timeout_s)


def _stop(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGKILL)
    proc.wait(timeout=30)


@pytest.mark.slow
def test_exhaustive_on_a_dask_cluster_survives_a_killed_worker(tmp_path):
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    scheduler = _start(["distributed.cli.dask_scheduler", "--host", "127.0.0.1", "--port", str(port),
                        "--no-dashboard"], tmp_path / "scheduler.log")
    workers: list[subprocess.Popen] = []
    try:
        for k in range(2):
            workers.append(_start(["distributed.cli.dask_worker", address, "--nthreads", "1", "--nworkers", "1",
                                   "--no-nanny", "--no-dashboard"], tmp_path / f"worker{k}.log"))
        _wait_for_workers(address, 2)
        out = tmp_path / "run"
        # small units, so that the run has many of them and the kill lands in its middle
        run = subprocess.Popen([sys.executable, "-m", "cr_design", "exhaustive", "--target", TARGET, "--study", STUDY,
                                "--scheduler", address, "--chunk", "60", "--out", str(out), "--no-progress"],
                               stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, cwd=ROOT)
        units = out / "units"
        deadline = time.monotonic() + 240
        while not (units.is_dir() and len(list(units.glob("*.json"))) >= 5):
            assert run.poll() is None, run.stdout.read()
            assert time.monotonic() < deadline, "no unit finished in 240 s"
            time.sleep(0.05)
        _stop(workers[0])  # killed mid-run: its tasks go to the other worker
        done_at_kill = len(list(units.glob("*.json")))
        output, _ = run.communicate(timeout=600)
        assert run.returncode == 0, output
        report = json.loads((out / "report.json").read_text())
        n_units = len(list(units.glob("*.json")))
        assert done_at_kill < n_units, "the kill came after the last unit"
        want = json.loads((ROOT / "data" / "grid_optima.json").read_text())["optima"][KEY]
        assert report["evaluated"] == want["evaluated"] and report["failed"] == 0
        assert report["E_percent"] == pytest.approx(want["E_percent"], rel=1e-9)
        design = json.loads((out / "design.json").read_text())
        assert design["segments_mm"] == want["segments_mm"] and design["crossings"] == want["crossings"]
    finally:
        for w in workers:
            _stop(w)
        _stop(scheduler)
