"""Controllers: the extension point of formation_ctrl (see docs/controllers.md)."""

from formation_ctrl.controllers.base import (
    Controller,
    Messages,
    NeighbourStates,
    Observation,
    RobotInfo,
    SensedObstacles,
)

__all__ = [
    "Controller",
    "Messages",
    "NeighbourStates",
    "Observation",
    "RobotInfo",
    "SensedObstacles",
]
