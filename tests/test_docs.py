"""The documentation site builds with ``mkdocs build --strict`` (every page, link and API
reference entry resolves; a docstring mkdocstrings cannot read fails the build)."""

from __future__ import annotations

import os
import subprocess
import sys

import yaml

from tests.conftest import ROOT


def test_mkdocs_build_strict(tmp_path):
    site = tmp_path / "site"
    proc = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "--quiet", "--site-dir", str(site)],
                          cwd=ROOT, capture_output=True, text=True, env={**os.environ, "NO_MKDOCS_2_WARNING": "1"})
    assert proc.returncode == 0, proc.stderr[-4000:]
    api = (site / "reference" / "api" / "index.html").read_text()
    for name in ("make_target", "load_design", "simulate", "verify_design", "optimize_design", "build_sheet",
                 "measure_shape"):
        assert f'id="cr_design.api.{name}"' in api, name
    assert (site / "tutorial.ipynb").is_file() and (site / "img" / "reproduce" / "fig7.png").is_file()


def test_every_page_is_in_the_nav():
    cfg = yaml.load((ROOT / "mkdocs.yml").read_text(), Loader=yaml.BaseLoader)

    def pages(node):
        if isinstance(node, str):
            yield node
        elif isinstance(node, list):
            for item in node:
                yield from pages(item)
        elif isinstance(node, dict):
            for v in node.values():
                yield from pages(v)

    listed = set(pages(cfg["nav"]))
    found = {str(p.relative_to(ROOT / "docs")) for p in (ROOT / "docs").rglob("*.md")}
    assert found - listed == set() and listed - found == set()



def test_product_text_names_features_not_work_tickets():
    import re

    pattern = re.compile(r"\b(issue|ticket)s? #?\d+", re.I)
    files = [*(ROOT / "cr_design").rglob("*.py"), *(ROOT / "cr_design").rglob("*.html"), *(ROOT / "studies").glob("*.py"),
             *(ROOT / "docs").rglob("*.md"), ROOT / "README.md", *(ROOT / "benchmarks").glob("*.py")]
    hits = [f"{p.relative_to(ROOT)}:{n}" for p in files for n, line in enumerate(p.read_text().splitlines(), 1)
            if pattern.search(line)]
    assert hits == []
