"""The ``formation-ctrl`` command."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from formation_ctrl import __version__
from formation_ctrl.errors import FormationCtrlError


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="formation-ctrl",
        description="Formation tracking control testbed (Do, IEEE TCST 2008) on MuJoCo + Rerun.",
    )
    parser.add_argument("--version", action="version", version=f"formation-ctrl {__version__}")
    parser.add_subparsers(dest="command", metavar="COMMAND")
    return parser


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


if __name__ == "__main__":
    sys.exit(main())
