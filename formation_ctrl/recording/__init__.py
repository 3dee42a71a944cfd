"""Everything that touches Rerun: writing a run, its Fig.-4 blueprint, reading it back.

``Recorder`` writes a run tick by tick, ``read_recording`` reads it back into numpy
arrays, ``summarize`` gives the numbers ``formation-ctrl inspect`` prints, and
``formation_ctrl.recording.plot`` draws Fig. 4 of [Do2008] with matplotlib.
"""

from formation_ctrl.recording.gaps import TeamGaps, team_gaps
from formation_ctrl.recording.series import TickSeries
from formation_ctrl.recording.writer import STATUSES, Recorder

__all__ = ["STATUSES", "Recorder", "TeamGaps", "TickSeries", "team_gaps"]
