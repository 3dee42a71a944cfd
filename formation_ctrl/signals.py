"""The signals that ask formation-ctrl to stop: SIGINT (Ctrl-C), SIGTERM and SIGHUP (a
closed terminal or SSH session). Each ends a command with exit code 130 and a run as
``interrupted``, its recording complete (README.md, "exit codes")."""

from __future__ import annotations

import signal

STOP_SIGNALS: tuple[signal.Signals, ...] = tuple(
    getattr(signal, name) for name in ("SIGINT", "SIGTERM", "SIGHUP") if hasattr(signal, name)
)
