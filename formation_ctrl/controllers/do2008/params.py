"""The parameters of the ``do2008`` controller, checked once at construction.

From a scenario (:mod:`formation_ctrl.scenario.resolve`): the team's ``gains`` (eq. 22,
25, 38, 46, the paper's conditions checked), the initial estimates ``theta_hat0`` (N, 8)
(robot i uses row i), the ``adaptation`` options of :mod:`formation_ctrl.deviations`
(anti-windup freeze, projection) and the ``backend`` (:mod:`.backend`).
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np

from formation_ctrl.control.gains import N_THETA, Gains
from formation_ctrl.deviations import AdaptationOptions
from formation_ctrl.errors import ConfigError

KNOWN = ("gains", "theta_hat0", "adaptation", "backend")


@dataclass(frozen=True)
class Do2008Params:
    """``gains`` the team's, ``theta_hat0`` (N, 8) or (8,) for all, ``adaptation``,
    ``backend`` (None: compiled where it exists)."""

    gains: Gains
    theta_hat0: np.ndarray
    adaptation: AdaptationOptions = field(default_factory=AdaptationOptions)
    backend: str | None = None

    @classmethod
    def of(cls, params: dict[str, Any]) -> Do2008Params:
        """From a controller's ``params``; ConfigError (one line) if they do not fit."""
        unknown = sorted(set(params) - set(KNOWN))
        if unknown:
            raise ConfigError(f"do2008: unknown params {unknown}; valid: {', '.join(KNOWN)}")
        if not isinstance(params.get("gains"), Gains):
            raise ConfigError(
                "do2008: params.gains must be the law's Gains (the scenario's gains section)"
            )
        theta = np.asarray(params.get("theta_hat0", np.zeros(N_THETA)), dtype=float)
        if theta.shape[-1:] != (N_THETA,) or theta.ndim not in (1, 2):
            raise ConfigError(f"do2008: theta_hat0 must be (8,) or (N, 8), got {theta.shape}")
        adaptation = params.get("adaptation", AdaptationOptions())
        if not isinstance(adaptation, AdaptationOptions):
            raise ConfigError("do2008: params.adaptation must be AdaptationOptions")
        return cls(
            **{
                f.name: v
                for f, v in zip(
                    fields(cls),
                    (params["gains"], theta, adaptation, params.get("backend")),
                    strict=True,
                )
            }
        )

    def theta_hat0_of(self, indices: np.ndarray) -> np.ndarray:
        """(M, 8) the initial estimates of robots ``indices``."""
        if self.theta_hat0.ndim == 1:
            return np.tile(self.theta_hat0, (len(indices), 1))
        return np.array(self.theta_hat0[indices], dtype=float)
