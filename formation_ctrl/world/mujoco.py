"""Build a :class:`~formation_ctrl.world.StaticWorld` into a MuJoCo world with MjSpec.

Every primitive becomes a static geom of the world body, named ``obstacle_<id>/<k>``, of
height :data:`~formation_ctrl.world.obstacles.OBSTACLE_HEIGHT` on the floor: a rectangle a
``box`` geom, a disc a ``cylinder``. Their contact bits are their own, ``contype 4,
conaffinity 2``: robot hulls (``contype 2, conaffinity 2``) collide with them, wheels and
casters (``contype 1, conaffinity 0``), the floor (``contype 0, conaffinity 1``) and the
other obstacles do not. :func:`geom_obstacles` maps the compiled geoms back to obstacle
ids, :func:`obstacle_pairs` reads the robot-obstacle contacts of a step.
"""

from __future__ import annotations

import mujoco
import numpy as np

from formation_ctrl.world.obstacles import OBSTACLE_HEIGHT, StaticWorld

OBSTACLE_CONTYPE, OBSTACLE_CONAFFINITY = 4, 2
PREFIX = "obstacle_"
_COLOR = [0.55, 0.45, 0.35, 1.0]


def add_obstacles(spec: mujoco.MjSpec, world: StaticWorld) -> None:
    """Add the static geoms of ``world``'s obstacles to ``spec``'s world body."""
    z = 0.5 * OBSTACLE_HEIGHT
    body = spec.worldbody
    count: dict[int, int] = {}

    def name(owner: int) -> str:
        k = count.get(owner, 0)
        count[owner] = k + 1
        return f"{PREFIX}{owner}/{k}"

    b = world.boxes
    for center, half, yaw, owner in zip(b.center, b.half, b.yaw, b.owner, strict=True):
        body.add_geom(
            name=name(int(owner)),
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=[half[0], half[1], z],
            pos=[center[0], center[1], z],
            quat=[np.cos(0.5 * yaw), 0.0, 0.0, np.sin(0.5 * yaw)],
            contype=OBSTACLE_CONTYPE,
            conaffinity=OBSTACLE_CONAFFINITY,
            rgba=_COLOR,
        )
    d = world.discs
    for center, radius, owner in zip(d.center, d.radius, d.owner, strict=True):
        body.add_geom(
            name=name(int(owner)),
            type=mujoco.mjtGeom.mjGEOM_CYLINDER,
            size=[radius, z, 0.0],
            pos=[center[0], center[1], z],
            contype=OBSTACLE_CONTYPE,
            conaffinity=OBSTACLE_CONAFFINITY,
            rgba=_COLOR,
        )


def geom_obstacles(model: mujoco.MjModel) -> np.ndarray:
    """(ngeom,) the obstacle id of every geom of ``model``, -1 for the others."""
    out = np.full(model.ngeom, -1, dtype=np.int64)
    for g in range(model.ngeom):
        name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, g) or ""
        if name.startswith(PREFIX) and "/" in name:
            out[g] = int(name[len(PREFIX) : name.index("/")])
    return out


def obstacle_pairs(
    geom_robot: np.ndarray, geom_obstacle: np.ndarray, data: mujoco.MjData
) -> np.ndarray:
    """(K, 2) int [robot, obstacle] pairs, sorted, each once, touching in ``data`` now."""
    if data.ncon == 0:
        return np.zeros((0, 2), dtype=np.int64)
    geom = data.contact.geom[: data.ncon]
    robot, obstacle = geom_robot[geom], geom_obstacle[geom]
    hit_a = (robot[:, 0] >= 0) & (obstacle[:, 1] >= 0)
    hit_b = (robot[:, 1] >= 0) & (obstacle[:, 0] >= 0)
    pairs = np.concatenate(
        [
            np.column_stack([robot[hit_a, 0], obstacle[hit_a, 1]]),
            np.column_stack([robot[hit_b, 1], obstacle[hit_b, 0]]),
        ]
    )
    return np.unique(pairs, axis=0) if len(pairs) else pairs.astype(np.int64).reshape(0, 2)
