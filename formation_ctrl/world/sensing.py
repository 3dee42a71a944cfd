"""What each robot senses of the world: the obstacles whose boundary lies inside its disc.

Robot i senses obstacle k iff the signed distance from its P0 to k's boundary is below its
sensing radius, d_ik < R_hi_i (the disc of Assumption 1 of [Do2008], applied to
obstacles); it gets k's id, the closest boundary point and d_ik (negative if P0 is
inside k). Obstacles are sensed, not messaged: of the scenario's ``sensing`` options only
the position noise applies to them (:func:`noisy_obstacles`). See docs/worlds.md.
"""

from __future__ import annotations

import numpy as np

from formation_ctrl.controllers.base import SensedObstacles
from formation_ctrl.world.obstacles import StaticWorld


def obstacles_in_disc(
    positions: np.ndarray, R_hi: np.ndarray, world: StaticWorld
) -> list[SensedObstacles]:
    """Per robot (``positions`` (N, 2) of P0 [m], sensing radii ``R_hi`` (N,) [m]) the
    obstacles of ``world`` whose boundary is inside its disc, ids ascending."""
    positions = np.asarray(positions, dtype=float).reshape(-1, 2)
    n = positions.shape[0]
    if world.n_obstacles == 0:
        return [SensedObstacles() for _ in range(n)]
    dist, closest = world.distances(positions)
    inside = dist < np.asarray(R_hi, dtype=float).reshape(-1, 1)
    out = []
    for i in range(n):
        ids = np.flatnonzero(inside[i])
        out.append(SensedObstacles(index=ids, point=closest[i, ids], distance=dist[i, ids]))
    return out


def noisy_obstacles(
    sensed: list[SensedObstacles],
    positions: np.ndarray,
    position_sigma: float,
    rng: np.random.Generator,
) -> list[SensedObstacles]:
    """``sensed`` with Gaussian noise of standard deviation ``position_sigma`` [m] on each
    coordinate of every closest point, and each distance recomputed from the noisy point
    (its sign kept: a robot inside an obstacle still knows it). Draws in robot order, one
    (k, 2) block per robot; ``position_sigma`` 0 returns ``sensed`` unchanged."""
    if position_sigma == 0.0:
        return sensed
    positions = np.asarray(positions, dtype=float).reshape(-1, 2)
    out = []
    for p, s in zip(positions, sensed, strict=True):
        point = s.point + position_sigma * rng.standard_normal(s.point.shape)
        distance = np.where(s.distance < 0.0, -1.0, 1.0) * np.linalg.norm(point - p, axis=1)
        out.append(SensedObstacles(index=s.index, point=point, distance=distance))
    return out
