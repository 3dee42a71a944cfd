"""Safety filters that wrap any controller: decentralised barrier certificates on a QP.

:func:`filter_velocity` (level 1, [v, w] commands) and :func:`filter_torque` (level 2,
wheel torques on the nominal eq. 5 of [Do2008]) filter one robot's command from what it
heard (its :class:`Situation`); :class:`FilterInfo` is what the runner records. See docs/safety.md.
"""

from formation_ctrl.safety.filter import FilterInfo, Situation, filter_torque, filter_velocity
from formation_ctrl.safety.params import BarrierParams, NominalDynamics

__all__ = [
    "BarrierParams",
    "FilterInfo",
    "NominalDynamics",
    "Situation",
    "filter_torque",
    "filter_velocity",
]
