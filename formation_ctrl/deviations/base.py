"""The one base of the physical deviations from the paper's ideal setting.

A deviation acts on what the law of [Do2008] outputs, never inside it: on the wheel
torques the actuators deliver (:meth:`Deviation.torque`) or on the rate at which the
estimate theta_hat is updated (:meth:`Deviation.rate`, the update law (46) as applied).
Each kind is one small class with a ``name`` (its key in
:data:`formation_ctrl.deviations.registry.DEVIATIONS`); the registry composes them in a
fixed order. Arrays carry M robots on axis 0.
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np


class Deviation:
    """One deviation; both hooks leave their input unchanged unless a kind overrides them."""

    name: ClassVar[str]

    def torque(self, tau: np.ndarray, saturated: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The torques (M, 2) [N m] the actuators deliver for ``tau``, and which robots
        (M,) are saturated (``saturated``: those an earlier deviation saturated)."""
        return tau, saturated

    def rate(
        self, rate: np.ndarray, theta_hat: np.ndarray, saturated: np.ndarray, dt: float | None
    ) -> np.ndarray:
        """The rate (M, 8) at which theta_hat (M, 8) is updated, given (46)'s or an
        earlier deviation's ``rate``, the robots whose torque was limited this tick
        (``saturated`` (M,)) and the control period ``dt`` [s] (None: continuous time)."""
        return rate
