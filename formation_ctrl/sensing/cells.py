"""Candidate pairs within a radius by a uniform cell grid (compiled): the role of
``cKDTree.query_pairs`` in :func:`formation_ctrl.sensing.pairs.close_pairs`, ≈ 10x
cheaper for a team spread over a bounded area (N = 1000 on a grid: ≈ 30 vs 300-450 µs).

The plane is cut into square cells a little larger than the search radius ``r``, so two
robots within ``r`` of each other lie in the same or adjacent cells; each robot is
compared with the robots of its 3 x 3 block of cells. A pair is a candidate when
``dx * dx + dy * dy <= r * r``; the caller decides the relation exactly (``hypot < r_ij``)
on the candidates, so the search only has to hold every pair closer than ``r``.
"""

from __future__ import annotations

import numpy as np

from formation_ctrl.jit import jit

_CELL_MARGIN = 1e-9
"""Cells are ``r (1 + _CELL_MARGIN)`` wide: a pair within ``r`` never lands two cells
apart by the rounding of ``(x - x_min) / width`` (its error is ~1e-16 of at most
``_MAX_CELLS_PER_ROBOT * N`` cells, far below the margin)."""
_MAX_CELLS_PER_ROBOT = 4
"""A team whose bounding box needs more cells than this per robot (+ 64) is too sparse
for the grid: :func:`cell_pairs` returns None and the caller uses a KD-tree."""


@jit
def _extent(q):
    x0, y0, x1, y1 = q[0, 0], q[0, 1], q[0, 0], q[0, 1]
    for k in range(1, q.shape[0]):
        x0, x1 = min(x0, q[k, 0]), max(x1, q[k, 0])
        y0, y1 = min(y0, q[k, 1]), max(y1, q[k, 1])
    return x0, y0, x1, y1


@jit
def _cells(q, width, nx, ny, x0, y0):
    n = q.shape[0]
    cx = np.empty(n, np.int64)
    cy = np.empty(n, np.int64)
    for k in range(n):
        cx[k] = min(int((q[k, 0] - x0) / width), nx - 1)  # the far edge may round up
        cy[k] = min(int((q[k, 1] - y0) / width), ny - 1)
    return cx, cy


@jit
def _pairs(q, r, cx, cy, nx, ny):
    n = q.shape[0]
    start = np.zeros(nx * ny + 1, np.int64)  # robots sorted by cell (counting sort)
    for k in range(n):
        start[cy[k] * nx + cx[k] + 1] += 1
    for c in range(nx * ny):
        start[c + 1] += start[c]
    fill = start[:-1].copy()
    order = np.empty(n, np.int64)
    for k in range(n):
        c = cy[k] * nx + cx[k]
        order[fill[c]] = k
        fill[c] += 1
    r2 = r * r
    out_a = np.empty(0, np.int64)
    out_b = np.empty(0, np.int64)
    for write in range(2):  # count, then fill
        m = 0
        for a in range(n):
            for gy in range(max(cy[a] - 1, 0), min(cy[a] + 2, ny)):
                for gx in range(max(cx[a] - 1, 0), min(cx[a] + 2, nx)):
                    c = gy * nx + gx
                    for s in range(start[c], start[c + 1]):
                        b = order[s]
                        if b <= a:
                            continue
                        dx = q[b, 0] - q[a, 0]
                        dy = q[b, 1] - q[a, 1]
                        if dx * dx + dy * dy <= r2:
                            if write:
                                out_a[m] = a
                                out_b[m] = b
                            m += 1
        if not write:
            out_a = np.empty(m, np.int64)
            out_b = np.empty(m, np.int64)
    return out_a, out_b


def cell_pairs(q: np.ndarray, r: float) -> tuple[np.ndarray, np.ndarray] | None:
    """Pairs (a, b), a < b, of the finite positions ``q`` (N, 2) [m] with
    ``dx * dx + dy * dy <= r * r`` [m], every pair closer than ``r`` among them, in no
    particular order; None when the team is too sparse for a grid (use a KD-tree)."""
    width = r * (1.0 + _CELL_MARGIN)
    q = np.ascontiguousarray(q, dtype=np.float64)
    x0, y0, x1, y1 = _extent(q)
    most = _MAX_CELLS_PER_ROBOT * q.shape[0] + 64
    span_x, span_y = (x1 - x0) / width, (y1 - y0) / width
    if not (span_x < most and span_y < most):  # also guards nx * ny against overflow
        return None
    nx, ny = int(span_x) + 1, int(span_y) + 1
    if nx * ny > most:
        return None
    cx, cy = _cells(q, width, nx, ny, x0, y0)
    return _pairs(q, float(r), cx, cy, nx, ny)
