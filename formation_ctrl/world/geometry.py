"""Signed distances in the plane from points to the two primitives every obstacle is made of.

A world's obstacles (:mod:`formation_ctrl.world.obstacles`) are unions of yawed rectangles
(a ``box``, each segment of a ``wall``, each of the four walls of an ``arena``) and discs
(a ``cylinder``). For a point p and a primitive, :func:`box_distance` and
:func:`disc_distance` give

- the signed distance d(p) from p to the primitive's boundary [m]: positive outside,
  zero on the boundary, negative inside (minus the distance to the nearest face);
- the closest boundary point c(p) (2,) [m], so that |d(p)| = ||p - c(p)||;

vectorised over points (axis 0) and primitives (axis 1). Where d is differentiable its
gradient is the outward unit normal (p - c) / d outside and (c - p) / |d| inside, which
is what a barrier on the distance needs (docs/worlds.md).
"""

from __future__ import annotations

import numpy as np


def rotation(yaw: np.ndarray) -> np.ndarray:
    """(M, 2, 2) rotations by ``yaw`` (M,) [rad], counter-clockwise: columns are the
    primitive's x and y axes in the world frame."""
    c, s = np.cos(yaw), np.sin(yaw)
    return np.stack([np.stack([c, -s], axis=-1), np.stack([s, c], axis=-1)], axis=-2)


def box_distance(
    points: np.ndarray, center: np.ndarray, half: np.ndarray, yaw: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Signed distance (N, M) [m] and closest boundary point (N, M, 2) [m] from ``points``
    (N, 2) to M rectangles of ``center`` (M, 2), half side lengths ``half`` (M, 2) > 0
    along their own axes, turned by ``yaw`` (M,) [rad] about their centre (one compiled
    pass, :func:`formation_ctrl.world.compiled.box_rows`; the rotation's cos and sin are
    numpy's, as in :func:`rotation`)."""
    # numba only where a distance is computed: reading a recording imports this module
    from formation_ctrl.world.compiled import box_rows

    points = np.ascontiguousarray(points, dtype=float).reshape(-1, 2)
    center = np.ascontiguousarray(center, dtype=float).reshape(-1, 2)
    half = np.ascontiguousarray(half, dtype=float).reshape(-1, 2)
    yaw = np.asarray(yaw, dtype=float).reshape(-1)
    return box_rows(points, center, half, np.cos(yaw), np.sin(yaw))


def disc_distance(
    points: np.ndarray, center: np.ndarray, radius: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Signed distance (N, M) [m] and closest boundary point (N, M, 2) [m] from ``points``
    (N, 2) to M discs of ``center`` (M, 2) and ``radius`` (M,) > 0. At the centre itself
    (no direction) the closest point is taken along +x."""
    rel = points[:, None, :] - center[None, :, :]
    norm = np.hypot(rel[..., 0], rel[..., 1])  # no underflow of x^2 + y^2 near the centre
    safe = np.where(norm > 0.0, norm, 1.0)
    unit = np.where((norm > 0.0)[..., None], rel / safe[..., None], np.array([1.0, 0.0]))
    return norm - radius[None, :], center[None, :, :] + radius[None, :, None] * unit


def box_corners(center: np.ndarray, half: np.ndarray, yaw: np.ndarray) -> np.ndarray:
    """(M, 4, 2) corners [m] of M rectangles (as in :func:`box_distance`), counter-clockwise."""
    signs = np.array([[1.0, 1.0], [-1.0, 1.0], [-1.0, -1.0], [1.0, -1.0]])
    local = signs[None, :, :] * half[:, None, :]  # (M, 4, 2)
    return np.einsum("mij,mkj->mki", rotation(yaw), local) + center[:, None, :]
