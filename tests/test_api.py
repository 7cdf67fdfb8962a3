"""The public API ``import cr_design as cr``: every function's docstring example runs, and the
package import stays light."""

from __future__ import annotations

import doctest
import subprocess
import sys

import pytest

import cr_design
import cr_design.api
from tests.conftest import ROOT

NAMES = ["make_target", "load_design", "save_design", "simulate", "verify_design", "optimize_design", "build_sheet", "measure_shape",
         "target_error", "data_path"]


@pytest.mark.parametrize("name", NAMES)
def test_public_function_is_exported_and_documented(name):
    fn = getattr(cr_design, name)
    assert fn is getattr(cr_design.api, name) and name in cr_design.__all__
    assert fn.__doc__ and (">>>" in fn.__doc__ or "example" in fn.__doc__.lower())


def _examples():
    finder = doctest.DocTestFinder()
    return [t for t in finder.find(cr_design.api, "cr_design.api") if t.examples]


@pytest.mark.parametrize("test", _examples(), ids=lambda t: t.name.rsplit(".", 1)[-1])
def test_docstring_example(test):
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    runner.run(test)
    result = runner.summarize(verbose=False)
    assert result.failed == 0, f"{test.name}: {result.failed} of {result.attempted} examples failed"


def test_every_function_with_a_docstring_example_runs():
    have = {t.name.rsplit(".", 1)[-1] for t in _examples()}
    assert set(NAMES) - {"target_error"} <= have  # target_error's example is simulate's


def test_import_stays_light():
    code = ("import sys, cr_design as cr; heavy = [m for m in ('casadi', 'exudyn', 'matplotlib', 'PIL', 'scipy', "
            "'serial', 'tqdm') if m in sys.modules]; print(heavy)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, check=True).stdout
    assert out.strip() == "[]"


def test_bad_input_is_an_input_error():
    with pytest.raises(cr_design.InputError, match="target"):
        cr_design.make_target("no-such-target", 180.0)
    design = cr_design.load_design(cr_design.data_path("designs", "table2_circle.json"))
    with pytest.raises(cr_design.InputError, match="winding_mm"):
        cr_design.simulate(design, winding_mm=1e4)
    with pytest.raises(cr_design.InputError, match="exactly one"):
        cr_design.measure_shape(design)
