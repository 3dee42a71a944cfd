"""The ``formation-ctrl`` command: run, inspect, compare, plot, schema, import-urdf, sweep,
controllers."""

from __future__ import annotations

import argparse
import importlib
import io
import json
import os
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, TextIO

from formation_ctrl.errors import ConfigError, FormationCtrlError
from formation_ctrl.recording.live import DEFAULT_URL
from formation_ctrl.signals import noted

if TYPE_CHECKING:
    from formation_ctrl.progress import RunProgress


def _run(args: argparse.Namespace) -> int:
    from formation_ctrl.runner import check_runnable, run_scenario, world_note
    from formation_ctrl.safe_write import check_output
    from formation_ctrl.scenario import load_scenario

    scenario = load_scenario(args.scenario)
    out = Path(args.output) if args.output else Path(Path(args.scenario).stem + ".rrd")
    if out.suffix != ".rrd":
        raise ConfigError(f"{out}: -o: expected a path ending in .rrd")
    if not args.check:  # before anything expensive: the run's output can be written
        check_output(args.output or out, force=args.force)  # as typed: "x.rrd/" is a folder
    resolved = scenario.resolve(seed=args.seed, plant=args.plant, horizon=args.horizon)
    if args.check:
        check_runnable(resolved)
        print(f"{args.scenario}: valid ({resolved.n} robots, {resolved.plant} plant, "
              f"horizon {resolved.horizon:g} s)")  # fmt: skip
        return 0
    session = _live_session(args)
    if session is not None:
        session.open()  # a ConfigError (nothing to stream to) before anything is written
    serve_on = False  # a web viewer serves the run after it ended, until Ctrl-C
    try:
        progress = _progress(resolved)
        outcome = run_scenario(resolved, out, processes=args.processes, force=args.force,
                               progress=progress.update,
                               live_url=None if session is None else session.url)  # fmt: skip
        progress.finish(outcome.t_end)
        serve_on = outcome.status != "interrupted"
        return _report(args, out, outcome, world_note(resolved))
    finally:
        if session is not None:
            session.finish(wait=serve_on)


def _live_session(args: argparse.Namespace):
    """The live viewer ``run --spawn | --connect [ADDR] | --serve-web`` asks for, or None."""
    from formation_ctrl.recording.live import LiveSession, LiveView, connect_url

    if args.connect is not None:
        return LiveSession(LiveView("connect", url=connect_url(args.connect)))
    mode = "spawn" if args.spawn else "serve_web" if args.serve_web else None
    if mode is None:
        return None
    return LiveSession(LiveView(mode, bind=args.bind, grpc_port=args.grpc_port,
                                web_port=args.web_port))  # fmt: skip


def _report(args: argparse.Namespace, out: Path, outcome, note: str | None) -> int:
    """Print how the run ended (its summary, from the recording, and the world's ``note``)
    and give its exit code."""
    from formation_ctrl.recording.metrics import format_summary, summarize
    from formation_ctrl.recording.reader import read_recording

    if outcome.ticks == 0 and outcome.status != "completed":  # ended before its first tick
        print(f"formation-ctrl: run {outcome.status}: {outcome.reason}", file=sys.stderr)
        return outcome.exit_code
    summary = summarize(read_recording(out))
    if args.json:
        print(json.dumps(summary))
    else:
        print(format_summary(summary))
        episodes = ", ".join(f"{key} {count}" for key, count in outcome.counts.items())
        print(f"fault episodes: {episodes or '-'}")
        if note is not None:
            print(f"note: {note}")
        size = out.stat().st_size / 1e6
        print(f"recording: {out} ({size:.2f} MB); wall time {outcome.wall_s:.1f} s")
    if outcome.reason is not None:
        print(f"formation-ctrl: run {outcome.status}: {outcome.reason}", file=sys.stderr)
    return outcome.exit_code


def _progress(resolved) -> RunProgress:
    """The run's progress report on stderr, saying so first if numba has not compiled the
    law on this machine yet (formation_ctrl.jit.uncached)."""
    from formation_ctrl.controllers.do2008.backend import resolve_backend
    from formation_ctrl.jit import uncached
    from formation_ctrl.progress import RunProgress

    compiled = resolved.paper_law and resolve_backend(
        resolved.controller.params.get("backend"), resolved.gains) == "compiled"
    return RunProgress(resolved.horizon, compiling=compiled and bool(uncached()))


RUN_EPILOG = """\
exit codes:
  0    completed: the horizon was reached
  1    stopped or failed: a fault whose policy is 'stop' (non-finite state or torque,
       MuJoCo instability warning, controller process died or hung, safety violation or
       contact if the scenario's faults: say stop) or an error inside the run
  2    bad input: the scenario, a model file or an option was refused before anything
       ran (one line on stderr: file: yaml.path: found; allowed); nothing was written
  3    internal error of formation-ctrl (a bug: please report the line on stderr)
  130  interrupted by SIGINT (Ctrl-C) or SIGTERM
Whenever a run started, its recording is complete up to the last tick and holds the
status and the reason (formation-ctrl inspect shows both)."""


def _add_run_command(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "run", help="run a scenario headless to a Rerun recording", epilog=RUN_EPILOG,
        description="Run a scenario headless and record it to a Rerun .rrd file.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )  # fmt: skip
    p.add_argument("scenario", help="scenario YAML file")
    p.add_argument("-o", "--output", help="recording to write (default: SCENARIO.rrd here)")
    p.add_argument("--plant", metavar="KIND",
                   help="override the scenario's plant.kind (checked like the file's)")
    p.add_argument("--horizon", type=float, help="override the horizon [s]")
    p.add_argument("--seed", type=int, help="override the seed (initial headings)")
    p.add_argument("--processes", action="store_true", help="one OS process per robot")
    p.add_argument("--force", action="store_true", help="overwrite an existing recording")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.add_argument("--check", action="store_true",
                   help="validate the scenario (and the options) and exit 0 without running")
    live = p.add_argument_group(
        "watching it live (as Rerun's own --spawn/--connect/--serve; the .rrd is written too)")
    view = live.add_mutually_exclusive_group()
    view.add_argument("--spawn", action="store_true",
                      help="show the run in a new native Rerun viewer (or the one already "
                      "listening on --grpc-port), left open after the run")
    view.add_argument("--connect", nargs="?", const=DEFAULT_URL, metavar="ADDR",
                      help="stream the run to a Rerun viewer or server already listening at "
                      f"ADDR: a rerun+http://HOST:PORT/proxy URL or a port ({DEFAULT_URL})")
    view.add_argument("--serve-web", action="store_true",
                      help="serve the run to Rerun's web viewer: prints the URL to open, and "
                      "keeps serving after the run until Ctrl-C")
    live.add_argument("--bind", default="127.0.0.1", metavar="ADDR",
                      help="the address --spawn and --serve-web listen on (127.0.0.1)")
    live.add_argument("--grpc-port", type=int, default=9876,
                      help="gRPC port of the viewer --spawn and --serve-web start (9876)")
    live.add_argument("--web-port", type=int, default=9090,
                      help="HTTP port of --serve-web's web viewer (9090)")
    p.set_defaults(handler=_run)


def build_parser() -> argparse.ArgumentParser:
    from formation_ctrl import __version__
    from formation_ctrl.controllers.command import add_controllers_command
    from formation_ctrl.models.command import add_import_urdf_command
    from formation_ctrl.recording.compare import add_compare_command
    from formation_ctrl.recording.metrics import add_inspect_command
    from formation_ctrl.recording.plot import add_plot_command
    from formation_ctrl.scenario import add_schema_command
    from formation_ctrl.sweep import add_sweep_command

    parser = argparse.ArgumentParser(
        prog="formation-ctrl",
        description="Formation tracking control testbed (Do, IEEE TCST 2008) on MuJoCo + Rerun.",
    )
    parser.add_argument("--version", action="version", version=f"formation-ctrl {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    _add_run_command(sub)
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


if __name__ == "__main__":
    sys.exit(main())
