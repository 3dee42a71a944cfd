"""Everything that touches Rerun: writing a run, its Fig.-4 blueprint, reading it back.

``Recorder`` writes a run tick by tick, ``read_recording`` reads it back into numpy
arrays, ``summarize`` gives the numbers ``formation-ctrl inspect`` prints,
``compare`` sets several runs side by side, and ``formation_ctrl.recording.plot`` draws
Fig. 4 of [Do2008] with matplotlib. The recording format: docs/recording.md.

The names below are imported on first use (PEP 562), so that importing one light
submodule (``layout``, or ``metrics`` for ``formation-ctrl inspect``) does not import
Rerun or numba.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

_WHERE = {
    "STATUSES": "writer",
    "Recorder": "writer",
    "SUMMARY_KEYS": "metrics",
    "format_summary": "metrics",
    "summarize": "metrics",
    "compare": "compare",
    "fig4_blueprint": "blueprint",
    "TeamGaps": "gaps",
    "team_gaps": "gaps",
    "plot_fig4": "plot",
    "Event": "reader",
    "RecordingData": "reader",
    "RecordingError": "reader",
    "read_recording": "reader",
    "TickSeries": "series",
}

__all__ = [
    "STATUSES",
    "SUMMARY_KEYS",
    "Event",
    "Recorder",
    "RecordingData",
    "RecordingError",
    "TeamGaps",
    "TickSeries",
    "compare",
    "fig4_blueprint",
    "format_summary",
    "plot_fig4",
    "read_recording",
    "summarize",
    "team_gaps",
]


def __getattr__(name: str) -> object:
    if name not in _WHERE:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return getattr(importlib.import_module(f"{__name__}.{_WHERE[name]}"), name)


def __dir__() -> list[str]:
    return [*globals(), *__all__]


if TYPE_CHECKING:
    from formation_ctrl.recording.blueprint import fig4_blueprint
    from formation_ctrl.recording.compare import compare
    from formation_ctrl.recording.gaps import TeamGaps, team_gaps
    from formation_ctrl.recording.metrics import (
        SUMMARY_KEYS,
        format_summary,
        summarize,
    )
    from formation_ctrl.recording.plot import plot_fig4
    from formation_ctrl.recording.reader import (
        Event,
        RecordingData,
        RecordingError,
        read_recording,
    )
    from formation_ctrl.recording.series import TickSeries
    from formation_ctrl.recording.writer import STATUSES, Recorder
