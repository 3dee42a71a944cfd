"""Static worlds: obstacles, walls and an arena, their geometry, and what robots sense of them.

:class:`StaticWorld` holds a run's obstacles as primitives (:mod:`.obstacles`), with the
signed distances of :mod:`.geometry`; :func:`.sensing.obstacles_in_disc` is what each
robot senses (it builds the controllers' ``SensedObstacles``, so it is imported from its
module: the plants import this package and never the controller interface);
:mod:`.mujoco` builds the obstacles into a MuJoCo world. See docs/worlds.md.
"""

from formation_ctrl.world.obstacles import Boxes, Discs, StaticWorld

__all__ = ["Boxes", "Discs", "StaticWorld"]
