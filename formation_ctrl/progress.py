"""How far a run is, on stderr: a bar rewritten in place on a terminal, one line every 10 %
of the horizon otherwise (a log, a pipe, CI).

The time left is estimated from the wall time per simulated second measured after the
first simulated second (the first second holds start-up, the law's first compilation and
the paper's start transient; a rate that counted them promised 12 hours on a 3 s run).
The last report of a completed run is at the horizon; a run that ended early reports no
more than its tenths (the command's own line says how and where it ended).
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Callable
from typing import TextIO

WARM_UP_S = 1.0
"""Simulated seconds after which the rate is measured."""
_REDRAW_S = 0.2
_WIDTH = 24


def eta_s(
    t: float, horizon: float, wall: float, t_mark: float | None, wall_mark: float | None
) -> float | None:
    """The wall time left [s] at simulated time ``t`` and wall time ``wall``, from the rate
    since (``t_mark``, ``wall_mark``); None before there is one."""
    if t_mark is None or wall_mark is None or t <= t_mark:
        return None
    return (wall - wall_mark) / (t - t_mark) * max(0.0, horizon - t)


def _clock(seconds: float | None) -> str:
    if seconds is None or not math.isfinite(seconds):
        return "?"
    minutes, secs = divmod(round(seconds), 60)
    return (
        f"{minutes // 60:d}:{minutes % 60:02d}:{secs:02d}"
        if minutes >= 60
        else f"{minutes:d}:{secs:02d}"
    )


class RunProgress:
    """Reports ``update(t)`` calls of a run of ``horizon`` simulated seconds to ``stream``
    (default stderr); ``tty`` (default: whether ``stream`` is a terminal) selects the bar or
    the 10 % lines; ``clock`` gives the wall time [s]. ``compiling``: the run compiles the
    law first (numba, the first run on a machine): a line says so now, and at the first
    update how long it took."""

    def __init__(
        self,
        horizon: float,
        stream: TextIO | None = None,
        tty: bool | None = None,
        clock: Callable[[], float] = time.monotonic,
        compiling: bool = False,
    ) -> None:
        self._stream = sys.stderr if stream is None else stream
        self._tty = self._stream.isatty() if tty is None else tty
        self._horizon = float(horizon)
        self._clock = clock
        self._start = clock()
        self._mark: tuple[float, float] | None = None  # (t, wall) at the first second
        self._next_tenth = 1
        self._drawn = -math.inf
        self._printed = -math.inf
        self._compiling = compiling
        if compiling:
            self._say(
                "compiling the control law with numba (the first run on this machine; "
                "later runs load it from numba's cache)..."
            )

    def update(self, t: float) -> None:
        """The run reached simulated time ``t`` [s]."""
        now = self._clock()
        if self._compiling:
            self._compiling = False
            self._say(f"compiled: the first control tick came after {now - self._start:.1f} s")
        if self._mark is None and t >= min(WARM_UP_S, 0.5 * self._horizon):
            self._mark = (t, now)
        if self._tty:
            if now - self._drawn >= _REDRAW_S:
                self._draw(t, now)
            return
        if self._next_tenth <= 10 and t >= self._next_tenth * self._horizon / 10 - 1e-9:
            self._line(t, now)
            self._next_tenth = math.floor(10 * t / self._horizon + 1e-9) + 1

    def finish(self, t_end: float) -> None:
        """The run ended at ``t_end`` [s] (the horizon when it completed)."""
        now = self._clock()
        if self._tty:
            self._draw(t_end, now)
            self._stream.write("\n")
        elif self._printed < t_end >= self._horizon - 1e-9:  # at the horizon, once
            self._line(t_end, now)
        # a run that ended early says so (and where) in its own line: no second one here
        self._stream.flush()

    def _eta(self, t: float, now: float) -> float | None:
        mark_t, mark_wall = self._mark if self._mark is not None else (None, None)
        return eta_s(t, self._horizon, now, mark_t, mark_wall)

    def _text(self, t: float, now: float) -> str:
        percent = 100.0 * t / self._horizon if self._horizon > 0 else 100.0
        return (
            f"simulated {t:.1f}/{self._horizon:.1f} s ({percent:3.0f} %), elapsed "
            f"{_clock(now - self._start)}, left {_clock(self._eta(t, now))}"
        )

    def _draw(self, t: float, now: float) -> None:
        done = round(_WIDTH * min(1.0, t / self._horizon)) if self._horizon > 0 else _WIDTH
        bar = "#" * done + "." * (_WIDTH - done)
        self._stream.write(f"\r[{bar}] {self._text(t, now)}\033[K")
        self._stream.flush()
        self._drawn = now

    def _line(self, t: float, now: float) -> None:
        self._printed = t
        self._say(self._text(t, now))

    def _say(self, text: str) -> None:
        self._stream.write(f"formation-ctrl: {text}\n")
        self._stream.flush()
