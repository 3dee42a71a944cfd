"""Controllers: the extension point of formation_ctrl (see docs/controllers.md).

The per-robot interface (:class:`Controller`, :class:`RobotInfo`, :class:`Observation`,
:class:`NeighbourStates`, :class:`Messages`, :class:`SensedObstacles`), the optional team
face (:class:`TeamController` over :class:`TeamObservation` / :class:`TeamMessages`) and
continuous-time face (:class:`ContinuousTime`), the velocity face (:class:`VelocityCommand`),
and :class:`ControllerError`; kinds by
name in :mod:`.registry`; the paper's law in :mod:`.do2008`.
"""

from formation_ctrl.controllers.base import (
    ContinuousTime,
    Controller,
    ControllerError,
    Messages,
    NeighbourStates,
    Observation,
    RobotInfo,
    SensedObstacles,
    TeamController,
    TeamMessages,
    TeamNeighbours,
    TeamObservation,
    TeamObstacles,
    VelocityCommand,
)

__all__ = [
    "ContinuousTime",
    "Controller",
    "ControllerError",
    "Messages",
    "NeighbourStates",
    "Observation",
    "RobotInfo",
    "SensedObstacles",
    "TeamController",
    "TeamMessages",
    "TeamNeighbours",
    "TeamObservation",
    "TeamObstacles",
    "VelocityCommand",
]
