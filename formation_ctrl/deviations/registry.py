"""The deviation kinds by name, and their composition in one fixed order.

:data:`ORDER` is the order a tick applies them in: the actuator limit first (it decides
which robots are saturated), then the update law: adaptation off (which leaves nothing for
the others to act on, so it is composed alone), anti-windup (the saturated robots' rates
zeroed), projection (the rates left cut at the parameter bounds). The scenario's
``torque_limit`` and ``adaptation`` sections choose which are on; a run records their names
(static metadata key ``deviations``) beside ``torque_limit`` and ``adaptation``.
"""

from __future__ import annotations

import numpy as np

from formation_ctrl.deviations.adaptation import (
    AdaptationOptions,
    AntiWindup,
    FrozenAdaptation,
    Projection,
)
from formation_ctrl.deviations.base import Deviation
from formation_ctrl.deviations.torque_limit import TorqueLimit

DEVIATIONS: dict[str, type[Deviation]] = {
    cls.name: cls for cls in (TorqueLimit, FrozenAdaptation, AntiWindup, Projection)
}
"""Every deviation kind by its name."""

ORDER = tuple(DEVIATIONS)
"""The order deviations are applied in (see the module docstring)."""


class Deviations:
    """Deviations applied in :data:`ORDER`; none: the paper's setting."""

    def __init__(self, parts: tuple[Deviation, ...]) -> None:
        self.parts = tuple(sorted(parts, key=lambda d: ORDER.index(d.name)))

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(d.name for d in self.parts)

    def torque(self, tau_requested: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The torques (M, 2) [N m] delivered for ``tau_requested`` and the saturated
        robots (M,)."""
        tau, saturated = tau_requested, np.zeros(tau_requested.shape[0], dtype=bool)
        for d in self.parts:
            tau, saturated = d.torque(tau, saturated)
        return tau, saturated

    def rate(
        self, rate: np.ndarray, theta_hat: np.ndarray, saturated: np.ndarray, dt: float | None
    ) -> np.ndarray:
        """(46)'s ``rate`` (M, 8) as applied to theta_hat (M, 8) (see :meth:`Deviation.rate`)."""
        for d in self.parts:
            rate = d.rate(rate, theta_hat, saturated, dt)
        return rate


def compose(torque_limit: float | None, adaptation: AdaptationOptions) -> Deviations:
    """The deviations a scenario asks for: the actuator limit ``torque_limit`` [N m] (None:
    unlimited) and the update options ``adaptation``."""
    parts: list[Deviation] = [] if torque_limit is None else [TorqueLimit(torque_limit)]
    if not adaptation.enabled:
        parts.append(FrozenAdaptation())
    else:
        if adaptation.freeze_while_saturated:
            parts.append(AntiWindup())
        if adaptation.lower is not None:
            parts.append(Projection(adaptation.lower, adaptation.upper))
    return Deviations(tuple(parts))
