"""A world's static obstacles as primitives, and the distances from robots to each obstacle.

Every obstacle has an id (its index in :attr:`World.names`): the scenario's
``world.obstacles[k]`` are ids 0 … K-1 in file order, then the four walls of the arena
(x min, x max, y min, y max), then the geoms of the included MJCF file. Each is a union of
primitives (:mod:`formation_ctrl.world.geometry`): a ``box`` or an included box geom is one
rectangle, a ``cylinder`` one disc, a ``wall`` polyline one rectangle per segment (its
length along the segment, ``thickness`` across it), an arena wall one rectangle of
:data:`ARENA_THICKNESS` just outside the arena, so that its inner face is the arena's edge.

The distance from a point to an obstacle is the smallest signed distance to its
primitives (exact outside the obstacle, where every use of it lives: sensing, clearance,
contacts, barriers), and the closest boundary point is that primitive's. See docs/worlds.md.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from formation_ctrl.world.geometry import box_distance, disc_distance

ARENA_THICKNESS = 0.5
"""Thickness of each arena wall [m], outside the arena."""
OBSTACLE_HEIGHT = 1.0
"""Height of every obstacle above the floor in the MuJoCo worlds [m] (robot hulls of the
package's models sit below 0.3 m)."""


def _rows(*shape: int) -> np.ndarray:
    return np.zeros((0, *shape))


@dataclass(frozen=True)
class Boxes:
    """M rectangles: ``center`` (M, 2) [m], ``half`` (M, 2) half side lengths [m], ``yaw``
    (M,) [rad], ``owner`` (M,) int the obstacle id each belongs to."""

    center: np.ndarray = field(default_factory=lambda: _rows(2))
    half: np.ndarray = field(default_factory=lambda: _rows(2))
    yaw: np.ndarray = field(default_factory=lambda: _rows())
    owner: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int))

    def __len__(self) -> int:
        return int(self.owner.shape[0])


@dataclass(frozen=True)
class Discs:
    """M discs (upright cylinders): ``center`` (M, 2) [m], ``radius`` (M,) [m], ``owner``
    (M,) int the obstacle id each belongs to."""

    center: np.ndarray = field(default_factory=lambda: _rows(2))
    radius: np.ndarray = field(default_factory=lambda: _rows())
    owner: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int))

    def __len__(self) -> int:
        return int(self.owner.shape[0])


@dataclass(frozen=True)
class StaticWorld:
    """The static obstacles of a run: ``names`` (one per obstacle id, as errors and events
    name them), their primitives ``boxes`` and ``discs``, the ``arena`` ((2,) min, (2,)
    max) or None, the floor's ``friction`` (None: the robot model's) and the included
    MJCF file ``include`` (None: none), whose geoms MuJoCo builds as they are."""

    names: tuple[str, ...] = ()
    boxes: Boxes = field(default_factory=Boxes)
    discs: Discs = field(default_factory=Discs)
    arena: tuple[np.ndarray, np.ndarray] | None = None
    friction: float | None = None
    include: str | None = None

    @property
    def n_obstacles(self) -> int:
        return len(self.names)

    def distances(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Signed distance (N, K) [m] from each of ``points`` (N, 2) to each of the K
        obstacles' boundary (negative inside) and the closest boundary point (N, K, 2)."""
        points = np.asarray(points, dtype=float).reshape(-1, 2)
        n, k = points.shape[0], self.n_obstacles
        parts = []
        if len(self.boxes):
            b = self.boxes
            parts.append((*box_distance(points, b.center, b.half, b.yaw), b.owner))
        if len(self.discs):
            d = self.discs
            parts.append((*disc_distance(points, d.center, d.radius), d.owner))
        if not parts:
            return np.zeros((n, k)), np.zeros((n, k, 2))
        dist = np.concatenate([p[0] for p in parts], axis=1)  # (N, P)
        closest = np.concatenate([p[1] for p in parts], axis=1)  # (N, P, 2)
        owner = np.concatenate([p[2] for p in parts])
        order = np.argsort(owner, kind="stable")  # each obstacle's primitives side by side
        dist, closest, owner = dist[:, order], closest[:, order], owner[order]
        if owner.shape[0] == k:  # one primitive per obstacle
            return dist, closest
        starts = np.flatnonzero(np.r_[True, owner[1:] != owner[:-1]])
        best = np.minimum.reduceat(dist, starts, axis=1)  # (N, K)
        counts = np.diff(np.r_[starts, owner.shape[0]])
        # the first primitive of each obstacle that attains its minimum
        rank = np.arange(owner.shape[0], 0, -1)
        hit = np.where(dist == np.repeat(best, counts, axis=1), rank, 0)
        first = owner.shape[0] - np.maximum.reduceat(hit, starts, axis=1)
        first = np.minimum(first, owner.shape[0] - 1)  # a nan distance matches nothing
        return best, closest[np.arange(n)[:, None], first]

    def clearance(self, points: np.ndarray, R_lo: np.ndarray) -> np.ndarray:
        """(N,) distance [m] from each robot's safety disc (radius ``R_lo`` (N,) about
        ``points`` (N, 2)) to the nearest obstacle: negative when they overlap, +inf
        without obstacles."""
        if self.n_obstacles == 0:
            return np.full(np.asarray(points).reshape(-1, 2).shape[0], np.inf)
        dist, _ = self.distances(points)
        return dist.min(axis=1) - np.asarray(R_lo, dtype=float)

    def touching(self, points: np.ndarray, radius: np.ndarray) -> np.ndarray:
        """(K, 2) int [robot, obstacle] pairs, sorted, where the disc of ``radius`` (N,)
        about ``points`` (N, 2) touches or enters the obstacle (distance <= radius)."""
        if self.n_obstacles == 0:
            return np.zeros((0, 2), dtype=int)
        dist, _ = self.distances(points)
        robot, obstacle = np.nonzero(dist <= np.asarray(radius, dtype=float).reshape(-1, 1))
        return np.column_stack([robot, obstacle]).astype(int)


def rectangle_of_segment(
    start: np.ndarray, end: np.ndarray, thickness: float
) -> tuple[np.ndarray, np.ndarray, float]:
    """The rectangle of a wall segment from ``start`` to ``end`` (2,) [m], ``thickness``
    [m] across: its centre (2,), half sizes (2,) and yaw [rad]."""
    delta = np.asarray(end, dtype=float) - np.asarray(start, dtype=float)
    length = float(np.hypot(*delta))
    center = 0.5 * (np.asarray(start, dtype=float) + np.asarray(end, dtype=float))
    return center, np.array([0.5 * length, 0.5 * thickness]), float(np.arctan2(delta[1], delta[0]))


def arena_walls(lo: np.ndarray, hi: np.ndarray) -> list[tuple[str, np.ndarray, np.ndarray]]:
    """The four walls of the arena [lo, hi] (2,) each as (name, centre, half sizes), of
    :data:`ARENA_THICKNESS` just outside it, long enough to close the corners."""
    lo, hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    t = ARENA_THICKNESS
    mid, half = 0.5 * (lo + hi), 0.5 * (hi - lo)
    return [
        ("arena x_min", np.array([lo[0] - 0.5 * t, mid[1]]), np.array([0.5 * t, half[1] + t])),
        ("arena x_max", np.array([hi[0] + 0.5 * t, mid[1]]), np.array([0.5 * t, half[1] + t])),
        ("arena y_min", np.array([mid[0], lo[1] - 0.5 * t]), np.array([half[0] + t, 0.5 * t])),
        ("arena y_max", np.array([mid[0], hi[1] + 0.5 * t]), np.array([half[0] + t, 0.5 * t])),
    ]
