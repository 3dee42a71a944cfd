"""The scenario's ``world:`` section resolved into a :class:`~formation_ctrl.world.StaticWorld`
and checked against the team's start, each problem a one-line :class:`ScenarioError`.

Checks: every wall piece has a length, the arena is a non-empty rectangle that contains
every robot's start, no robot starts with its safety disc (radius R_lo about P0) touching
or inside an obstacle (the error names the robot and the obstacle), and an ``include`` file
is an MJCF holding only static box and upright cylinder geoms (docs/worlds.md).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from formation_ctrl.scenario.errors import Loc, ScenarioError
from formation_ctrl.scenario.schema import BoxObstacle, CylinderObstacle, World
from formation_ctrl.world import Boxes, Discs, StaticWorld
from formation_ctrl.world.include import IncludeError, read_static_geoms
from formation_ctrl.world.obstacles import arena_walls, rectangle_of_segment

_DEGENERATE = 1e-9  # m: a wall piece shorter than this has no direction


def resolve_world(
    spec: World | None,
    q0: np.ndarray,
    R_lo: np.ndarray,
    names: tuple[str, ...],
    source: str,
    base_dir: Path,
) -> StaticWorld:
    """The static world of ``spec`` (None: an empty plane), checked against the start
    positions ``q0`` (N, 2) [m] and safety radii ``R_lo`` (N,) of robots ``names``."""
    if spec is None:
        return StaticWorld()
    labels: list[str] = []
    locs: list[Loc] = []
    boxes: list[tuple[np.ndarray, np.ndarray, float, int]] = []
    discs: list[tuple[np.ndarray, float, int]] = []

    def add(label: str, loc: Loc) -> int:
        labels.append(label)
        locs.append(loc)
        return len(labels) - 1

    for k, ob in enumerate(spec.obstacles):
        loc = ("world", "obstacles", k)
        oid = add(f"world.obstacles[{k}] ({ob.shape})", loc)
        if isinstance(ob, BoxObstacle):
            boxes.append((np.array(ob.center), 0.5 * np.array(ob.size), ob.yaw, oid))
        elif isinstance(ob, CylinderObstacle):
            discs.append((np.array(ob.center), ob.radius, oid))
        else:
            for j, (a, b) in enumerate(zip(ob.points[:-1], ob.points[1:], strict=True)):
                if np.hypot(b[0] - a[0], b[1] - a[1]) < _DEGENERATE:
                    raise ScenarioError(
                        source,
                        (*loc, "points", j + 1),
                        f"the same point as points[{j}]",
                        "consecutive wall points at least 1e-9 m apart",
                    )
                center, half, yaw = rectangle_of_segment(np.array(a), np.array(b), ob.thickness)
                boxes.append((center, half, yaw, oid))
    arena = None
    if spec.arena is not None:
        lo, hi = np.array(spec.arena.min), np.array(spec.arena.max)
        if np.any(hi <= lo):
            raise ScenarioError(
                source,
                ("world", "arena", "max"),
                f"{spec.arena.max} not above min {spec.arena.min}",
                "max > min in x and in y",
            )
        outside = np.flatnonzero(np.any((q0 <= lo) | (q0 >= hi), axis=1))
        if outside.size:
            i = int(outside[0])
            raise ScenarioError(
                source,
                ("world", "arena"),
                f"robot {i} ({names[i]}) starts at "
                f"[{q0[i, 0]:.6g}, {q0[i, 1]:.6g}], outside [{lo.tolist()}, {hi.tolist()}]",
                "an arena that contains every robot's start",
            )
        for name, center, half in arena_walls(lo, hi):
            boxes.append((center, half, 0.0, add(name, ("world", "arena"))))
        arena = (lo, hi)
    include = None
    if spec.include is not None:
        path = (base_dir / spec.include).resolve()
        try:
            geoms = read_static_geoms(path)
        except IncludeError as err:
            raise ScenarioError(
                source,
                ("world", "include"),
                f"{spec.include}: {err}",
                "an MJCF file (relative to the scenario) with only static box and upright "
                "cylinder geoms: no joints, actuators, tendons, equalities or planes",
            ) from None
        for geom in geoms:
            oid = add(f"world.include {geom.name}", ("world", "include"))
            if geom.kind == "box":
                boxes.append((geom.center, geom.half, geom.yaw, oid))
            else:
                discs.append((geom.center, float(geom.half[0]), oid))
        include = str(path)
    world = StaticWorld(
        names=tuple(labels),
        boxes=_boxes(boxes),
        discs=_discs(discs),
        arena=arena,
        friction=None if spec.floor is None else spec.floor.friction,
        include=include,
    )
    _check_starts(world, locs, q0, R_lo, names, source)
    return world


def _boxes(rows: list[tuple[np.ndarray, np.ndarray, float, int]]) -> Boxes:
    if not rows:
        return Boxes()
    return Boxes(
        center=np.array([r[0] for r in rows], dtype=float),
        half=np.array([r[1] for r in rows], dtype=float),
        yaw=np.array([r[2] for r in rows], dtype=float),
        owner=np.array([r[3] for r in rows], dtype=int),
    )


def _discs(rows: list[tuple[np.ndarray, float, int]]) -> Discs:
    if not rows:
        return Discs()
    return Discs(
        center=np.array([r[0] for r in rows], dtype=float),
        radius=np.array([r[1] for r in rows], dtype=float),
        owner=np.array([r[2] for r in rows], dtype=int),
    )


def _check_starts(
    world: StaticWorld,
    locs: list[Loc],
    q0: np.ndarray,
    R_lo: np.ndarray,
    names: tuple[str, ...],
    source: str,
) -> None:
    """No robot's safety disc touches or enters an obstacle at the start."""
    if world.n_obstacles == 0:
        return
    dist, _ = world.distances(q0)
    gap = dist - R_lo[:, None]
    if np.all(gap > 0.0):
        return
    i, k = np.unravel_index(int(np.argmin(gap)), gap.shape)
    where = "inside" if dist[i, k] <= 0.0 else f"{dist[i, k]:.6g} m from"
    raise ScenarioError(
        source,
        locs[k],
        f"robot {i} ({names[i]}) starts at [{q0[i, 0]:.6g}, {q0[i, 1]:.6g}], "
        f"{where} {world.names[k]}",
        f"every robot's safety disc clear of every obstacle at the start (R_lo = {R_lo[i]:g} m)",
    )
