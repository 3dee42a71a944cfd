"""Named deviations from the paper's ideal setting, each off unless a scenario asks for it.

The law of [Do2008] (``formation_ctrl.control``) stays untouched underneath; these pieces
act on what it outputs, the same way whether the controllers run vectorised in one process
or one per OS process (both call these functions, with M robots on axis 0):

- :func:`limit_torque`: an actuator limit |tau| <= limit per wheel (clipping, which keeps
  each wheel's sign; the law asked for ``tau_requested``);
- :func:`adaptation_rate`: the update law (46) as applied: frozen (adaptation off),
  paused while the robot's actuators saturate (anti-windup), and kept inside known
  parameter bounds by projection.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class AdaptationOptions:
    """How the estimate theta_hat is updated (equations.md §8 lists why these exist).

    ``enabled=False`` freezes theta_hat at its initial value (with theta_hat(0) = Theta:
    the control experiment of equations.md §8). ``freeze_while_saturated`` pauses (46) for
    a robot whose torque was limited this tick (anti-windup). ``lower``/``upper`` (8,):
    bounds of a projection: the rate is cut so that theta_hat never leaves the box.
    """

    enabled: bool = True
    freeze_while_saturated: bool = False
    lower: np.ndarray | None = None
    upper: np.ndarray | None = None

    @property
    def paper(self) -> bool:
        """True when the update law is the paper's (46), unchanged."""
        return self.enabled and not self.freeze_while_saturated and self.lower is None


def limit_torque(tau_requested: np.ndarray, limit: float | None) -> tuple[np.ndarray, np.ndarray]:
    """Clip each wheel torque to [-limit, limit] [N m]: ``(tau, saturated (M,))``.

    ``limit=None`` is the paper's unlimited actuator (``tau`` is ``tau_requested``). A
    non-finite request stays non-finite, so that the runner sees it and stops.
    """
    if limit is None:
        return tau_requested, np.zeros(tau_requested.shape[0], dtype=bool)
    tau = np.clip(tau_requested, -limit, limit)
    saturated = np.any(np.abs(tau_requested) > limit, axis=1)
    return np.where(np.isfinite(tau_requested), tau, tau_requested), saturated


def adaptation_rate(
    rate: np.ndarray,
    theta_hat: np.ndarray,
    saturated: np.ndarray,
    options: AdaptationOptions,
    dt: float | None,
) -> np.ndarray:
    """The rate (M, 8) at which theta_hat (M, 8) is actually updated.

    ``rate`` is (46)'s ``Gamma_i Phi_i^T varpi_ie``. With a projection, over a control
    period ``dt`` (None: continuous time) the rate is cut so that
    ``theta_hat + dt * rate`` stays inside [lower, upper]; in continuous time the outward
    component at a bound is zeroed (the standard projection operator).
    """
    if options.paper:
        return rate
    if not options.enabled:
        return np.zeros_like(rate)
    out = np.where(saturated[:, None], 0.0, rate) if options.freeze_while_saturated else rate
    if options.lower is None:
        return out
    lo, hi = options.lower, options.upper
    if dt is None:
        outward = ((theta_hat <= lo) & (out < 0.0)) | ((theta_hat >= hi) & (out > 0.0))
        return np.where(outward, 0.0, out)
    return (np.clip(theta_hat + dt * out, lo, hi) - theta_hat) / dt
