"""The ``do2008`` controller: the paper's law as a plug-in, per robot and for the team.

:class:`Do2008` is one robot's controller (the face every mode can run, one OS process per
robot included); :class:`Do2008Team` the same law for the whole team at once (the face the
in-process run uses), with a continuous-time face for the ideal plant (its state is
theta_hat, its derivative eq. 46). Both are :class:`.law.LawRows`: ``broadcast`` is Stage I
and its exchange-2 message, ``step`` Stage II; the numbers are the same (tested).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from formation_ctrl.controllers.base import (
    ContinuousTime,
    Controller,
    Messages,
    Observation,
    RobotInfo,
    TeamController,
    TeamMessages,
    TeamNeighbours,
    TeamObservation,
)
from formation_ctrl.controllers.do2008.law import MESSAGE_WIDTH, SERIES_COLUMNS, LawRows
from formation_ctrl.controllers.do2008.params import Do2008Params
from formation_ctrl.errors import FormationCtrlError

if TYPE_CHECKING:
    from formation_ctrl.plants.dop853 import CompiledSystem
    from formation_ctrl.plants.ideal import TeamDynamics
    from formation_ctrl.reference import Reference


class Do2008Team(TeamController, ContinuousTime):
    """The law of [Do2008] for the N robots at once (robot on axis 0)."""

    def __init__(self, robots: Sequence[RobotInfo], params: dict[str, Any]) -> None:
        super().__init__(robots, params)
        self.law = LawRows(robots, Do2008Params.of(params))

    def broadcast(self, obs: TeamObservation) -> np.ndarray:
        return self.law.broadcast(obs.pose, obs.vel, obs.neighbours, obs.ref)

    def step(self, obs: TeamObservation, messages: TeamMessages | None = None) -> np.ndarray:
        if messages is None:
            raise FormationCtrlError("do2008: step needs the exchange-2 messages")
        return self.law.step(messages.data)

    def series(self) -> dict[str, np.ndarray]:
        return self.law.series()

    def state(self) -> np.ndarray:
        return self.law.theta_hat

    def set_state(self, x: np.ndarray) -> None:
        self.law.theta_hat = np.asarray(x, dtype=float)

    def state_rate(self) -> np.ndarray:
        return self.law.rate

    def compiled_closed_loop(
        self, reference: Reference, dynamics: TeamDynamics
    ) -> CompiledSystem | None:
        """The whole closed loop compiled (:mod:`.closed_loop`), where it applies."""
        from formation_ctrl.controllers.do2008.closed_loop import compiled_system  # scipy

        return compiled_system(self.law, self.robots, reference, dynamics)


class Do2008(Controller):
    """The paper's formation-tracking law, eq. (15)-(46) of [Do2008] (the default kind).

    Robot ``robot.index``'s controller with the two exchanges of derivation.md §6
    (``params``: :class:`.params.Do2008Params`)."""

    kind = "do2008"
    team = Do2008Team
    series_columns = SERIES_COLUMNS

    def __init__(self, robot: RobotInfo, params: dict[str, Any]) -> None:
        super().__init__(robot, params)
        self.law = LawRows([robot], Do2008Params.of(params))
        self._heard = np.zeros(0, dtype=np.intp)

    def broadcast(self, obs: Observation) -> np.ndarray:
        nb = obs.neighbours
        self._heard = np.asarray(nb.index)
        heard = TeamNeighbours(
            index=self._heard[None],
            pose=np.asarray(nb.pose)[None],
            vel=np.asarray(nb.vel)[None],
            offset=np.asarray(nb.offset)[None],
        )
        one = self.law.broadcast(
            np.asarray(obs.pose, float)[None], np.asarray(obs.vel, float)[None], heard, obs.ref
        )
        return one[0]

    def step(self, obs: Observation, messages: Messages | None = None) -> np.ndarray:
        data = np.zeros((1, self._heard.shape[0], MESSAGE_WIDTH))
        got = {} if messages is None else {int(j): k for k, j in enumerate(messages.index)}
        missing = [int(j) for j in self._heard if int(j) not in got]
        if missing:
            raise FormationCtrlError(f"no stage-one message from {missing}")
        for slot, j in enumerate(self._heard):
            data[0, slot] = messages.data[got[int(j)]]
        return self.law.step(data)[0]

    def series(self) -> dict[str, np.ndarray]:
        return {name: value[0] for name, value in self.law.series().items()}

    @property
    def theta_hat(self) -> np.ndarray:
        """(8,) the estimate the next step uses."""
        return self.law.theta_hat[0]
