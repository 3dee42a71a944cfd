"""Everything that touches Rerun: writing a run, its Fig.-4 blueprint, reading it back.

``Recorder`` writes a run tick by tick, ``read_recording`` reads it back into numpy
arrays, ``summarize`` gives the numbers ``formation-ctrl inspect`` prints, and
``formation_ctrl.recording.plot`` draws Fig. 4 of [Do2008] with matplotlib.
"""

from formation_ctrl.recording.blueprint import fig4_blueprint
from formation_ctrl.recording.gaps import TeamGaps, team_gaps
from formation_ctrl.recording.metrics import (
    SUMMARY_KEYS,
    add_inspect_command,
    format_summary,
    summarize,
)
from formation_ctrl.recording.plot import add_plot_command, plot_fig4
from formation_ctrl.recording.reader import Event, RecordingData, RecordingError, read_recording
from formation_ctrl.recording.series import TickSeries
from formation_ctrl.recording.writer import STATUSES, Recorder

__all__ = [
    "STATUSES",
    "SUMMARY_KEYS",
    "Event",
    "Recorder",
    "RecordingData",
    "RecordingError",
    "TeamGaps",
    "TickSeries",
    "add_inspect_command",
    "add_plot_command",
    "fig4_blueprint",
    "format_summary",
    "plot_fig4",
    "read_recording",
    "summarize",
    "team_gaps",
]
