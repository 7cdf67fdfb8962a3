"""The cache of built topologies (`cr_design.models.reduced.compiled`) is bounded by what it holds."""

from __future__ import annotations

from dataclasses import replace

from cr_design.design import Design, Tendon
from cr_design.models import ReducedConfig, ReducedModel
from cr_design.models.reduced import compiled


def _designs(mu: float = 0.0) -> list[Design]:
    return [Design(segments_mm=(40.0,) * n, winding_mm=5.0, tendon=Tendon(friction_coefficient=mu)) for n in (1, 2, 3)]


def test_each_topology_accounts_for_what_its_builds_hold(monkeypatch):
    monkeypatch.setattr(compiled, "_CACHE", compiled.OrderedDict())
    model = ReducedModel(ReducedConfig(resolution_mm=10.0))
    model.solve(_designs()[1])
    (comp,) = compiled._CACHE.values()
    frictionless = comp.bytes
    assert frictionless >= compiled.FLOOR_READOUT * comp.readout.n_instructions()
    model.solve(replace(_designs()[1], tendon=Tendon(friction_coefficient=0.2)))
    assert comp.bytes > frictionless  # the friction functions are held by (and counted with) the topology
    assert compiled.held_bytes() == comp.bytes


def test_the_cache_keeps_the_topologies_that_fit_its_memory_bound(monkeypatch):
    """Bounded in bytes, the cache drops the least recently used topologies (and their friction
    functions with them) and keeps the one in use; an evicted one is rebuilt with the same answer."""
    monkeypatch.setattr(compiled, "_CACHE", compiled.OrderedDict())
    model = ReducedModel(ReducedConfig(resolution_mm=10.0))
    first = [model.solve(d) for d in _designs(0.2)]
    assert compiled.kept() == 3
    monkeypatch.setattr(compiled, "CACHE_BYTES", 1)  # room for none: only the one in use stays
    monkeypatch.setattr(compiled, "_CACHE", compiled.OrderedDict())
    model = ReducedModel(ReducedConfig(resolution_mm=10.0))
    again = [model.solve(d) for d in _designs(0.2)]
    assert compiled.kept() == 1
    assert next(iter(compiled._CACHE.values())).topology.n_segments == 3
    for a, b in zip(first, again):
        assert a.converged and b.converged and abs(a.tip_mm - b.tip_mm).max() < 1e-9


def test_more_topologies_than_the_cap_keep_at_most_the_cap_and_free_the_rest(monkeypatch):
    """N topologies past the cap keep at most the cap built, and an evicted topology (with its
    friction functions) is freed: nothing else in the model (warm starts, prepared designs) keeps
    its CasADi functions alive, so the process's memory stays bounded by the cache's."""
    import gc
    import weakref

    monkeypatch.setattr(compiled, "CACHE_SIZE", 2)
    monkeypatch.setattr(compiled, "_CACHE", compiled.OrderedDict())
    model = ReducedModel(ReducedConfig(resolution_mm=10.0))
    built = []
    for d in _designs(0.2) + [Design(segments_mm=(40.0,) * 4, winding_mm=5.0, tendon=Tendon(friction_coefficient=0.2))]:
        assert model.solve(d).converged
        assert compiled.kept() <= 2
        built.append(weakref.ref(compiled._CACHE[next(reversed(compiled._CACHE))]))
    gc.collect()
    assert [ref() is None for ref in built] == [True, True, False, False]
