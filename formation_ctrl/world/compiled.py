"""The compiled rows of :mod:`formation_ctrl.world.geometry`: the signed distance and the
closest boundary point from every point to every rectangle in one pass (docs/worlds.md).
Its own module so that reading a recording (which imports the world's types) does not
import numba."""

from __future__ import annotations

import math

import numpy as np

from formation_ctrl.jit import jit


@jit
def box_rows(points, center, half, cos_yaw, sin_yaw):
    """:func:`formation_ctrl.world.geometry.box_distance` for every point and rectangle:
    in the rectangle's frame (local = R^T (p - centre)) a point outside a slab
    (|local_k| > half_k for some k) is nearest the clamped point, at the norm of the
    positive excesses; a point inside is nearest the face of the least negative excess
    (the first axis on a tie), at that excess; the closest point is turned back,
    R c + centre."""
    n, m = points.shape[0], center.shape[0]
    dist = np.empty((n, m))
    closest = np.empty((n, m, 2))
    for i in range(n):
        for k in range(m):
            c, s = cos_yaw[k], sin_yaw[k]
            rx, ry = points[i, 0] - center[k, 0], points[i, 1] - center[k, 1]
            lx, ly = c * rx + s * ry, -s * rx + c * ry
            hx, hy = half[k, 0], half[k, 1]
            ex, ey = abs(lx) - hx, abs(ly) - hy
            if ex > 0.0 or ey > 0.0:
                px, py = min(max(lx, -hx), hx), min(max(ly, -hy), hy)
                ox, oy = max(ex, 0.0), max(ey, 0.0)
                dist[i, k] = math.sqrt(ox * ox + oy * oy)
            elif ex != ex or ey != ey:  # a nan coordinate: nan, as numpy's max gives
                px, py = lx, ly
                dist[i, k] = math.nan
            elif ex >= ey:
                px, py = (hx if lx >= 0.0 else -hx), ly
                dist[i, k] = ex
            else:
                px, py = lx, (hy if ly >= 0.0 else -hy)
                dist[i, k] = ey
            closest[i, k, 0] = c * px + -s * py + center[k, 0]
            closest[i, k, 1] = s * px + c * py + center[k, 1]
    return dist, closest
