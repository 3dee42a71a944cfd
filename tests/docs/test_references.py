"""The repository explains itself: every file a document names exists, and every
``file.py::name`` it points at is defined there (docs/*.md, the README, the scenarios' and
benchmarks' READMEs). A rename that forgets the docs fails here."""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest
from conftest import ROOT


def _ours(path: Path) -> bool:
    """A file of the repository, not of a tool: no hidden folder (.git, .venv, the caches of
    pytest, hypothesis and ruff) and no __pycache__ on its path."""
    parts = path.relative_to(ROOT).parts
    return not any(part.startswith(".") or part == "__pycache__" for part in parts)


DOCS = sorted(
    filter(_ours, [*ROOT.glob("docs/*.md"), ROOT / "README.md", *ROOT.glob("*/README.md")]),
    key=lambda p: p.relative_to(ROOT).as_posix(),
)
# a path ending in .py / .md / .yaml / .xml, optionally ::name(::name) — the way the docs cite code
REFERENCE = re.compile(r"(?<![\w./-])((?:[\w.-]+/)*[\w.-]+\.(?:py|md|yaml|xml))((?:::\w+)*)")
# where a document's relative names are looked up, in this order
ROOTS = ("", "formation_ctrl/", "tests/", "models/", "scenarios/", "docs/", "benchmarks/")
# names that stand for the reader's own files in examples, not for files of the repository
PLACEHOLDERS = re.compile(r"(^|/)(file|mine|x|NAME|scenario|SCENARIO)\.\w+$|^path/to/|^scenes/")
FILES = {p.name for p in ROOT.rglob("*") if p.is_file() and _ours(p)}


def _resolve(name: str, doc: Path) -> Path | None:
    """The file ``name`` names: relative to the document, then to the folders of ROOTS."""
    for base in (doc.parent, *(ROOT / r for r in ROOTS)):
        candidate = (base / name).resolve()
        if candidate.is_file() and candidate.is_relative_to(ROOT):
            return candidate
    return None


def _defined(path: Path) -> set[str]:
    """Names a Python file defines at any depth (functions, classes, assignments)."""
    names: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef):
            names.add(node.name)
        elif isinstance(node, ast.Assign | ast.AnnAssign):
            targets = node.targets if isinstance(node, ast.Assign) else [node.target]
            names.update(t.id for t in targets if isinstance(t, ast.Name))
    return names


def _references(doc: Path) -> list[tuple[str, str]]:
    text = doc.read_text(encoding="utf-8")
    text = re.sub(r"https?://\S+", "", text)  # addresses name files elsewhere
    return [(m.group(1), m.group(2)) for m in REFERENCE.finditer(text)]


@pytest.mark.parametrize("doc", DOCS, ids=[d.relative_to(ROOT).as_posix() for d in DOCS])
def test_every_named_file_and_definition_exists(doc: Path) -> None:
    missing = []
    for name, members in _references(doc):
        if PLACEHOLDERS.search(name):
            continue
        path = _resolve(name, doc)
        if path is None:
            if "/" in name or name not in FILES:  # a bare name: a file somewhere in the tree
                missing.append(name)
            continue
        defined = _defined(path) if path.suffix == ".py" else set()
        for member in filter(None, members.split("::")):
            prefix = member.endswith("_")  # ``test_locality_*``: every test of that name
            if path.suffix == ".py" and not any(
                d == member or (prefix and d.startswith(member)) for d in defined
            ):
                missing.append(f"{name}::{member}")
    assert not missing, f"{doc.relative_to(ROOT)} names what is not there: {sorted(set(missing))}"


def test_the_reference_pattern_finds_the_forms_the_docs_use() -> None:
    text = "see `control/bump.py` and tests/control/test_bump.py::test_x, not https://a/b.py"
    text = re.sub(r"https?://\S+", "", text)
    assert [m.group(1) + m.group(2) for m in REFERENCE.finditer(text)] == [
        "control/bump.py",
        "tests/control/test_bump.py::test_x",
    ]
