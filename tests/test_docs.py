"""The documentation site builds with ``mkdocs build --strict`` and prints no warning (every page,
link and API reference entry resolves; a docstring mkdocstrings cannot read, or a parameter without
a type, fails the build); no API page shows a raw Sphinx role; docs/benchmarks.md is what
benchmarks/make_docs.py makes from the committed results."""

from __future__ import annotations

import os
import re
import subprocess
import sys

import pytest
import yaml

from tests.conftest import ROOT

#: A Sphinx role as it shows when mkdocstrings renders it as Markdown: ``:class:`` before a code span.
RAW_ROLE = re.compile(r":(mod|class|func|meth|data|attr|obj|exc):(`|<code>)")


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    """The site, built once, and everything the build printed (no ``--quiet``: warnings show)."""
    out = tmp_path_factory.mktemp("site")
    proc = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(out)],
                          cwd=ROOT, capture_output=True, text=True, env={**os.environ, "NO_MKDOCS_2_WARNING": "1"})
    return out, proc


def test_mkdocs_build_strict_prints_no_warning(site):
    out, proc = site
    printed = (proc.stdout + proc.stderr).splitlines()
    warnings = [line for line in printed if "WARNING" in line]
    assert proc.returncode == 0 and warnings == [], "\n".join(warnings or printed[-40:])


def test_api_pages_render(site):
    out, proc = site
    assert proc.returncode == 0, proc.stderr[-4000:]
    api = (out / "reference" / "api" / "index.html").read_text()
    for name in ("make_target", "load_design", "simulate", "verify_design", "optimize_design", "build_sheet",
                 "measure_shape"):
        assert f'id="cr_design.api.{name}"' in api, name
    assert (out / "tutorial.ipynb").is_file() and (out / "img" / "reproduce" / "fig7.png").is_file()


def test_no_api_page_shows_a_sphinx_role(site):
    out, _ = site
    pages = sorted((out / "reference").rglob("*.html"))
    assert pages
    hits = [f"{p.relative_to(out)}: {m.group(0)}" for p in pages for m in RAW_ROLE.finditer(p.read_text())]
    assert hits == [], "\n".join(hits[:20])


def test_benchmarks_page_is_generated_from_the_results():
    proc = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "make_docs.py"), "--check"], cwd=ROOT,
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout + proc.stderr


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


def test_readme_is_a_front_page_whose_links_resolve():
    import re

    readme = (ROOT / "README.md").read_text()
    assert len(readme.splitlines()) <= 250, "README.md is a front page: at most 250 lines; move the rest to docs/"
    links = [m.group(1) for m in re.finditer(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", readme) if "://" not in m.group(1)]
    assert links and [p for p in links if not (ROOT / p).exists()] == []
