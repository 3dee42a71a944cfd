"""The ``formation-ctrl`` command: run, inspect, plot, schema, import-urdf, sweep,
controllers."""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path

from formation_ctrl import __version__
from formation_ctrl.errors import ConfigError, FormationCtrlError


def _run(args: argparse.Namespace) -> int:
    from formation_ctrl.recording.metrics import format_summary, summarize
    from formation_ctrl.recording.reader import read_recording
    from formation_ctrl.runner import check_runnable, run_scenario
    from formation_ctrl.scenario import load_scenario

    scenario = load_scenario(args.scenario)
    out = Path(args.output) if args.output else Path(Path(args.scenario).stem + ".rrd")
    if out.suffix != ".rrd":
        raise ConfigError(f"{out}: -o: expected a path ending in .rrd")
    resolved = scenario.resolve(seed=args.seed, plant=args.plant, horizon=args.horizon)
    if args.check:
        check_runnable(resolved)
        print(f"{args.scenario}: valid ({resolved.n} robots, {resolved.plant} plant, "
              f"horizon {resolved.horizon:g} s)")  # fmt: skip
        return 0
    if out.exists() and not args.force:
        raise ConfigError(f"{out}: exists; pass --force to overwrite it")
    if not out.parent.resolve().is_dir():
        raise ConfigError(f"{out}: directory {out.parent} does not exist")
    progress = _progress_bar(resolved.horizon) if sys.stderr.isatty() else None
    try:
        outcome = run_scenario(resolved, out, processes=args.processes,
                               progress=progress.update if progress else None)  # fmt: skip
    finally:
        if progress is not None:
            progress.close()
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
        size = out.stat().st_size / 1e6
        print(f"recording: {out} ({size:.2f} MB); wall time {outcome.wall_s:.1f} s")
    if outcome.reason is not None:
        print(f"formation-ctrl: run {outcome.status}: {outcome.reason}", file=sys.stderr)
    return outcome.exit_code


class _progress_bar:  # noqa: N801 - used like a function
    """A one-line progress bar on stderr (only on a terminal)."""

    def __init__(self, horizon: float) -> None:
        from tqdm import tqdm

        self._bar = tqdm(total=round(horizon, 3), unit="s", desc="simulated", file=sys.stderr,
                         bar_format="{desc} {n:.1f}/{total:.1f} s {bar} {elapsed}<{remaining}")
        self._t = 0.0

    def update(self, t: float) -> None:
        self._bar.update(round(t - self._t, 3))
        self._t = t

    def close(self) -> None:
        self._bar.close()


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
    p.set_defaults(handler=_run)


def build_parser() -> argparse.ArgumentParser:
    from formation_ctrl.controllers.command import add_controllers_command
    from formation_ctrl.models.command import add_import_urdf_command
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
    add_plot_command(sub)
    add_schema_command(sub)
    add_import_urdf_command(sub)
    add_sweep_command(sub)
    add_controllers_command(sub)
    return parser


INTERNAL_ERROR_EXIT = 3
"""Exit code of an unexpected exception (a bug), reported as one line."""


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return 0
    try:
        return int(args.handler(args))
    except FormationCtrlError as error:
        print(f"formation-ctrl: {error}", file=sys.stderr)
        return error.exit_code
    except KeyboardInterrupt:
        print("formation-ctrl: interrupted", file=sys.stderr)
        return 130
    except Exception as error:
        text = " ".join(f"{type(error).__name__}: {error}".split())
        print(f"formation-ctrl: internal error (please report): {text}", file=sys.stderr)
        return INTERNAL_ERROR_EXIT


if __name__ == "__main__":
    sys.exit(main())
