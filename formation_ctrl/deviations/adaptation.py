"""The update law (46) as applied: frozen (adaptation off), paused while the robot's
actuators saturate (anti-windup), kept inside known parameter bounds (projection);
derivation.md §8 says why these exist. :class:`AdaptationOptions` is the plain record a
scenario gives the law, from which :func:`formation_ctrl.deviations.registry.compose`
builds the deviations."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from formation_ctrl.deviations.base import Deviation
from formation_ctrl.jit import jit


@dataclass(frozen=True)
class AdaptationOptions:
    """How the estimate theta_hat is updated.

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


class FrozenAdaptation(Deviation):
    """Adaptation off: theta_hat keeps its initial value (rate 0)."""

    name = "adaptation_off"

    def rate(self, rate, theta_hat, saturated, dt):
        return np.zeros_like(rate)


class AntiWindup(Deviation):
    """(46) paused for a robot whose torque was limited this tick."""

    name = "anti_windup"

    def rate(self, rate, theta_hat, saturated, dt):
        return np.where(saturated[:, None], 0.0, rate)


class Projection(Deviation):
    """The rate cut so that theta_hat stays inside [lower, upper] (8,): over a control
    period ``dt``, ``theta_hat + dt * rate`` is clipped into the box; in continuous time
    the outward component at a bound is zeroed (the standard projection operator)."""

    name = "projection"

    def __init__(self, lower: np.ndarray, upper: np.ndarray) -> None:
        self.lower = np.asarray(lower, dtype=float)
        self.upper = np.asarray(upper, dtype=float)

    def rate(self, rate, theta_hat, saturated, dt):
        rate, theta_hat = np.asarray(rate, dtype=float), np.asarray(theta_hat, dtype=float)
        return projected_rate(
            rate, theta_hat, self.lower, self.upper, -1.0 if dt is None else float(dt)
        )


@jit
def projected_rate(
    rate: np.ndarray, theta_hat: np.ndarray, lower: np.ndarray, upper: np.ndarray, dt: float
) -> np.ndarray:
    """:class:`Projection`'s rate; ``dt < 0``: continuous time. The clip is ``np.clip``'s
    (NaN kept, max with the lower bound first, then min with the upper)."""
    m, k = rate.shape
    out = np.empty((m, k))
    for i in range(m):
        for j in range(k):
            r = rate[i, j]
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
