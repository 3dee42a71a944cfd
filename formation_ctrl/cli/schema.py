"""``formation-ctrl schema [-o FILE]``: the JSON Schema of scenario files
(:func:`formation_ctrl.scenario.scenario_json_schema`)."""

from __future__ import annotations

import argparse
import json
import sys


def _schema_command(args: argparse.Namespace) -> int:
    from formation_ctrl.scenario import scenario_json_schema

    text = json.dumps(scenario_json_schema(), indent=2) + "\n"
    if args.output is None:
        sys.stdout.write(text)
    else:
        from formation_ctrl.safe_write import check_output, write_bytes

        write_bytes(
            check_output(args.output, force=args.force), text.encode("utf-8"), force=args.force
        )
    return 0


def add_schema_command(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add ``formation-ctrl schema [-o FILE]``: print the scenario JSON Schema."""
    parser = subparsers.add_parser(
        "schema",
        help="print the JSON Schema of scenario files",
        description="The JSON Schema of a scenario file (for editors: completion and checking).",
    )
    parser.add_argument("-o", "--output", metavar="FILE", help="write to FILE instead of stdout")
    parser.add_argument("--force", action="store_true", help="overwrite an existing FILE")
    parser.set_defaults(handler=_schema_command)
    return parser
