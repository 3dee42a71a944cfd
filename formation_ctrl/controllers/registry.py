"""Controller kinds by name: the built-ins, installed entry points, and ``kind: python``.

- Built-ins (:data:`BUILTINS`): ``do2008`` (the paper's law) and ``consensus`` (the
  baseline), named by ``module:Class`` and imported only when asked for, so that a
  missing module is a clear error, not an ImportError when this module is imported.
- Installed packages add kinds through the entry-point group :data:`GROUP`
  (``formation_ctrl.controllers``), name = kind, value = ``module:Class``.
- ``kind: python`` with ``entry: "path/to/file.py:Class"`` (a path relative to the
  scenario's folder) or ``entry: "package.module:Class"``.

Every failure is a one-line :class:`~formation_ctrl.errors.ConfigError` saying what is
wrong with the entry; the scenario loader prefixes the file and ``controller.entry``.
See docs/controllers.md.
"""

from __future__ import annotations

import hashlib
import importlib
import importlib.util
import sys
from dataclasses import dataclass
from importlib.metadata import entry_points
from pathlib import Path
from typing import Any

from formation_ctrl.controllers.base import Controller, RobotInfo
from formation_ctrl.errors import ConfigError

GROUP = "formation_ctrl.controllers"
PYTHON = "python"
BUILTINS = {
    "do2008": "formation_ctrl.controllers.do2008:Do2008",
    "consensus": "formation_ctrl.controllers.consensus:Consensus",
}


def _installed() -> dict[str, str]:
    """The kinds installed packages register: name -> ``module:Class``."""
    return {ep.name: ep.value for ep in entry_points(group=GROUP)}


def kinds() -> dict[str, str]:
    """Every kind a scenario may name -> where its class lives (``python``: any entry)."""
    return {**_installed(), **BUILTINS, PYTHON: "entry: 'file.py:Class' or 'module:Class'"}


def _first_line(exc: BaseException) -> str:
    text = str(exc).splitlines()[0] if str(exc) else ""
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


def _module_from_file(path: Path) -> object:
    """Import a controller file under a name made from its resolved path (so that two
    files of one name do not collide, and a worker process imports it the same way)."""
    digest = hashlib.sha1(str(path).encode()).hexdigest()[:12]
    name = f"formation_ctrl_user_{path.stem}_{digest}"
    if name in sys.modules:
        return sys.modules[name]
    spec = importlib.util.spec_from_file_location(name, path)
    if spec is None or spec.loader is None:
        raise ConfigError(f"{path}: not a Python file that can be imported")
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    try:
        spec.loader.exec_module(module)
    except BaseException:
        del sys.modules[name]
        raise
    return module


def load_class(entry: str, base_dir: Path | None = None) -> type[Controller]:
    """The :class:`Controller` subclass ``entry`` names: ``"file.py:Class"`` (relative to
    ``base_dir``) or ``"package.module:Class"``; ConfigError (one line) otherwise."""
    where, sep, attr = str(entry).rpartition(":")
    if not sep or not where or not attr:
        raise ConfigError(f"{entry!r}: expected 'path/to/file.py:Class' or 'module:Class'")
    try:
        if where.endswith(".py"):
            path = Path(where)
            path = (Path(base_dir or ".") / path).resolve() if not path.is_absolute() else path
            if not path.is_file():
                raise ConfigError(f"{entry!r}: no such file {path}")
            module = _module_from_file(path)
        else:
            module = importlib.import_module(where)
    except ConfigError:
        raise
    except ModuleNotFoundError as exc:
        raise ConfigError(f"{entry!r}: cannot import {where} ({_first_line(exc)})") from None
    except Exception as exc:
        raise ConfigError(f"{entry!r}: importing it raised {_first_line(exc)}") from None
    cls = getattr(module, attr, None)
    if cls is None:
        raise ConfigError(f"{entry!r}: {where} has no {attr}")
    if not (isinstance(cls, type) and issubclass(cls, Controller)):
        raise ConfigError(
            f"{entry!r}: {attr} is not a subclass of formation_ctrl.controllers.Controller"
        )
    return cls


@dataclass(frozen=True)
class ControllerRef:
    """Where a run's controller class comes from, picklable (a worker process loads the
    class itself): ``kind``, and for ``kind: python`` its ``entry`` and the scenario's
    folder ``base_dir``."""

    kind: str
    entry: str | None = None
    base_dir: Path | None = None

    @property
    def label(self) -> str:
        """How errors name the kind: ``do2008``, or ``python file.py:Class``."""
        return f"{PYTHON} {self.entry}" if self.kind == PYTHON else self.kind

    def load(self) -> type[Controller]:
        """The class; ConfigError (one line) if it cannot be had."""
        if self.kind == PYTHON:
            if not self.entry:
                raise ConfigError("kind python needs an entry: 'file.py:Class' or 'module:Class'")
            return load_class(self.entry, self.base_dir)
        if self.entry is not None:
            raise ConfigError(f"entry is only for kind {PYTHON!r}, not {self.kind!r}")
        known = {**_installed(), **BUILTINS}
        if self.kind not in known:
            raise ConfigError(
                f"unknown controller kind {self.kind!r}; valid kinds: "
                f"{', '.join(sorted([*known, PYTHON]))}"
            )
        return load_class(known[self.kind])


@dataclass(frozen=True)
class ControllerSetup:
    """What a run's controllers are built from (never the true parameters): the class's
    ``ref``, the ``params`` every robot gets, each robot's ``robots`` info and ``names``."""

    ref: ControllerRef
    params: dict[str, Any]
    robots: tuple[RobotInfo, ...]
    names: tuple[str, ...]

    @property
    def torque_limit(self) -> float | None:
        return self.robots[0].torque_limit
