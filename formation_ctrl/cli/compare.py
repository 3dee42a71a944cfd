"""``formation-ctrl compare A.rrd B.rrd [...] [--json]``: the inspect metrics of several
runs side by side (:mod:`formation_ctrl.recording.compare`)."""

from __future__ import annotations

import argparse
import json

from formation_ctrl.errors import ConfigError


def _compare(args: argparse.Namespace) -> int:
    from formation_ctrl.recording.compare import compare
    from formation_ctrl.recording.reader import read_recording

    if len(args.recordings) < 2:
        raise ConfigError("compare: expected two or more recordings, got one")
    comparison = compare([read_recording(path) for path in args.recordings])
    print(json.dumps(comparison.to_json(), indent=2) if args.json else comparison.markdown())
    return 0


def add_compare_command(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """``formation-ctrl compare A.rrd B.rrd [...] [--json]``."""
    parser = subparsers.add_parser(
        "compare",
        help="the inspect metrics of several runs side by side (markdown table)",
        description="Set the inspect metrics of two or more recorded runs side by side, with "
        "each run's difference to the first: a markdown table, or JSON with --json.",
    )
    parser.add_argument(
        "recordings",
        nargs="+",
        metavar="RUN.rrd",
        help="two or more .rrd files written by `formation-ctrl run`",
    )
    parser.add_argument("--json", action="store_true", help="print the comparison as JSON")
    parser.set_defaults(handler=_compare)
    return parser
