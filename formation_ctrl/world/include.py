"""The user's own MJCF file of static geometry (``world.include``), read as obstacles.

Only static geometry is allowed: the file may hold bodies and geoms, but no joints,
actuators, tendons, equality constraints or planes (the world has its own floor). Each
collision geom must be a box turned about the vertical only, or an upright cylinder; its
pose is taken as compiled (body frames included) and it becomes one obstacle of the run,
built into the MuJoCo plants like the scenario's own (docs/worlds.md). Geoms with
``contype = conaffinity = 0`` (visual only) are left out.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

_UPRIGHT = 1e-6  # |1 - z_z| of a geom's frame below which it counts as upright


class IncludeError(ValueError):
    """An include file that is not an MJCF of static box / cylinder geoms (one line)."""


@dataclass(frozen=True)
class StaticGeom:
    """One included geom: ``kind`` "box" or "cylinder", ``name``, ``center`` (2,) [m],
    ``half`` (2,) half sizes [m] (a cylinder: [radius, radius]), ``yaw`` [rad]."""

    kind: str
    name: str
    center: np.ndarray
    half: np.ndarray
    yaw: float


def read_static_geoms(path: Path) -> list[StaticGeom]:
    """The collision geoms of the MJCF file at ``path``; :class:`IncludeError` if it cannot
    be read or holds anything but static box / upright cylinder geoms."""
    import mujoco  # only a scenario with an include needs MuJoCo to load

    if path.suffix.lower() not in (".xml", ".mjcf"):
        raise IncludeError(f"not an MJCF file (suffix {path.suffix or 'none'})")
    if not path.is_file():
        raise IncludeError("no such file")
    try:
        model = mujoco.MjSpec.from_file(str(path)).compile()
    except Exception as err:  # MuJoCo raises ValueError with a multi-line text
        raise IncludeError(" ".join(str(err).split())[:200]) from None
    for what, count in (
        ("joints", model.njnt),
        ("actuators", model.nu),
        ("tendons", model.ntendon),
        ("equality constraints", model.neq),
    ):
        if count:
            raise IncludeError(f"{count} {what}")
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    out = []
    G = mujoco.mjtGeom
    for g in range(model.ngeom):
        if model.geom_contype[g] == 0 and model.geom_conaffinity[g] == 0:
            continue
        name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, g) or f"geom {g}"
        kind = {int(G.mjGEOM_BOX): "box", int(G.mjGEOM_CYLINDER): "cylinder"}.get(
            int(model.geom_type[g])
        )
        if kind is None:
            raise IncludeError(f"geom '{name}' is a {G(model.geom_type[g]).name[7:].lower()}")
        xmat = data.geom_xmat[g].reshape(3, 3)
        if abs(1.0 - abs(xmat[2, 2])) > _UPRIGHT:
            raise IncludeError(f"geom '{name}' is tilted (only turns about the vertical)")
        size = model.geom_size[g]
        half = np.array(size[:2]) if kind == "box" else np.array([size[0], size[0]])
        out.append(
            StaticGeom(
                kind=kind,
                name=name,
                center=data.geom_xpos[g][:2].copy(),
                half=half,
                yaw=float(np.arctan2(xmat[1, 0], xmat[0, 0])),
            )
        )
    if not out:
        raise IncludeError("no collision geom")
    return out
