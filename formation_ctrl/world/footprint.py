"""A robot's footprint in the plane: the discs that cover its hull, for geometric contacts.

The ideal plant (eq. 5 of [Do2008]) has no bodies; it reports a robot-obstacle contact when
one of these discs, carried with the robot's pose, touches an obstacle — the same hull
MuJoCo collides with obstacles (docs/worlds.md). A disc per hull geom (``contype`` bit 2,
as in every robot of ``models/``): an upright cylinder or a sphere exactly, an upright box
by its circumscribed disc, any other geom by its bounding sphere (``geom_rbound``): all
conservative.
"""

from __future__ import annotations

import numpy as np

HULL_BIT = 2


def hull_discs(model) -> np.ndarray:
    """(k, 3) [x, y, radius] [m] of each hull geom of a compiled one-robot ``model``
    (MjModel), in the chassis frame at P0 (the model at its ``qpos0``, chassis at the
    origin, heading +x); (0, 3) if the robot has no hull geom."""
    import mujoco

    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    G = mujoco.mjtGeom
    rows = []
    for g in np.flatnonzero(model.geom_contype & HULL_BIT):
        size, kind = model.geom_size[g], int(model.geom_type[g])
        upright = abs(abs(data.geom_xmat[g][8]) - 1.0) < 1e-9
        if kind == int(G.mjGEOM_SPHERE) or (kind == int(G.mjGEOM_CYLINDER) and upright):
            radius = float(size[0])
        elif kind == int(G.mjGEOM_BOX) and upright:
            radius = float(np.hypot(size[0], size[1]))  # the rectangle's circumscribed disc
        else:
            radius = float(model.geom_rbound[g])
        rows.append([*data.geom_xpos[g][:2], radius])
    return np.array(rows, dtype=float).reshape(-1, 3)


def footprint_centres(pose: np.ndarray, discs: np.ndarray) -> np.ndarray:
    """(N, k, 2) world positions [m] of the ``discs`` (k, 3) of robots at ``pose`` (N, 3)."""
    c, s = np.cos(pose[:, 2])[:, None], np.sin(pose[:, 2])[:, None]
    x, y = discs[None, :, 0], discs[None, :, 1]
    return np.stack([pose[:, 0:1] + c * x - s * y, pose[:, 1:2] + s * x + c * y], axis=-1)


def footprint_contacts(pose: np.ndarray, discs: np.ndarray, world) -> np.ndarray:
    """(K, 2) int [robot, obstacle] pairs, sorted, each once, where a footprint disc of a
    robot at ``pose`` (N, 3) touches an obstacle of ``world`` (a StaticWorld)."""
    n, k = pose.shape[0], discs.shape[0]
    if world.n_obstacles == 0 or k == 0:
        return np.zeros((0, 2), dtype=int)
    centres = footprint_centres(pose, discs).reshape(n * k, 2)
    pairs = world.touching(centres, np.tile(discs[:, 2], n))
    pairs[:, 0] //= k
    return np.unique(pairs, axis=0) if len(pairs) else pairs
