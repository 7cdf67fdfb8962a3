"""The optional C code generation of the fast path gives the same shapes (and falls back without a compiler)."""

from __future__ import annotations

import numpy as np
import pytest

from cr_design.design import Design
from cr_design.models import ReducedConfig, ReducedModel
from cr_design.models.reduced import codegen


@pytest.mark.parametrize("crossings", [(), (2,)])
def test_compiled_fast_path_matches_the_casadi_one(crossings, tmp_path, monkeypatch):
    if codegen.compiler() is None:
        pytest.skip("no C compiler")
    monkeypatch.setenv("CR_DESIGN_CACHE", str(tmp_path))
    d = Design(segments_mm=(40.0, 30.0, 50.0), crossings=crossings, winding_mm=12.0)
    a = ReducedModel(ReducedConfig(resolution_mm=10.0, codegen=True, solver="newton")).solve(d)
    b = ReducedModel(ReducedConfig(resolution_mm=10.0, solver="newton")).solve(d)
    assert a.converged and b.converged
    assert np.abs(a.xy_mm - b.xy_mm).max() < 1e-8 and a.tension_N == pytest.approx(b.tension_N, rel=1e-9)
    libs = sorted(p.name for p in (tmp_path / "casadi").glob("*.so"))
    assert len(libs) == 2 and libs[0].startswith("shoot_full_") and libs[1].startswith("shoot_r_")
    again = ReducedModel(ReducedConfig(resolution_mm=10.0, codegen=True, solver="newton", max_iter=61)).solve(d)
    assert sorted(p.name for p in (tmp_path / "casadi").glob("*.so")) == libs  # cached, not rebuilt
    assert np.abs(again.xy_mm - a.xy_mm).max() < 1e-8


def test_without_a_compiler_the_casadi_functions_are_used(monkeypatch, tmp_path):
    monkeypatch.setenv("CR_DESIGN_CACHE", str(tmp_path))
    monkeypatch.setattr(codegen, "compiler", lambda: None)
    d = Design(segments_mm=(40.0, 30.0, 50.0, 20.0), winding_mm=12.0)
    sh = ReducedModel(ReducedConfig(resolution_mm=10.0, codegen=True, max_iter=59)).solve(d)
    assert sh.converged and not (tmp_path / "casadi").exists()
