"""The ``formation-ctrl`` command: its parser (one module of this package per command:
run, inspect, compare, plot, schema, import-urdf, sweep, controllers) and :func:`main`,
where every way a command can end is mapped to its exit code."""

from __future__ import annotations

import argparse
import importlib
import io
import os
import sys
from collections.abc import Sequence
from typing import TextIO

from formation_ctrl.errors import FormationCtrlError
from formation_ctrl.signals import noted


def build_parser() -> argparse.ArgumentParser:
    from formation_ctrl import __version__
    from formation_ctrl.cli.compare import add_compare_command
    from formation_ctrl.cli.controllers import add_controllers_command
    from formation_ctrl.cli.import_urdf import add_import_urdf_command
    from formation_ctrl.cli.inspect import add_inspect_command
    from formation_ctrl.cli.plot import add_plot_command
    from formation_ctrl.cli.run import add_run_command
    from formation_ctrl.cli.schema import add_schema_command
    from formation_ctrl.cli.sweep import add_sweep_command

    parser = argparse.ArgumentParser(
        prog="formation-ctrl",
        description="Formation tracking control testbed (Do, IEEE TCST 2008) on MuJoCo + Rerun.",
    )
    parser.add_argument("--version", action="version", version=f"formation-ctrl {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    add_run_command(sub)
    add_inspect_command(sub)
    add_compare_command(sub)
    add_plot_command(sub)
    add_schema_command(sub)
    add_import_urdf_command(sub)
    add_sweep_command(sub)
    add_controllers_command(sub)
    return parser


INTERNAL_ERROR_EXIT = 3
"""Exit code of an unexpected exception (a bug), reported as one line."""


class _Stdout(io.TextIOBase):
    """``sys.stdout`` for the length of a command: text the terminal's encoding cannot
    show is escaped (``\\x1b``, ``\\udcff``), and a failed write (a closed pipe, a full
    disk) is kept in ``error`` instead of raised: the command's own outcome decides the
    exit code (see :func:`main`)."""

    def __init__(self, stream: TextIO) -> None:
        self._stream = stream
        self.error: OSError | None = None

    def writable(self) -> bool:
        return True

    def write(self, text: str) -> int:
        if self.error is None:
            encoding = getattr(self._stream, "encoding", None) or "utf-8"
            safe = text.encode(encoding, "backslashreplace").decode(encoding)
            try:
                self._stream.write(safe)
                self._stream.flush()
            except OSError as error:
                self._lost(error)
        return len(text)

    def flush(self) -> None:
        if self.error is None:
            try:
                self._stream.flush()
            except OSError as error:
                self._lost(error)

    def _lost(self, error: OSError) -> None:
        self.error = error
        try:  # what is still buffered would fail again when Python exits
            os.dup2(os.open(os.devnull, os.O_WRONLY), self._stream.fileno())
        except (OSError, ValueError, io.UnsupportedOperation):
            pass


def _environment_error(error: OSError) -> str:
    """One line for an error of the environment (file system, permissions, limits)."""
    where = error.filename if error.filename is not None else ""
    what = error.strerror or type(error).__name__
    return f"{os.fsdecode(where)}: {what}" if where else what


def main(argv: Sequence[str] | None = None) -> int:
    """The command line. Every way a command can end is mapped here, once: a refused
    input or output (exit 2), a run's status (0, 1, 130), an error of the environment (an
    OSError: exit 2, one line), an internal error (3). A closed stdout (``| head``) keeps
    the command's exit code; a full one is a one-line error (exit 2, or the run's
    non-zero status)."""
    with noted(interrupt=True) as received:  # SIGINT, SIGTERM, SIGHUP: exit 130
        try:
            parser = build_parser()  # imports the commands' modules: signals are seen here
        except KeyboardInterrupt:
            return _interrupted()
        except Exception:
            if received:
                return _interrupted()
            raise
        args = parser.parse_args(argv)
        if args.command is None:
            parser.print_help()
            return 0
        stdout, sys.stdout = sys.stdout, _Stdout(sys.stdout)
        try:
            code = _handle(args, received)
            sys.stdout.flush()
            lost = sys.stdout.error
        finally:
            sys.stdout = stdout
    if received and code == 0:  # a signal that something swallowed: never a success
        return _interrupted()
    if lost is not None and not isinstance(lost, BrokenPipeError):
        _error(f"cannot write to stdout ({_environment_error(lost)})")
        return code or 2
    return code


_SWALLOWING_IMPORTS = {"run": "yourdfpy", "sweep": "yourdfpy", "import-urdf": "yourdfpy"}
"""Modules a command needs whose import catches BaseException (trimesh, imported by
yourdfpy, wraps its optional imports so): imported first, where a signal they swallow
is still seen."""


def _error(text: str) -> None:
    try:
        print(f"formation-ctrl: {' '.join(text.split())}", file=sys.stderr)
    except (OSError, ValueError):
        pass


def _handle(args: argparse.Namespace, received: list[str]) -> int:
    try:
        if args.command in _SWALLOWING_IMPORTS:
            importlib.import_module(_SWALLOWING_IMPORTS[args.command])
        if received:
            raise KeyboardInterrupt
        return int(args.handler(args))
    except KeyboardInterrupt:
        _error("interrupted")
        return 130
    except Exception as error:
        return _interrupted() if received else _failed(error)


def _interrupted() -> int:
    """A signal arrived, and whatever it raised (a C extension's import turns the
    KeyboardInterrupt into an ImportError) ended the command: exit 130."""
    _error("interrupted")
    return 130


def _failed(error: Exception) -> int:
    """One line for the exception that ended a command; its exit code."""
    if isinstance(error, FormationCtrlError):
        _error(str(error))
        return error.exit_code
    if isinstance(error, OSError):
        _error(_environment_error(error))
        return 2
    if isinstance(error, UnicodeError):  # a name or a text the environment cannot encode
        _error(f"cannot encode or decode a text ({error})")
        return 2
    _error(f"internal error (please report): {type(error).__name__}: {error}")
    return INTERNAL_ERROR_EXIT
