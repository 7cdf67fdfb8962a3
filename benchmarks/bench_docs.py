"""How long the documentation takes: the tutorial notebook executed in a fresh kernel, and
``mkdocs build --strict``. Prints wall times in seconds.

    python benchmarks/bench_docs.py [--save]     # --save writes the executed notebook back (outputs)
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--save", action="store_true", help="write the executed notebook to docs/tutorial.ipynb")
    args = parser.parse_args()
    import nbformat
    from nbclient import NotebookClient

    path = ROOT / "docs" / "tutorial.ipynb"
    nb = nbformat.read(path, as_version=4)
    t0 = time.perf_counter()
    NotebookClient(nb, timeout=600, startup_timeout=300, kernel_name="python3",
                   resources={"metadata": {"path": str(ROOT)}}).execute()  # a loaded machine starts kernels slowly
    print(f"tutorial.ipynb   executed in {time.perf_counter() - t0:6.1f} s ({len(nb.cells)} cells)")
    if args.save:
        nbformat.write(nb, path)
    t0 = time.perf_counter()
    out = ROOT / "site"
    subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "--quiet", "--site-dir", str(out)],
                   cwd=ROOT, check=True)
    print(f"mkdocs --strict  built in    {time.perf_counter() - t0:6.1f} s -> {out}")


if __name__ == "__main__":
    main()
