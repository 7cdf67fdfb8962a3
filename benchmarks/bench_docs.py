"""How long the documentation takes: the tutorial notebook executed in a fresh kernel, and
``mkdocs build --strict``. Prints wall times in seconds.

    python benchmarks/bench_docs.py [--save]     # --save writes the executed notebook back (outputs)
    python benchmarks/bench_docs.py --json benchmarks/results/bench_docs.json   # for docs/benchmarks.md
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from record import Record, add_json_option

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--save", action="store_true", help="write the executed notebook to docs/tutorial.ipynb")
    add_json_option(parser)
    args = parser.parse_args()
    rec = Record("bench_docs", "Documentation: tutorial notebook and mkdocs build")
    import nbformat
    from nbclient import NotebookClient

    path = ROOT / "docs" / "tutorial.ipynb"
    nb = nbformat.read(path, as_version=4)
    t0 = time.perf_counter()
    NotebookClient(nb, timeout=600, startup_timeout=300, kernel_name="python3",
                   resources={"metadata": {"path": str(ROOT)}}).execute()  # a loaded machine starts kernels slowly
    nb_s = time.perf_counter() - t0
    print(f"tutorial.ipynb   executed in {nb_s:6.1f} s ({len(nb.cells)} cells)")
    rec.figure("tutorial.ipynb executed in a fresh kernel", round(nb_s, 1), "s wall", f"{len(nb.cells)} cells")
    if args.save:
        nbformat.write(nb, path)
    with tempfile.TemporaryDirectory() as out:
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "--quiet", "--site-dir", out],
                       cwd=ROOT, check=True, env={**os.environ, "NO_MKDOCS_2_WARNING": "1"})
        docs_s = time.perf_counter() - t0
    print(f"mkdocs --strict  built in    {docs_s:6.1f} s (into a temporary folder)")
    rec.figure("mkdocs build --strict", round(docs_s, 1), "s wall")
    rec.write(args.json)


if __name__ == "__main__":
    main()
