"""The progress bar (tqdm underneath): counts, text, silence, and the count setter."""

from __future__ import annotations

import io

from cr_design.progress import Progress


def test_bar_shows_label_count_and_text():
    out = io.StringIO()
    with Progress(3, "optimize", stream=out, min_interval_s=0.0) as bar:
        for k in range(3):
            bar.update(1, f"gen {k + 1} best E 2.{k} %")
    text = out.getvalue()
    assert "optimize" in text and "3/3" in text and "gen 3 best E 2.2 %" in text
    assert bar.count == 3


def test_disabled_bar_writes_nothing_but_counts():
    out = io.StringIO()
    with Progress(5, "wind", enabled=False, stream=out) as bar:
        bar.update(2)
        bar.count = 4
    assert out.getvalue() == "" and bar.count == 4


def test_count_setter_resumes_a_bar():
    out = io.StringIO()
    with Progress(10, "optimize", stream=out, min_interval_s=0.0) as bar:
        bar.count = 7  # a resumed run starts at its checkpoint's generation
        bar.update(1)
    assert bar.count == 8 and "8/10" in out.getvalue()


def test_unknown_total():
    out = io.StringIO()
    with Progress(None, "sweep", stream=out, min_interval_s=0.0) as bar:
        bar.update(4, "w = 12 mm")
    assert "sweep" in out.getvalue() and "4" in out.getvalue()


def test_a_bar_starts_no_thread():
    """A thread would make the optimizer's process pool fork-unsafe (it then starts by forkserver)."""
    import subprocess
    import sys

    code = ("import io, threading\n"
            "from cr_design.progress import Progress\n"
            "with Progress(3, 'optimize', stream=io.StringIO()) as a, Progress(3, 'quiet', enabled=False) as b:\n"
            "    a.update(1); b.update(1)\n"
            "    print(threading.active_count())\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.split() == ["1"]
