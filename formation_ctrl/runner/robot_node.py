"""One robot as it runs on its own: the paper's controller plus its actuator and the
named adaptation options of :mod:`formation_ctrl.physical`.

A :class:`RobotNode` is what a controller process hosts in ``--processes`` mode (and what
the in-process per-robot path hosts): it sees its own state, the messages it heard, the
reference, its dimensions, gains and torque limit — never a true mass, inertia or damping.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from formation_ctrl.control import Gains, RobotController, RobotDims, StageOneMsg, StateMsg
from formation_ctrl.physical import AdaptationOptions, adaptation_rate, limit_torque
from formation_ctrl.reference import ReferenceSample


@dataclass(frozen=True)
class NodeOutput:
    """What robot i reports after a tick's second exchange.

    ``tau`` (2,) applied after the actuator limit and ``tau_requested`` (2,) the law's
    [N m]; ``saturated``; ``theta_hat`` (8,) the estimate used this tick; ``rate`` (8,) the
    update actually applied (eq. 46 unless an option changed it); virtual controls.
    """

    tau: np.ndarray
    tau_requested: np.ndarray
    saturated: bool
    theta_hat: np.ndarray
    rate: np.ndarray
    alpha_phi: float
    alpha_v: float
    alpha_w: float
    phi_e: float


class RobotNode:
    """Robot ``index``'s controller of [Do2008] with its actuator limit and update options."""

    def __init__(
        self,
        index: int,
        offset: np.ndarray,
        dims: RobotDims,
        gains: Gains,
        theta_hat0: np.ndarray,
        torque_limit: float | None,
        adaptation: AdaptationOptions,
        control_dt: float,
    ) -> None:
        self.controller = RobotController(index, offset, dims, gains, theta_hat0, adapt=True)
        self.torque_limit = torque_limit
        self.adaptation = adaptation
        self.control_dt = control_dt
        self._rate = np.zeros(8)

    @property
    def theta_hat(self) -> np.ndarray:
        return self.controller.theta_hat

    def stage_one(
        self, own: StateMsg, heard: Sequence[StateMsg], ref: ReferenceSample
    ) -> StageOneMsg:
        return self.controller.stage_one(own, heard, ref)

    def stage_two(self, heard: Sequence[StageOneMsg]) -> NodeOutput:
        out = self.controller.stage_two(heard)
        tau, saturated = limit_torque(out.tau[None], self.torque_limit)
        theta_hat = self.controller.theta_hat
        rate = adaptation_rate(
            out.theta_hat_dot[None], theta_hat[None], saturated, self.adaptation, self.control_dt
        )[0]
        self._rate = rate
        return NodeOutput(
            tau=tau[0], tau_requested=out.tau, saturated=bool(saturated[0]),
            theta_hat=theta_hat.copy(), rate=rate, alpha_phi=out.alpha_phi,
            alpha_v=out.alpha_v, alpha_w=out.alpha_w, phi_e=out.phi_e,
        )  # fmt: skip

    def advance(self, dt: float, _unused: object = None) -> None:
        """Integrate theta_hat over the control period with this tick's applied rate."""
        self.controller.advance(dt, self._rate)
