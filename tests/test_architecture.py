"""The package's import graph (read with ``ast``, never imported): no circle, and the
layering of docs/architecture.md (the law's ``control`` imports neither a plant nor the
recorder)."""

from __future__ import annotations

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "formation_ctrl"


def _modules(package: Path) -> dict[str, Path]:
    """Dotted module name -> file, for every module of ``package`` (a package is its
    ``__init__``)."""
    mods = {}
    for path in package.rglob("*.py"):
        parts = list(path.relative_to(package.parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        mods[".".join(parts)] = path
    return mods


def _imported(path: Path, name: str, known: set[str]) -> set[str]:
    """The modules of ``known`` that ``name`` (at ``path``) imports anywhere in its body —
    inside functions too, not under ``if TYPE_CHECKING`` — leaving out its own ancestor
    packages (Python has run those before it, so they never close a circle)."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    typing_only = {
        id(sub)
        for node in ast.walk(tree)
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test)
        for sub in ast.walk(node)
    }
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found = set()
    for node in ast.walk(tree):
        if id(node) in typing_only:
            continue
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                up = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join([*up, *([node.module] if node.module else [])])
            found.add(base)
            found.update(f"{base}.{alias.name}" for alias in node.names)
    ancestors = {".".join(name.split(".")[:k]) for k in range(1, name.count(".") + 1)}
    return {m for m in found if m in known and m != name and m not in ancestors}


def import_graph(package: Path) -> dict[str, set[str]]:
    mods = _modules(package)
    return {name: _imported(path, name, set(mods)) for name, path in mods.items()}


def circles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan), sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    found: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while not component or component[-1] != v:
                component.append(stack.pop())
            if len(component) > 1:
                found.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return sorted(found)


def test_the_package_imports_without_a_circle():
    graph = import_graph(PACKAGE)
    assert len(graph) > 100 and sum(map(len, graph.values())) > 300  # it did read the tree
    assert circles(graph) == []


def test_the_law_imports_no_plant_and_no_recorder():
    graph = import_graph(PACKAGE)
    law = ["formation_ctrl", "control"]
    control = {m: deps for m, deps in graph.items() if m.split(".")[:2] == law}
    assert control
    for module, deps in control.items():
        bad = {d for d in deps if d.split(".")[1] in ("plants", "recording")}
        assert not bad, f"{module} imports {sorted(bad)}"


def test_a_circle_through_a_function_level_import_is_found(tmp_path: Path) -> None:
    """As runner/run.py and runner/continuous.py were: one imports the other at the top,
    the other imports it back inside a function; a TYPE_CHECKING import is no circle."""
    pkg = tmp_path / "pkg"
    (pkg / "sub").mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "sub" / "__init__.py").write_text("from pkg.sub import a\n")
    (pkg / "sub" / "a.py").write_text("from pkg.sub.b import g\n")
    (pkg / "sub" / "b.py").write_text("def g():\n    from pkg.sub.a import x\n")
    (pkg / "c.py").write_text(
        "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from pkg.d import y\n"
    )
    (pkg / "d.py").write_text("from . import c\n")
    assert circles(import_graph(pkg)) == [["pkg.sub.a", "pkg.sub.b"]]
