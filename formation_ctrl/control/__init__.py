"""The control law of [Do2008] (eq. 15-46), robot on axis 0: numpy, and compiled.

:func:`team_control` evaluates the whole team at once; :class:`RobotController` is one
robot's controller with the two message exchanges of equations.md §6. Both call the same
functions (:mod:`.stage_one`, :mod:`.stage_two`), or their compiled forms (numba:
:mod:`.kernel`, :mod:`.kernel_team`, chosen by ``kernel=``; compiled by default for the
polynomial bump). :mod:`.lyapunov` holds eq. (44), (48).
This package never imports a simulator, a recorder or the CLI.
"""

from formation_ctrl.control.gains import Gains, RobotDims
from formation_ctrl.control.lyapunov import phi_II, phi_II_rate
from formation_ctrl.control.robot import RobotController, RobotOutput, StageOneMsg, StateMsg
from formation_ctrl.control.team import TeamOutput, team_control

__all__ = [
    "Gains",
    "RobotController",
    "RobotDims",
    "RobotOutput",
    "StageOneMsg",
    "StateMsg",
    "TeamOutput",
    "phi_II",
    "phi_II_rate",
    "team_control",
]
