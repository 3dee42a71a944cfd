"""``formation-ctrl run SCENARIO.yaml``: run a scenario headless to a Rerun recording,
print how it ended, give its exit code."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from formation_ctrl.errors import ConfigError
from formation_ctrl.recording.live import DEFAULT_URL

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
        print(
            f"{args.scenario}: valid ({resolved.n} robots, {resolved.plant} plant, "
            f"horizon {resolved.horizon:g} s)"
        )
        return 0
    session = _live_session(args)
    if session is not None:
        session.open()  # a ConfigError (nothing to stream to) before anything is written
    serve_on = False  # a web viewer serves the run after it ended, until Ctrl-C
    try:
        progress = _progress(resolved)
        outcome = run_scenario(
            resolved,
            out,
            processes=args.processes,
            force=args.force,
            progress=progress.update,
            live_url=None if session is None else session.url,
        )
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
    return LiveSession(
        LiveView(mode, bind=args.bind, grpc_port=args.grpc_port, web_port=args.web_port)
    )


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

    compiled = (
        resolved.paper_law
        and resolve_backend(resolved.controller.params.get("backend"), resolved.gains) == "compiled"
    )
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


def add_run_command(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "run",
        help="run a scenario headless to a Rerun recording",
        epilog=RUN_EPILOG,
        description="Run a scenario headless and record it to a Rerun .rrd file.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("scenario", help="scenario YAML file")
    p.add_argument("-o", "--output", help="recording to write (default: SCENARIO.rrd here)")
    p.add_argument(
        "--plant",
        metavar="KIND",
        help="override the scenario's plant.kind (checked like the file's)",
    )
    p.add_argument("--horizon", type=float, help="override the horizon [s]")
    p.add_argument("--seed", type=int, help="override the seed (initial headings)")
    p.add_argument("--processes", action="store_true", help="one OS process per robot")
    p.add_argument("--force", action="store_true", help="overwrite an existing recording")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.add_argument(
        "--check",
        action="store_true",
        help="validate the scenario (and the options) and exit 0 without running",
    )
    live = p.add_argument_group(
        "watching it live (as Rerun's own --spawn/--connect/--serve; the .rrd is written too)"
    )
    view = live.add_mutually_exclusive_group()
    view.add_argument(
        "--spawn",
        action="store_true",
        help="show the run in a new native Rerun viewer (or the one already "
        "listening on --grpc-port), left open after the run",
    )
    view.add_argument(
        "--connect",
        nargs="?",
        const=DEFAULT_URL,
        metavar="ADDR",
        help="stream the run to a Rerun viewer or server already listening at "
        f"ADDR: a rerun+http://HOST:PORT/proxy URL or a port ({DEFAULT_URL})",
    )
    view.add_argument(
        "--serve-web",
        action="store_true",
        help="serve the run to Rerun's web viewer: prints the URL to open, and "
        "keeps serving after the run until Ctrl-C",
    )
    live.add_argument(
        "--bind",
        default="127.0.0.1",
        metavar="ADDR",
        help="the address --spawn and --serve-web listen on (127.0.0.1)",
    )
    live.add_argument(
        "--grpc-port",
        type=int,
        default=9876,
        help="gRPC port of the viewer --spawn and --serve-web start (9876)",
    )
    live.add_argument(
        "--web-port", type=int, default=9090, help="HTTP port of --serve-web's web viewer (9090)"
    )
    p.set_defaults(handler=_run)
