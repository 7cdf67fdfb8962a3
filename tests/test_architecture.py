"""The package's shape: imports run one way (no circle), modules stay small, the optimizer core does no I/O.

The import graph is read from the source with :mod:`ast` (every ``import`` statement, also inside
functions, since a lazy import is still a dependency), so the test sees what a reader sees.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "cr_design"
#: The longest a module may be, lines.
MAX_LINES = 400


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _modules() -> dict[str, Path]:
    return {_module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}


def _imported(name: str, path: Path, known: set[str]) -> set[str]:
    """The package's modules that ``name`` (the module at ``path``) imports."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    out: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Call) and _is_import_module(node.func) and node.args:
            out.update(_dynamic_targets(node.args[0], known))
            continue
        if isinstance(node, ast.Import):
            targets = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join(anchor + ([base] if base else []))
            # "from a import b" imports the module a.b when there is one, else a name of a
            targets = [f"{base}.{alias.name}" if f"{base}.{alias.name}" in known else base for alias in node.names]
        else:
            continue
        out.update(t for t in targets if t in known and t != name)
    return out


def _is_import_module(func: ast.expr) -> bool:
    return (isinstance(func, ast.Attribute) and func.attr == "import_module") or \
        (isinstance(func, ast.Name) and func.id == "import_module")


def _dynamic_targets(arg: ast.expr, known: set[str]) -> set[str]:
    """Modules an ``importlib.import_module(arg)`` may import: a literal name, or every module
    under the literal prefix of an f-string (``f"cr_design.cli.{name}"``)."""
    if isinstance(arg, ast.Constant) and isinstance(arg.value, str):
        return {arg.value} & known
    if isinstance(arg, ast.JoinedStr) and arg.values and isinstance(arg.values[0], ast.Constant):
        prefix = str(arg.values[0].value)
        return {m for m in known if m.startswith(prefix) and "." not in m[len(prefix):]}
    return set()


def import_graph() -> dict[str, set[str]]:
    """Module -> the package's modules it imports, for every module of cr_design."""
    mods = _modules()
    known = set(mods)
    return {name: _imported(name, path, known) for name, path in mods.items()}


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components with more than one module (Tarjan), each sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    found: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                found.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


def test_cycle_finder_finds_a_circle():
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}
    assert cycles(graph) == [["a", "b", "c"]]
    assert cycles({"a": {"b"}, "b": set()}) == []


def test_graph_sees_lazy_and_dynamic_imports():
    graph = import_graph()
    assert "cr_design.models.reduced" in graph["cr_design.models"]  # the package's own import
    assert "cr_design.models.exudyn.model" in graph["cr_design.models"]  # a lazy one inside a function
    assert "cr_design.cli.hw" in graph["cr_design.cli"]  # importlib.import_module(f"cr_design.cli.{name}")


def test_no_import_circle():
    found = cycles(import_graph())
    assert found == [], "import circles: " + "; ".join(" <-> ".join(c) for c in found)


@pytest.mark.parametrize("name", sorted(_modules()))
def test_module_under_max_lines(name):
    lines = len(_modules()[name].read_text().splitlines())
    assert lines <= MAX_LINES, f"{name}: {lines} lines (at most {MAX_LINES})"


#: The optimizer's core: no file I/O and no terminal output (observers do that, wired in at the edges).
PURE_CORE = ("cr_design.optimize.optimizer", "cr_design.optimize.ga", "cr_design.optimize.fitness")
_IO_MODULES = {"sys", "os", "io", "json", "pickle", "shutil", "pathlib", "tempfile", "logging", "csv",
               "cr_design.io", "cr_design.explog", "cr_design.progress", "cr_design.plotting",
               "cr_design.optimize.checkpoint", "cr_design.optimize.observers", "cr_design.optimize.run"}
_IO_CALLS = {"open", "print", "input"}
_IO_METHODS = {"write", "writelines", "read_text", "write_text", "read_bytes", "write_bytes", "mkdir", "flush",
               "unlink", "rename", "replace_file", "savefig", "tofile", "save", "savez", "dump"}


def io_uses(source: str) -> list[str]:
    """What in ``source`` reads or writes files or the terminal (imports, calls), one line each."""
    found = []
    for node in ast.walk(ast.parse(source)):
        names: list[str] = []
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and not node.level:
            names = [node.module or ""] + [f"{node.module}.{a.name}" for a in node.names]
        found += [f"line {node.lineno}: imports {n}" for n in names
                  if any(n == m or n.startswith(m + ".") for m in _IO_MODULES)]
        if isinstance(node, ast.Call):
            f = node.func
            if isinstance(f, ast.Name) and f.id in _IO_CALLS:
                found.append(f"line {node.lineno}: calls {f.id}()")
            if isinstance(f, ast.Attribute) and f.attr in _IO_METHODS:
                found.append(f"line {node.lineno}: calls .{f.attr}()")
    return sorted(set(found))


@pytest.mark.parametrize("source, expected", [
    ("print('x')", "calls print()"),
    ("import sys\nsys.stderr.write('x')", "imports sys"),
    ("from cr_design.optimize.checkpoint import save_checkpoint", "imports cr_design.optimize.checkpoint"),
    ("def f(p):\n    p.write_text('x')", "calls .write_text()"),
    ("with open('f') as fh:\n    pass", "calls open()"),
])
def test_io_finder_finds_io(source, expected):
    assert any(expected in line for line in io_uses(source)), io_uses(source)


@pytest.mark.parametrize("name", PURE_CORE)
def test_optimizer_core_does_no_io(name):
    found = io_uses(_modules()[name].read_text())
    assert found == [], f"{name}: " + "; ".join(found)


#: The only modules at the top of models/: the package (the Model protocol, get_model, simulate)
#: and the one mesher; every model lives in its own room (reduced/, exudyn/, batch/, reference/).
MODELS_TOP = {"__init__.py", "discretization.py"}


def test_models_live_in_rooms():
    top = {p.name for p in (PACKAGE / "models").glob("*.py")}
    assert top == MODELS_TOP, f"modules at the top of models/ besides {sorted(MODELS_TOP)}: {sorted(top - MODELS_TOP)}"
    rooms = {p.name for p in (PACKAGE / "models").iterdir() if p.is_dir() and (p / "__init__.py").exists()}
    assert rooms == {"reduced", "exudyn", "batch", "reference"}


def private_uses(source: str) -> list[str]:
    """Where ``source`` reaches into another object's or module's private names, one line each:
    ``obj._name`` where obj is not ``self`` or ``cls``, and ``from cr_design.x import _name``."""
    found = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Attribute) and node.attr.startswith("_") and not node.attr.startswith("__"):
            if not (isinstance(node.value, ast.Name) and node.value.id in ("self", "cls")):
                found.append(f"line {node.lineno}: {ast.unparse(node)}")
        if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("cr_design"):
            found += [f"line {node.lineno}: imports {node.module}.{a.name}" for a in node.names
                      if a.name.startswith("_") and not a.name.startswith("__")]
    return sorted(set(found))


@pytest.mark.parametrize("source, expected", [
    ("model._last_friction.get(key)", "model._last_friction"),
    ("parser._subparsers._group_actions[0]", "parser._subparsers"),
    ("from cr_design.cli.optimize import _grid", "imports cr_design.cli.optimize._grid"),
])
def test_private_finder_finds_private_uses(source, expected):
    assert any(expected in line for line in private_uses(source)), private_uses(source)


@pytest.mark.parametrize("source", ["self._x = 1", "cls._cache.clear()", "obj.__dict__.pop('x')",
                                    "from cr_design.design import Design"])
def test_private_finder_lets_own_state_be(source):
    assert private_uses(source) == []



def test_references_are_used_only_by_tests():
    graph = import_graph()
    users = sorted(m for m, deps in graph.items() if not m.startswith("cr_design.models.reference")
                   and any(d.startswith("cr_design.models.reference") for d in deps))
    assert users == [], f"the package imports the test-only references: {users}"


@pytest.mark.parametrize("name", sorted(_modules()))
def test_no_private_access_across_modules(name):
    found = private_uses(_modules()[name].read_text())
    assert found == [], f"{name}: " + "; ".join(found)


def _function_names() -> set[str]:
    """The names of the package's module-level functions."""
    return {n.name for p in _modules().values() for n in ast.parse(p.read_text()).body
            if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef))}


def is_dispatch(source: str, functions: set[str]) -> list[str]:
    """Where ``source`` chooses what to run by a function's identity (``x is f``, ``f is not
    mod.g``, f and g among ``functions``) rather than by a declared capability."""
    found = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Compare) and any(isinstance(op, (ast.Is, ast.IsNot)) for op in node.ops):
            operands = [node.left, *node.comparators]
            if any(isinstance(o, ast.Constant) for o in operands):  # x is None, y is not True
                continue
            names = {o.id if isinstance(o, ast.Name) else o.attr for o in operands if isinstance(o, (ast.Name, ast.Attribute))}
            if names & functions:
                found.append(f"line {node.lineno}: {ast.unparse(node)}")
    return sorted(set(found))


@pytest.mark.parametrize("source, expected", [
    ("if fitness is evaluate_batch and config.polish_starts:\n    pass", "fitness is evaluate_batch"),
    ("ok = f is not batch_fitness.evaluate", "f is not batch_fitness.evaluate"),
])
def test_is_dispatch_finder_finds_it(source, expected):
    found = is_dispatch(source, {"evaluate_batch", "evaluate"})
    assert any(expected in line for line in found), found


def test_is_dispatch_finder_lets_other_identities_be():
    assert is_dispatch("if x is None or y is not True or hit[0] is not ev:\n    pass", {"evaluate"}) == []


@pytest.mark.parametrize("name", sorted(m for m in _modules() if m.startswith("cr_design.optimize")))
def test_no_identity_dispatch_in_the_optimizer(name):
    found = is_dispatch(_modules()[name].read_text(), _function_names())
    assert found == [], f"{name}: " + "; ".join(found)
