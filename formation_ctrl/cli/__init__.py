"""The ``formation-ctrl`` command line: all of its argument parsing, one module per command
(:mod:`.run`, :mod:`.inspect`, :mod:`.compare`, :mod:`.plot`, :mod:`.schema`,
:mod:`.import_urdf`, :mod:`.sweep`, :mod:`.controllers`) and :func:`~.main.main`.

Parsing imports no heavy library: each command's handler imports what it runs.
"""

from formation_ctrl.cli.main import build_parser, main

__all__ = ["build_parser", "main"]
