"""What a robot model may open: the one place that decides it.

A model file (MJCF or URDF) names other files: MJCF ``<include file>``, the ``file`` of
``<mesh>``, ``<texture>``, ``<hfield>``, ``<skin>``, the compiler's ``meshdir`` /
``texturedir`` / ``assetdir``; URDF ``<mesh filename>`` (plain, ``file://`` or
``package://``). A model shared by someone else must not make formation-ctrl read files
elsewhere on the machine, nor hang on a FIFO or a device. So a reference is allowed only
if it resolves (links followed) to a regular file under the model's own folder or under
one of the project's model folders (:func:`models_dirs`); MJCF references are checked
before MuJoCo reads the file, URDF meshes outside those folders are treated as absent
(they are visuals; the import lists them as skipped). There is no option to widen this:
copy the assets next to the model.
"""

from __future__ import annotations

import os
import stat
import xml.etree.ElementTree as ET
from pathlib import Path

import formation_ctrl
from formation_ctrl.errors import ModelError

_FILE_TAGS = ("include", "mesh", "texture", "hfield", "skin", "model")
_DIR_ATTRIBUTES = ("meshdir", "texturedir", "assetdir")
_MAX_INCLUDES = 100


def models_dirs() -> list[Path]:
    """Where bare model names are looked up: the package's ``models/`` (next to the package
    in a source checkout, or inside it when installed)."""
    pkg = Path(formation_ctrl.__file__).resolve().parent
    return [pkg / "models", pkg.parent / "models"]


def allowed_roots(model: Path) -> list[Path]:
    """The folders a model at ``model`` may read from: its own and the project's."""
    return [model.resolve().parent, *(d.resolve() for d in models_dirs() if d.is_dir())]


def _under(path: Path, roots: list[Path]) -> bool:
    return any(path == root or path.is_relative_to(root) for root in roots)


def check_file(path: Path, roots: list[Path], source: str, what: str) -> Path | None:
    """``path`` resolved if it may be opened; None if it does not exist; ModelError if it
    leaves ``roots`` or is not a regular file (a FIFO, a device, a directory)."""
    resolved = path.resolve()
    if not _under(resolved, roots):
        raise ModelError(
            f"{source}: {what} '{path}' is outside the model's folder "
            f"({roots[0]}) and the project's models/; copy it there"
        )
    try:
        mode = os.stat(resolved).st_mode
    except FileNotFoundError:
        return None
    except OSError as err:
        raise ModelError(f"{source}: {what} '{path}': {err.strerror}") from None
    if not stat.S_ISREG(mode):
        raise ModelError(
            f"{source}: {what} '{path}' is not a regular file (a pipe, device or directory)"
        )
    return resolved


def _relative(value: str, source: str, what: str) -> Path:
    """A reference as written: relative, without ``..`` (what MuJoCo joins to folders)."""
    path = Path(value)
    if path.is_absolute() or ".." in path.parts:
        raise ModelError(
            f"{source}: {what} '{value}' is absolute or climbs out with '..'; "
            "references stay under the model's folder"
        )
    return path


def check_mjcf_references(model: Path) -> None:
    """Every file an MJCF model (and what it includes) names may be opened (module
    docstring); ModelError naming the first that may not. MuJoCo resolves a name against
    the model's folder, ``assetdir`` and the ``meshdir``/``texturedir`` of its kind: each
    candidate must be allowed."""
    roots = allowed_roots(model)
    base = model.resolve().parent
    todo, seen = [model.resolve()], set()
    while todo:
        current = todo.pop()
        if current in seen:
            continue
        seen.add(current)
        if len(seen) > _MAX_INCLUDES:
            raise ModelError(f"{model.name}: more than {_MAX_INCLUDES} included files")
        source = f"'{current.name}'"
        try:
            root = ET.parse(current).getroot()
        except (ET.ParseError, OSError) as err:
            raise ModelError(f"{source} is not readable XML ({err})") from None
        folders = [base]
        for compiler in root.iter("compiler"):
            for attribute in _DIR_ATTRIBUTES:
                if compiler.get(attribute) is not None:
                    rel = _relative(compiler.get(attribute), source, attribute)
                    folders.append(base / rel)
        for element in root.iter():
            if element.tag not in _FILE_TAGS or element.get("file") is None:
                continue
            rel = _relative(element.get("file"), source, f"<{element.tag} file>")
            found = [
                check_file(folder / rel, roots, source, f"<{element.tag} file>")
                for folder in folders
            ]
            if element.tag == "include":
                todo.extend(p for p in found[:1] if p is not None)
