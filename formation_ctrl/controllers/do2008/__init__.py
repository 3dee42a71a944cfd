"""``kind: do2008``: the formation-tracking law of [Do2008] as a controller plug-in.

:class:`Do2008` (per robot) and :class:`Do2008Team` (the team face, with the continuous
face for the ideal plant) run :class:`.law.LawRows`; the numpy or compiled stages by the
``backend`` param (:mod:`.backend`). :func:`team_control` / :class:`TeamLaw` evaluate the
law for a team at its true state (continuous time, the Lyapunov function (44)) through
the same exchange as a run.
"""

from formation_ctrl.controllers.do2008.backend import BACKENDS, Backend, resolve_backend
from formation_ctrl.controllers.do2008.controller import Do2008, Do2008Team
from formation_ctrl.controllers.do2008.params import Do2008Params
from formation_ctrl.controllers.do2008.team_law import TeamLaw, TeamOutput, team_control

__all__ = [
    "BACKENDS",
    "Backend",
    "Do2008",
    "Do2008Params",
    "Do2008Team",
    "TeamLaw",
    "TeamOutput",
    "resolve_backend",
    "team_control",
]
