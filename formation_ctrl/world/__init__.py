"""Static worlds: obstacles, walls and an arena, their geometry, and what robots sense of them.

:class:`StaticWorld` holds a run's obstacles as primitives (:mod:`.obstacles`), with the
signed distances of :mod:`.geometry`; :func:`obstacles_in_disc` is what each robot senses
(:mod:`.sensing`); :mod:`.mujoco` builds the obstacles into a MuJoCo world. See docs/worlds.md.
"""

from formation_ctrl.world.obstacles import Boxes, Discs, StaticWorld
from formation_ctrl.world.sensing import noisy_obstacles, obstacles_in_disc

__all__ = ["Boxes", "Discs", "StaticWorld", "noisy_obstacles", "obstacles_in_disc"]
