"""The import structure of ``sim/`` and ``osmc/``: no cycles, one public API.

The graph is read from the source with :mod:`ast`, not by importing: every ``import x``,
``from x import y`` (``y`` a submodule or a name of ``x``), relative ``from . import y``
and ``importlib.import_module("literal")``, at module level, inside functions and under
``if TYPE_CHECKING:`` alike. An import inside a function is still an edge: it makes the
two modules depend on each other's names at run time, and a cycle through it is a cycle
a refactoring has to reason about. A package's ``__init__`` counts as the module of the
package, and importing a submodule is an edge to it and to each package above it (whose
``__init__`` runs first); no exception is made for a package's ``__init__`` importing its
own submodules. ``import_module`` of a computed name cannot be read; the modules that
import a package's modules that way (:data:`REGISTRIES`) get an edge to each of them.
"""

from __future__ import annotations

import ast
import importlib
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PACKAGES = ("sim", "osmc")


@dataclass(frozen=True)
class Edge:
    source: str
    target: str
    path: str
    line: int
    text: str

    def __str__(self) -> str:
        return f"{self.source} -> {self.target}  ({self.path}:{self.line}: {self.text})"


def modules() -> dict[str, Path]:
    """Every module of PACKAGES by its dotted name (a package by its own name)."""
    out = {}
    for package in PACKAGES:
        for path in sorted((ROOT / package).rglob("*.py")):
            parts = path.relative_to(ROOT).with_suffix("").parts
            if parts[-1] == "__init__":
                parts = parts[:-1]
            out[".".join(parts)] = path
    return out


def _base(name: str, path: Path, level: int, module: str | None) -> str:
    """The absolute module of ``from <level dots><module> import ...`` in ``name``."""
    if level == 0:
        return module or ""
    package = name.split(".") if path.name == "__init__.py" else name.split(".")[:-1]
    package = package[: len(package) - (level - 1)]
    return ".".join([*package, module] if module else package)


def _literal_import_module(node: ast.Call) -> str | None:
    """The name of ``importlib.import_module("x")`` / ``import_module("x")``, else None."""
    func = node.func
    called = func.attr if isinstance(func, ast.Attribute) else getattr(func, "id", None)
    if called != "import_module" or not node.args:
        return None
    arg = node.args[0]
    return arg.value if isinstance(arg, ast.Constant) and isinstance(arg.value, str) else None


def imports(name: str, path: Path, known: dict[str, Path]) -> Iterator[Edge]:
    """The edges from module ``name`` (at ``path``) to modules in ``known``."""
    source = path.read_text()
    lines = source.splitlines()
    rel = path.relative_to(ROOT).as_posix() if path.is_relative_to(ROOT) else str(path)

    def edge(target: str, node: ast.AST) -> Iterator[Edge]:
        # The module and every package above it that is ours (``import a.b.c`` runs the
        # ``__init__`` of ``a`` and ``a.b`` first).
        text = lines[node.lineno - 1].strip()
        while target:
            if target in known and target != name:
                yield Edge(name, target, rel, node.lineno, text)
            target = target.rpartition(".")[0]

    for node in ast.walk(ast.parse(source, filename=str(path))):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield from edge(alias.name, node)
        elif isinstance(node, ast.ImportFrom):
            base = _base(name, path, node.level, node.module)
            for alias in node.names:
                sub = f"{base}.{alias.name}"
                yield from edge(sub if sub in known else base, node)
        elif isinstance(node, ast.Call):
            target = _literal_import_module(node)
            if target is not None and not target.startswith("."):
                yield from edge(target, node)


# The modules that import a package's modules by a computed name, found at run time: the
# scenario registry (sim.scenarios) each module of sim/scenarios, osmc.catalogue each
# published module. Each gets an edge to every module of that package, so that a cycle
# through them is seen too.
REGISTRIES = {"sim.scenarios": "sim.scenarios", "osmc.catalogue": "osmc.published"}


def graph() -> dict[str, list[Edge]]:
    known = modules()
    edges = {name: list(imports(name, path, known)) for name, path in known.items()}
    for registry, package in REGISTRIES.items():
        path = known[registry].relative_to(ROOT).as_posix()
        for name in known:
            if name.startswith(package + ".") and "." not in name[len(package) + 1 :]:
                edges[registry].append(Edge(registry, name, path, 0, "imported by name"))
    return edges


def cycles(edges: dict[str, list[Edge]]) -> list[list[Edge]]:
    """One cycle (its edges, in order) per strongly connected component of more than one
    module (Tarjan's algorithm, iterative)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    on_stack: set[str] = set()
    stack: list[str] = []
    components: list[set[str]] = []
    counter = 0
    for root in edges:
        if root in index:
            continue
        work = [(root, iter(edges[root]))]
        index[root] = low[root] = counter
        counter += 1
        stack.append(root)
        on_stack.add(root)
        while work:
            node, it = work[-1]
            for e in it:
                if e.target not in index:
                    index[e.target] = low[e.target] = counter
                    counter += 1
                    stack.append(e.target)
                    on_stack.add(e.target)
                    work.append((e.target, iter(edges[e.target])))
                    break
                if e.target in on_stack:
                    low[node] = min(low[node], index[e.target])
            else:
                work.pop()
                if work:
                    parent = work[-1][0]
                    low[parent] = min(low[parent], low[node])
                if low[node] == index[node]:
                    component = set()
                    while True:
                        m = stack.pop()
                        on_stack.discard(m)
                        component.add(m)
                        if m == node:
                            break
                    if len(component) > 1:
                        components.append(component)
    return [_a_cycle(edges, c) for c in components]


def _a_cycle(edges: dict[str, list[Edge]], component: set[str]) -> list[Edge]:
    """A shortest cycle through the component's first module (breadth first)."""
    start = min(component)
    came: dict[str, Edge] = {}
    frontier = [start]
    while frontier:
        nxt = []
        for node in frontier:
            for e in edges[node]:
                if e.target not in component:
                    continue
                if e.target == start:
                    path = [e]
                    while path[0].source != start:
                        path.insert(0, came[path[0].source])
                    return path
                if e.target not in came:
                    came[e.target] = e
                    nxt.append(e.target)
        frontier = nxt
    raise AssertionError(f"no cycle through {start} in {sorted(component)}")


def test_the_graph_reads_every_kind_of_import(tmp_path):
    edges = graph()

    def targets(name: str) -> set[str]:
        return {e.target for e in edges[name]}

    # A function-level import (the runner's backends, named in backend_module), a
    # submodule of ``from package import module``, and a TYPE_CHECKING import.
    assert {"sim.backends.analytic", "sim.backends.mujoco"} <= targets("sim.runner")
    assert "sim.prepared" in targets("sim.backends.analytic")
    assert "sim.scenario" in targets("sim.prepared")
    # Relative imports, a literal import_module and a computed one (no edge), in a module
    # ``sim.x`` of a scratch package.
    known = dict.fromkeys(("sim", "sim.a", "sim.b", "sim.c", "sim.d", "sim.x"), tmp_path)
    scratch = tmp_path / "x.py"
    scratch.write_text(
        "import importlib\n"
        "from . import b\n"
        "from .c import f\n"
        "def g(name):\n"
        "    importlib.import_module('sim.a')\n"
        "    importlib.import_module(f'sim.{name}')\n"
    )
    got = {e.target for e in imports("sim.x", scratch, known)}
    assert got == {"sim", "sim.a", "sim.b", "sim.c"}


@pytest.mark.parametrize("package", PACKAGES)
def test_no_import_cycles(package):
    """No cycle through a module of ``package``, each listed with its import lines."""
    found = [c for c in cycles(graph()) if any(e.source.split(".")[0] == package for e in c)]
    report = "\n\n".join(
        f"cycle {' -> '.join([c[0].source, *(e.target for e in c)])}:\n"
        + "\n".join(f"  {e}" for e in c)
        for c in found
    )
    assert not found, f"{len(found)} import cycle(s) through {package}/:\n\n{report}"


def test_api_names_resolve_to_their_modules_objects():
    import sim.api

    assert len(set(sim.api.__all__)) == len(sim.api.__all__)
    assert set(sim.api.__all__) == set(sim.api._HOME)
    for name in sim.api.__all__:
        home = importlib.import_module(sim.api._HOME[name])
        assert getattr(sim.api, name) is getattr(home, name), name
    with pytest.raises(AttributeError):
        _ = sim.api.no_such_name


def test_api_table_is_what_its_type_checking_imports_say():
    """The table sim.api reads its names from and the imports the graph (and a type
    checker) sees are the same: every name from the same module."""
    tree = ast.parse((ROOT / "sim" / "api.py").read_text())
    block = next(n for n in tree.body if isinstance(n, ast.If))
    assert ast.unparse(block.test) == "TYPE_CHECKING"
    imported = {a.name: n.module for n in block.body for a in n.names}
    import sim.api

    assert imported == sim.api._HOME


def test_api_imports_nothing_of_the_cli_and_nothing_heavy():
    import subprocess
    import sys

    assert "sim.cli" not in {e.target for e in graph()["sim.api"]}
    code = "import sys, sim.api; print(sorted(m for m in sys.modules if m[:4] in ('sim.', 'mujo')))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "['sim.api']"


def test_the_cli_does_not_import_reproduce_at_module_level():
    tree = ast.parse((ROOT / "sim" / "cli.py").read_text())
    top = {
        alias.name if isinstance(node, ast.Import) else f"{node.module}.{alias.name}"
        for node in tree.body
        if isinstance(node, ast.Import | ast.ImportFrom)
        for alias in node.names
    }
    assert not {t for t in top if t.startswith(("sim.reproduce", "sim.api"))}, top
