"""The actuator limit |tau| <= limit per wheel (clipping, which keeps each wheel's sign;
the law asked for ``tau_requested``)."""

from __future__ import annotations

import numpy as np

from formation_ctrl.deviations.base import Deviation
from formation_ctrl.jit import jit


class TorqueLimit(Deviation):
    """Clip each wheel torque to [-limit, limit] [N m]; a robot with a clipped wheel is
    saturated. A non-finite request stays non-finite, so that the runner sees it and stops."""

    name = "torque_limit"

    def __init__(self, limit: float) -> None:
        self.limit = float(limit)

    def torque(self, tau: np.ndarray, saturated: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        clipped, limited = clip_torque(np.asarray(tau, dtype=float), self.limit)
        return clipped, limited | saturated


def limit_torque(tau_requested: np.ndarray, limit: float | None) -> tuple[np.ndarray, np.ndarray]:
    """Clip each wheel torque to [-limit, limit] [N m]: ``(tau, saturated (M,))``.

    ``limit=None`` is the paper's unlimited actuator (``tau`` is ``tau_requested``).
    """
    unsaturated = np.zeros(tau_requested.shape[0], dtype=bool)
    if limit is None:
        return tau_requested, unsaturated
    return TorqueLimit(limit).torque(tau_requested, unsaturated)


@jit
def clip_torque(tau_requested: np.ndarray, limit: float) -> tuple[np.ndarray, np.ndarray]:
    """The limit element by element as ``np.clip`` (a finite request outside [-limit,
    limit] becomes the bound; NaN and +-inf are kept)."""
    m, k = tau_requested.shape
    tau, saturated = np.empty((m, k)), np.zeros(m, dtype=np.bool_)
    for i in range(m):
        for j in range(k):
            x = tau_requested[i, j]
            if abs(x) > limit:
                saturated[i] = True
            clipped = -limit if x < -limit else limit if x > limit else x
            tau[i, j] = clipped if np.isfinite(x) else x
    return tau, saturated
