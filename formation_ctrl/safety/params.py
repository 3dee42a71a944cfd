"""What the barrier filter is told: its parameters and the nominal dynamics it assumes.

Names follow the Robotarium's barrier certificates where they mean the same
(``barrier_gain``, ``projection_distance``); ``margin`` replaces its ``safety_radius``,
since here each pair's radius comes from the robots' own safety discs (docs/safety.md).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from formation_ctrl.errors import ConfigError


@dataclass(frozen=True)
class BarrierParams:
    """``barrier_gain`` gamma > 0 [1/s] of the class-K function (h_dot >= -gamma h, and the
    double pole at -gamma of the second-order barrier); ``margin`` [m] added to
    R_lo_i + R_lo_j (and to R_lo_i for obstacles); ``projection_distance`` l > 0 [m] of the
    point ahead of the axle; ``slack_weight`` of the least-violating fallback;
    ``v_max`` [m/s], ``w_max`` [rad/s]: optional bounds on the filtered velocity command
    (level 1; None: none); ``wheel_force_limit`` [N]: optional traction bound of level 2,
    the force a wheel can put on the floor, |tau_k - d_kk omega_k| <= r F (the torque
    beyond the wheel's damping, over its radius; the wheel's own inertia neglected), kept
    as a box on tau with the torque limit (None: the torque limit only)."""

    barrier_gain: float = 1.0
    margin: float = 0.1
    projection_distance: float = 0.1
    slack_weight: float = 1e6
    v_max: float | None = None
    w_max: float | None = None
    wheel_force_limit: float | None = None

    def __post_init__(self) -> None:
        for name in ("barrier_gain", "projection_distance", "slack_weight"):
            if not (np.isfinite(getattr(self, name)) and getattr(self, name) > 0.0):
                raise ConfigError(f"safety filter: {name} must be positive and finite")
        if not (np.isfinite(self.margin) and self.margin >= 0.0):
            raise ConfigError("safety filter: margin must be >= 0 and finite")
        for name in ("v_max", "w_max", "wheel_force_limit"):
            value = getattr(self, name)
            if value is not None and not (np.isfinite(value) and value > 0.0):
                raise ConfigError(f"safety filter: {name} must be positive and finite")


@dataclass(frozen=True)
class NominalDynamics:
    """The model of eq. (5)-(6) of [Do2008] the torque-level filter assumes:
    Mbar varpi_dot = -Cbar(w) varpi - Dbar varpi + Bbar tau with Mbar = diag(m11bar,
    m22bar), Cbar(w) = [[0, -b c w], [c w / b, 0]], Dbar (2, 2), Bbar = B^-1 of eq. (4).

    ``r``, ``b`` [m] are the robot's known dimensions (Assumption 1.3); ``c``, ``m11bar``,
    ``m22bar``, ``D_bar`` and the wheels' damping ``wheel_damping`` (2,) [d11, d22]
    [N m s/rad] (for the traction bound) are *nominal* values given to the filter (its
    own params, e.g. a datasheet's), never read from the plant — the filter is only as
    safe as they are close (docs/safety.md)."""

    r: float
    b: float
    c: float
    m11bar: float
    m22bar: float
    D_bar: np.ndarray
    wheel_damping: np.ndarray

    def drift(self, vel: np.ndarray) -> np.ndarray:
        """f(varpi) (2,): varpi_dot at tau = 0 [m/s^2, rad/s^2]."""
        v, w = vel
        D = self.D_bar
        return np.array(
            [
                (self.b * self.c * w * w - D[0, 0] * v - D[0, 1] * w) / self.m11bar,
                (-(self.c / self.b) * w * v - D[1, 0] * v - D[1, 1] * w) / self.m22bar,
            ]
        )

    @property
    def input_map(self) -> np.ndarray:
        """G (2, 2): varpi_dot = f(varpi) + G tau, tau = [tau_1 (right), tau_2 (left)]."""
        k1, k2 = 0.5 * self.r / self.m11bar, 0.5 * self.r / (self.b * self.m22bar)
        return np.array([[k1, k1], [k2, -k2]])

    def wheel_speeds(self, vel: np.ndarray) -> np.ndarray:
        """omega (2,) [rad/s] of eq. (4): [(v + b w) / r, (v - b w) / r]."""
        v, w = vel
        return np.array([(v + self.b * w) / self.r, (v - self.b * w) / self.r])

    @classmethod
    def of(cls, params) -> NominalDynamics:
        """From a :class:`~formation_ctrl.params.DiffDriveParams` (values the scenario
        states as nominal, e.g. a robot's datasheet)."""
        M = params.M_bar
        return cls(
            r=params.r,
            b=params.b,
            c=params.c,
            m11bar=float(M[0, 0]),
            m22bar=float(M[1, 1]),
            D_bar=np.array(params.D_bar, dtype=float),
            wheel_damping=np.array([params.d11, params.d22], dtype=float),
        )
