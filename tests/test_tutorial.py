"""docs/tutorial.ipynb runs from top to bottom in a fresh kernel (nbclient), without an error.

How long it takes is printed by ``python benchmarks/bench_docs.py`` (no timed test).
"""

from __future__ import annotations

import nbformat
from nbclient import NotebookClient

from tests.conftest import ROOT

NOTEBOOK = ROOT / "docs" / "tutorial.ipynb"


def test_tutorial_notebook_executes(tmp_path):
    nb = nbformat.read(NOTEBOOK, as_version=4)
    NotebookClient(nb, timeout=600, startup_timeout=300, kernel_name="python3",
                   resources={"metadata": {"path": str(ROOT)}}).execute()  # a loaded machine starts kernels slowly
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.outputs]
    assert not [o for o in outputs if o.output_type == "error"]
    text = "".join(o.get("text", "") for o in outputs if o.output_type == "stream")
    assert "agree" in text and "markers; E against the target" in text
    assert sum("image/png" in o.get("data", {}) for o in outputs) >= 2  # the target and the figures
