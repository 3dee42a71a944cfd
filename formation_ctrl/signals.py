"""The signals that ask formation-ctrl to stop: SIGINT (Ctrl-C), SIGTERM and SIGHUP (a
closed terminal or SSH session). Each ends a command with exit code 130 and a run as
``interrupted``, its recording complete (README.md, "exit codes")."""

from __future__ import annotations

import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager

STOP_SIGNALS: tuple[signal.Signals, ...] = tuple(
    getattr(signal, name) for name in ("SIGINT", "SIGTERM", "SIGHUP") if hasattr(signal, name)
)


@contextmanager
def noted(*, interrupt: bool) -> Iterator[list[str]]:
    """Within the block each of :data:`STOP_SIGNALS` appends its name to the list yielded
    and, if ``interrupt``, raises KeyboardInterrupt; the previous handlers come back after
    it. Only the main thread can install handlers: elsewhere the list stays empty."""
    received: list[str] = []
    if threading.current_thread() is not threading.main_thread():
        yield received
        return

    def handler(signum: int, _frame: object) -> None:
        received.append(signal.Signals(signum).name)
        if interrupt:
            raise KeyboardInterrupt

    previous = {s: signal.signal(s, handler) for s in STOP_SIGNALS}
    try:
        yield received
    finally:
        for s, h in previous.items():
            signal.signal(s, h)
