"""A run's static world in its recording: drawn in the top view, and stored to be read back.

The obstacles are logged once, static, under ``/world/obstacles`` (:mod:`.layout`): every
rectangle (boxes, wall pieces, arena walls, included boxes) in one ``Boxes3D``, every disc
in one ``Cylinders3D``, both of the obstacles' height, and the arena's outline as a
``LineStrips3D``. The primitives also go into the recording's info (:func:`world_info`), so
that :func:`world_from_info` gives ``read_recording`` the same
:class:`~formation_ctrl.world.StaticWorld` back (for ``plot`` and ``inspect``).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from formation_ctrl.recording import layout
from formation_ctrl.world import Boxes, Discs, StaticWorld
from formation_ctrl.world.obstacles import OBSTACLE_HEIGHT

if TYPE_CHECKING:
    import rerun as rr

_COLOR = [140, 115, 90, 255]


def log_world(rec: rr.RecordingStream, world: StaticWorld) -> None:
    """Log ``world``'s obstacles, static, under ``/world/obstacles``."""
    import rerun as rr  # not for read_recording (inspect, docs/performance.md)

    z = 0.5 * OBSTACLE_HEIGHT
    b, d = world.boxes, world.discs
    if len(b):
        rec.log(
            layout.OBSTACLE_BOXES,
            rr.Boxes3D(
                centers=np.column_stack([b.center, np.full(len(b), z)]),
                half_sizes=np.column_stack([b.half, np.full(len(b), z)]),
                quaternions=np.column_stack(
                    [np.zeros((len(b), 2)), np.sin(0.5 * b.yaw), np.cos(0.5 * b.yaw)]
                ),
                colors=[_COLOR],
                labels=[world.names[k] for k in b.owner],
                fill_mode=rr.components.FillMode.Solid,
            ),
            static=True,
        )
    if len(d):
        rec.log(
            layout.OBSTACLE_CYLINDERS,
            rr.Cylinders3D(
                lengths=np.full(len(d), OBSTACLE_HEIGHT),
                radii=d.radius,
                centers=np.column_stack([d.center, np.full(len(d), z)]),
                colors=[_COLOR],
                labels=[world.names[k] for k in d.owner],
                fill_mode=rr.components.FillMode.Solid,
            ),
            static=True,
        )
    if world.arena is not None:
        (x0, y0), (x1, y1) = world.arena
        outline = [[x0, y0, 0.0], [x1, y0, 0.0], [x1, y1, 0.0], [x0, y1, 0.0], [x0, y0, 0.0]]
        rec.log(layout.OBSTACLE_ARENA, rr.LineStrips3D([outline], colors=[_COLOR]), static=True)


def world_info(world: StaticWorld) -> dict:
    """``world``'s obstacles as JSON-ready lists (the recording's info, key ``world``)."""
    b, d = world.boxes, world.discs
    return {
        "names": list(world.names),
        "boxes": {
            "center": b.center.tolist(),
            "half": b.half.tolist(),
            "yaw": b.yaw.tolist(),
            "owner": b.owner.tolist(),
        },
        "discs": {
            "center": d.center.tolist(),
            "radius": d.radius.tolist(),
            "owner": d.owner.tolist(),
        },
        "arena": None if world.arena is None else [a.tolist() for a in world.arena],
    }


def world_from_info(info: dict | None) -> StaticWorld:
    """The :class:`StaticWorld` :func:`world_info` stored (empty for None: a recording
    without obstacles or written before worlds existed)."""
    if not info:
        return StaticWorld()
    b, d = info["boxes"], info["discs"]
    return StaticWorld(
        names=tuple(info["names"]),
        boxes=Boxes(
            center=np.asarray(b["center"], dtype=float).reshape(-1, 2),
            half=np.asarray(b["half"], dtype=float).reshape(-1, 2),
            yaw=np.asarray(b["yaw"], dtype=float),
            owner=np.asarray(b["owner"], dtype=int),
        ),
        discs=Discs(
            center=np.asarray(d["center"], dtype=float).reshape(-1, 2),
            radius=np.asarray(d["radius"], dtype=float),
            owner=np.asarray(d["owner"], dtype=int),
        ),
        arena=None if info["arena"] is None else tuple(np.asarray(a) for a in info["arena"]),
    )
