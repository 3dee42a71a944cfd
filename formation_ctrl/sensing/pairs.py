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

Compiled callers (the compiled tick of :mod:`formation_ctrl.runner.fast_tick`, the
compiled closed loop of :mod:`formation_ctrl.controllers.do2008.closed_loop`) use the same
search from inside numba: :func:`dense_pairs` (every pair), :func:`sweep_pairs` (the
candidates within a radius by a sweep along x, for large teams) and :func:`heard_rows`
(Assumption 1 on candidate pairs, the rows of :func:`.heard.who_hears`).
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
        both = np.ones(self.i.shape[0], dtype=bool)
        idx, count = _rows(self.n, self.i, self.j, both, both, 0, 0)
        return idx, np.arange(idx.shape[1]) < count[:, None]

    def directed_rows(
        self, i_to_j: np.ndarray, j_to_i: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """A directed relation on the pairs in the padded per-robot layout ``(index,
        count)``: ``i_to_j`` (K,) bool puts ``j`` in row ``i``, ``j_to_i`` ``i`` in row
        ``j``; row r ascending in ``index[r, :count[r]]``, padded with -1 (N, K), K = the
        largest row, at least 1."""
        return _rows(self.n, self.i, self.j, i_to_j, j_to_i, -1, 1)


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
    if not np.isfinite(q).all():  # nan or inf is farther than any radius: search the others
        kept = np.flatnonzero(np.isfinite(q).all(axis=1))
        sub = close_pairs(q[kept], r if r.ndim == 0 else _restricted(r, kept), r_max)
        return Pairs(n, kept[sub.i], kept[sub.j], sub.distance)
    if r_max is None:
        r_max = largest_radius(r, n)
    if n < 2 or not r_max > 0.0:
        empty = np.zeros(0, np.intp)
        return Pairs(n, empty, empty, np.zeros(0))
    if n <= DENSE_MAX:
        kind = r.ndim  # 0: per team, 1: per robot, 2: per pair
        table = np.ascontiguousarray(r.reshape((1, -1) if kind < 2 else r.shape))
        return Pairs(n, *dense_pairs(np.ascontiguousarray(q), table, kind))
    if not np.isfinite(r_max):
        raise ValueError(f"close_pairs: the largest radius must be finite, got {r_max}")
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


@jit
def sweep_pairs(q, r_search):
    """The candidate pairs ``(a, b)``, ``a < b``, with ``dx^2 + dy^2 <= r_search^2`` (a
    superset of the pairs closer than ``r_search``), by a sweep along x: O(N log N + pairs).
    Unordered; :func:`heard_rows` orders each row."""
    n = q.shape[0]
    order = np.argsort(q[:, 0])
    r2 = r_search * r_search
    cand_a = np.empty(0, np.int64)
    cand_b = np.empty(0, np.int64)
    for write in range(2):  # count, then fill
        m = 0
        for s in range(n):
            a = order[s]
            for t in range(s + 1, n):
                b = order[t]
                dx = q[b, 0] - q[a, 0]
                if dx > r_search:
                    break
                dy = q[b, 1] - q[a, 1]
                if dx * dx + dy * dy <= r2:
                    if write:
                        cand_a[m], cand_b[m] = min(a, b), max(a, b)
                    m += 1
        if not write:
            cand_a, cand_b = np.empty(m, np.int64), np.empty(m, np.int64)
    return cand_a, cand_b


@jit
def heard_rows(q, R_hi, cand_a, cand_b):
    """Assumption 1 of [Do2008] on candidate pairs ``a < b`` that hold every pair within
    ``max R_hi`` (:func:`dense_pairs`, :func:`sweep_pairs`): ``(index (N, K), count (N,))``,
    i hears j != i iff ``hypot(x_i - x_j, y_i - y_j) < R_hi_i``, each row's senders
    ascending, padded with -1, K = the largest row, at least 1 — the rows of
    :func:`.heard.who_hears`, to the bit."""
    n = q.shape[0]
    count = np.zeros(n, np.int64)
    hears = np.zeros((cand_a.shape[0], 2), np.bool_)
    for p in range(cand_a.shape[0]):
        a, b = cand_a[p], cand_b[p]
        d = np.hypot(q[b, 0] - q[a, 0], q[b, 1] - q[a, 1])
        hears[p, 0], hears[p, 1] = d < R_hi[a], d < R_hi[b]
        count[a] += hears[p, 0]
        count[b] += hears[p, 1]
    width = max(1, count.max()) if n else 1
    index = np.full((n, width), -1, np.int64)
    fill = np.zeros(n, np.int64)
    for p in range(cand_a.shape[0]):
        a, b = cand_a[p], cand_b[p]
        if hears[p, 0]:
            index[a, fill[a]] = b
            fill[a] += 1
        if hears[p, 1]:
            index[b, fill[b]] = a
            fill[b] += 1
    for i in range(n):  # each row ascending (insertion sort: rows are short)
        for s in range(1, count[i]):
            x, t = index[i, s], s - 1
            while t >= 0 and index[i, t] > x:
                index[i, t + 1] = index[i, t]
                t -= 1
            index[i, t + 1] = x
    return index, count


@jit
def dense_pairs(q, r, kind):
    """:func:`close_pairs` over every pair in one compiled call, for small teams where a grid
    or a tree costs more: ``r`` (1, 1) per team (``kind`` 0), (1, N) per robot (1) or (N, N)
    per pair (2). ``np.hypot`` here is the C library's ``hypot``, numpy's to the bit."""
    n = q.shape[0]
    m = n * (n - 1) // 2
    pi = np.empty(m, np.intp)
    pj = np.empty(m, np.intp)
    pd = np.empty(m, np.float64)
    m = 0
    for i in range(n):
        for j in range(i + 1, n):
            d = np.hypot(q[i, 0] - q[j, 0], q[i, 1] - q[j, 1])
            if kind == 0:
                r_ij = r[0, 0]
            elif kind == 1:
                r_ij = max(r[0, i], r[0, j])
            else:
                r_ij = r[i, j]
            if d < r_ij:
                pi[m], pj[m], pd[m] = i, j, d
                m += 1
    return pi[:m].copy(), pj[:m].copy(), pd[:m].copy()


@jit
def _rows(n, i, j, i_to_j, j_to_i, pad, min_width):
    """:meth:`Pairs.rows` and :meth:`Pairs.directed_rows` in one compiled call: ``(index,
    count)``. Pairs ascending (i, then j) give each row its robots ascending when appended
    in pair order: row r gets the pairs ``(x, r)``, ``x < r``, before the pairs ``(r, y)``,
    each group in ascending order."""
    count = np.zeros(n, dtype=np.intp)
    for k in range(i.shape[0]):
        if i_to_j[k]:
            count[i[k]] += 1
        if j_to_i[k]:
            count[j[k]] += 1
    width = min_width
    for r in range(n):
        width = max(width, count[r])
    index = np.full((n, width), pad, dtype=np.intp)
    fill = np.zeros(n, dtype=np.intp)
    for k in range(i.shape[0]):
        a, b = i[k], j[k]
        if i_to_j[k]:
            index[a, fill[a]] = b
            fill[a] += 1
        if j_to_i[k]:
            index[b, fill[b]] = a
            fill[b] += 1
    return index, count
