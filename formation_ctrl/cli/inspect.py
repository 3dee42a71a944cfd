"""``formation-ctrl inspect RUN.rrd [--json]``: the summary of a recorded run
(:mod:`formation_ctrl.recording.metrics`)."""

from __future__ import annotations

import argparse
import json


def _inspect(args: argparse.Namespace) -> int:
    from formation_ctrl.recording.metrics import format_summary, summarize
    from formation_ctrl.recording.reader import read_recording

    summary = summarize(read_recording(args.recording))
    print(json.dumps(summary, indent=2) if args.json else format_summary(summary))
    return 0


def add_inspect_command(subparsers: argparse._SubParsersAction) -> None:
    """``formation-ctrl inspect OUT.rrd [--json]``."""
    parser = subparsers.add_parser("inspect", help="summarize a recorded run")
    parser.add_argument("recording", help="a .rrd file written by `formation-ctrl run`")
    parser.add_argument("--json", action="store_true", help="print the summary as JSON")
    parser.set_defaults(handler=_inspect)
