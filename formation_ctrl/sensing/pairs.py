"""The one pair search of the testbed: the pairs ``i < j`` of a team closer than a radius.

Every question "which robots are within r of each other" goes through
:func:`close_pairs`: who hears whom (Assumption 1 of [Do2008], :mod:`.heard`), the
pairs with a nonzero ``beta_ij`` (property 3 of eq. (21), the law's default neighbours and
the sum of (44)), and the pairs that may hold a team's smallest safety gap (Fig. 4(d)).

A pair is in iff ``hypot(x_i - x_j, y_i - y_j) < r_ij``, strictly, with the radius given
per team (a scalar), per robot ((N,): ``r_ij = max(r_i, r_j)``, either robot's disc holds
the other) or per pair ((N, N) symmetric, diagonal ignored). The distance is
``numpy.hypot`` of the coordinate differences in every path, so that the paths agree to
the last bit, boundary included. Candidates come from the dense (N, N) distances for a
small team, else from a grid of cells (:mod:`.cells`) or, for a team too sparse for a
grid, a KD-tree (:class:`scipy.spatial.cKDTree`), searched at the largest radius and then
decided exactly as above: a spread team of N robots with a handful of neighbours each
costs O(N) pairs to filter, never the O(N^2) of a dense distance matrix.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from formation_ctrl.jit import jit
from formation_ctrl.sensing.cells import cell_pairs

DENSE_MAX = 48
"""Teams up to this size take their pairs from the dense (N, N) distances instead of a grid
or a KD-tree (the same pairs; measured crossover ≈ 50 robots, docs/performance.md)."""
SEARCH_MARGIN = 1e-9
"""Relative margin on the radius a grid or a KD-tree is searched at: pairs their own
rounding might drop at ``r = max r_ij`` are kept, then decided exactly by
``hypot(dx, dy) < r_ij``. A caller whose radius is itself rounded arithmetic widens it by
the same margin."""


@dataclass(frozen=True)
class Pairs:
    """The pairs ``i < j`` of a team of ``n`` closer than their radius, ascending (i, then
    j: ``np.triu_indices`` order): ``i``, ``j`` (K,) int and ``distance`` (K,)
    ``hypot(x_i - x_j, y_i - y_j)`` [m]."""

    n: int
    i: np.ndarray
    j: np.ndarray
    distance: np.ndarray

    def rows(self) -> tuple[np.ndarray, np.ndarray]:
        """The symmetric relation "i and j are a pair" in the padded per-robot layout
        ``(idx, mask)`` (N, K): row r = the robots paired with r, ascending, ``mask`` True
        on them, ``idx`` 0 on padding; K = the largest row (0 if there is no pair)."""
        return _padded_rows(self.n, self.i, self.j)


def largest_radius(radius: float | np.ndarray, n: int) -> float:
    """The largest ``r_ij`` of a team of ``n`` for :func:`close_pairs`' ``radius`` (scalar,
    (N,) per robot, or (N, N) per pair off the diagonal) [m]; 0 for a team of < 2."""
    r = np.asarray(radius, dtype=float)
    if r.ndim == 0:
        return float(r)
    if n < 2:
        return 0.0
    return float(np.max(r)) if r.ndim == 1 else float(np.max(r[~np.eye(n, dtype=bool)]))


def close_pairs(q: np.ndarray, radius: float | np.ndarray, r_max: float | None = None) -> Pairs:
    """The pairs ``i < j`` of positions ``q`` (N, 2) [m] with ``hypot(q_i - q_j) < r_ij``.

    ``radius`` [m]: a scalar, (N,) per robot (``r_ij = max(r_i, r_j)``) or (N, N) per pair
    (symmetric, diagonal ignored); ``r_max``: :func:`largest_radius` of it, if the caller
    keeps it. A robot with a non-finite coordinate is in no pair.
    """
    q = np.asarray(q, dtype=float)
    r = np.asarray(radius, dtype=float)
    n = q.shape[0]
    finite = np.isfinite(q).all(axis=1)
    if not finite.all():  # nan or inf is farther than any radius: search the others
        kept = np.flatnonzero(finite)
        sub = close_pairs(q[kept], r if r.ndim == 0 else _restricted(r, kept), r_max)
        return Pairs(n, kept[sub.i], kept[sub.j], sub.distance)
    if r_max is None:
        r_max = largest_radius(r, n)
    if n < 2 or not r_max > 0.0:
        empty = np.zeros(0, np.intp)
        return Pairs(n, empty, empty, np.zeros(0))
    if n <= DENSE_MAX or not np.isfinite(r_max):
        return _dense_pairs(q, r)
    r_search = r_max * (1.0 + SEARCH_MARGIN)
    candidates = cell_pairs(q, r_search)
    if candidates is None:  # too sparse for a grid of cells
        # a sliding-midpoint tree, not median-balanced: the same pairs (query_pairs tests
        # every candidate's distance), ≈ 1.5x cheaper to build and search at N = 1000
        tree = cKDTree(q, balanced_tree=False, compact_nodes=False)
        found = tree.query_pairs(r_search, output_type="ndarray")
        candidates = found[:, 0], found[:, 1]
    a, b = candidates
    d = np.hypot(q[a, 0] - q[b, 0], q[a, 1] - q[b, 1])
    keep = d < _pair_radius(r, a, b)
    a, b, d = a[keep], b[keep], d[keep]
    order = np.argsort(a * n + b)
    return Pairs(n, a[order].astype(np.intp), b[order].astype(np.intp), d[order])


def nearest(q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Each robot's nearest other robot: ``(distance, index)`` (N,) [m], for finite ``q``
    (N, 2) [m], N >= 2 (a KD-tree query, O(N log N))."""
    distance, index = cKDTree(q).query(q, k=2)
    return distance[:, 1], index[:, 1]


def _restricted(r: np.ndarray, kept: np.ndarray) -> np.ndarray:
    """A per-robot or per-pair radius restricted to the robots ``kept``."""
    return r[kept] if r.ndim == 1 else r[np.ix_(kept, kept)]


def _pair_radius(r: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray | float:
    """``r_ab`` of the pairs ``(a, b)``: the scalar, the larger robot radius, or r[a, b]."""
    if r.ndim == 0:
        return float(r)
    return np.maximum(r[a], r[b]) if r.ndim == 1 else r[a, b]


def _dense_pairs(q: np.ndarray, r: np.ndarray) -> Pairs:
    """:func:`close_pairs` from the (N, N) distances, for small teams where a grid or a tree
    costs more (N = 10: ≈ 2x cheaper, measured)."""
    n = q.shape[0]
    d = np.hypot(q[:, None, 0] - q[None, :, 0], q[:, None, 1] - q[None, :, 1])
    if r.ndim == 1:
        r = np.maximum(r[:, None], r[None, :])
    inside = np.triu(d < r, k=1)
    i, j = np.nonzero(inside)
    return Pairs(n, i.astype(np.intp), j.astype(np.intp), d[i, j])


@jit
def _padded_rows(n: int, i: np.ndarray, j: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:meth:`Pairs.rows` in one compiled call. Pairs ascending (i, then j) give each row
    its robots ascending when appended in pair order: row r gets the pairs ``(x, r)``,
    ``x < r``, before the pairs ``(r, y)``, each group in ascending order."""
    count = np.zeros(n, dtype=np.intp)
    for k in range(i.shape[0]):
        count[i[k]] += 1
        count[j[k]] += 1
    width = 0
    for r in range(n):
        width = max(width, count[r])
    idx = np.zeros((n, width), dtype=np.intp)
    mask = np.zeros((n, width), dtype=np.bool_)
    fill = np.zeros(n, dtype=np.intp)
    for k in range(i.shape[0]):
        a, b = i[k], j[k]
        idx[a, fill[a]] = b
        mask[a, fill[a]] = True
        fill[a] += 1
        idx[b, fill[b]] = a
        mask[b, fill[b]] = True
        fill[b] += 1
    return idx, mask
