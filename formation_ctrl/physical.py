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

from formation_ctrl.jit import jit


@dataclass(frozen=True)
class AdaptationOptions:
    """How the estimate theta_hat is updated (derivation.md §8 lists why these exist).

    ``enabled=False`` freezes theta_hat at its initial value (with theta_hat(0) = Theta:
    the control experiment of derivation.md §8). ``freeze_while_saturated`` pauses (46) for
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
    return clip_torque(np.asarray(tau_requested, dtype=float), float(limit))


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
    freeze = options.freeze_while_saturated
    if options.lower is None:
        return np.where(saturated[:, None], 0.0, rate) if freeze else rate
    lo, hi = np.asarray(options.lower, dtype=float), np.asarray(options.upper, dtype=float)
    return projected_rate(
        np.asarray(rate, dtype=float), np.asarray(theta_hat, dtype=float),
        np.asarray(saturated, dtype=bool), freeze, lo, hi, -1.0 if dt is None else float(dt),
    )  # fmt: skip


@jit
def clip_torque(tau_requested: np.ndarray, limit: float) -> tuple[np.ndarray, np.ndarray]:
    """:func:`limit_torque` with a limit, element by element as ``np.clip`` (a finite
    request outside [-limit, limit] becomes the bound; NaN and +-inf are kept)."""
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


@jit
def projected_rate(
    rate: np.ndarray,
    theta_hat: np.ndarray,
    saturated: np.ndarray,
    freeze: bool,
    lower: np.ndarray,
    upper: np.ndarray,
    dt: float,
) -> np.ndarray:
    """:func:`adaptation_rate` with a projection onto [lower, upper] (8,), paused for the
    saturated robots when ``freeze``; ``dt < 0``: continuous time. The clip is ``np.clip``'s
    (NaN kept, max with the lower bound first, then min with the upper)."""
    m, k = rate.shape
    out = np.empty((m, k))
    for i in range(m):
        for j in range(k):
            r = 0.0 if (freeze and saturated[i]) else rate[i, j]
            th, lo, hi = theta_hat[i, j], lower[j], upper[j]
            if dt < 0.0:
                outward = (th <= lo and r < 0.0) or (th >= hi and r > 0.0)
                out[i, j] = 0.0 if outward else r
            else:
                x = th + dt * r
                if not np.isnan(x):
                    x = x if x > lo else lo
                    x = x if x < hi else hi
                out[i, j] = (x - th) / dt
    return out
