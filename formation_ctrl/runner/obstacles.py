"""What each robot senses of the world at a control tick, for its Observation.

Robot i's ``Observation.obstacles`` are the obstacles whose boundary lies inside its
sensing disc R_hi (:func:`~formation_ctrl.world.sensing.obstacles_in_disc`), with the
scenario's position noise on each closest point
(:func:`~formation_ctrl.world.sensing.noisy_obstacles`). The noise has its own random
stream, seeded by (the scenario's seed, :data:`OBSTACLE_STREAM`, the tick): the same
numbers at a tick whatever else drew before it, in process and with ``--processes``
(the runner senses, the workers only receive). See docs/worlds.md.
"""

from __future__ import annotations

import numpy as np

from formation_ctrl.controllers.base import TeamObstacles
from formation_ctrl.world import StaticWorld
from formation_ctrl.world.sensing import noisy_obstacles, obstacles_in_disc

OBSTACLE_STREAM = 12
"""The second word of the obstacle noise's seed, apart from the channel's stream."""


class ObstacleSensing:
    """The team's obstacle sensing of a run: ``world``, the sensing radii ``R_hi`` (N,)
    [m], the noise ``position_sigma`` [m] and the run's ``seed``."""

    def __init__(
        self, world: StaticWorld, R_hi: np.ndarray, position_sigma: float, seed: int
    ) -> None:
        self.world, self.R_hi = world, np.asarray(R_hi, dtype=float)
        self.sigma, self.seed = float(position_sigma), int(seed)

    def sense(self, tick: int, positions: np.ndarray) -> TeamObstacles | None:
        """Every robot's sensed obstacles at ``tick`` from its P0 ``positions`` (N, 2) [m]
        (None: the world has no obstacles)."""
        if self.world.n_obstacles == 0:
            return None
        sensed = obstacles_in_disc(positions, self.R_hi, self.world)
        rng = np.random.default_rng((self.seed, OBSTACLE_STREAM, tick))
        return TeamObstacles.padded(noisy_obstacles(sensed, positions, self.sigma, rng))
