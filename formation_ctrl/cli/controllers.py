"""``formation-ctrl controllers``: every controller kind a scenario may name, one line each."""

from __future__ import annotations

import argparse

from formation_ctrl.errors import ConfigError


def describe(kind: str, where: str) -> str:
    """``kind  where  summary``: the first line of its class's docstring, or why the
    class cannot be had."""
    from formation_ctrl.controllers.registry import PYTHON, ControllerRef  # not for --help

    if kind == PYTHON:
        return f"{kind:<12} {where}: your own Controller subclass (docs/controllers.md)"
    try:
        doc = (ControllerRef(kind).load().__doc__ or "").strip().splitlines()
        summary = doc[0] if doc else ""
    except ConfigError as err:
        summary = f"(not available: {err})"
    return f"{kind:<12} {where}  {summary}"


def _controllers(args: argparse.Namespace) -> int:
    from formation_ctrl.controllers.registry import kinds

    for kind, where in sorted(kinds().items()):
        print(describe(kind, where))
    return 0


def add_controllers_command(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "controllers",
        help="list the controller kinds a scenario may use",
        description="List every controller kind (controller.kind), "
        "one line each: built-ins, installed entry points, python.",
    )
    p.set_defaults(handler=_controllers)
