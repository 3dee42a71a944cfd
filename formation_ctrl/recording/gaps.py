"""Pairwise safety gaps of a team, as plotted in Fig. 4(d)-(e) of [Do2008]."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from formation_ctrl.jit import jit
from formation_ctrl.sensing.pairs import SEARCH_MARGIN, close_pairs, nearest


@dataclass(frozen=True)
class TeamGaps:
    """Distances and safety gaps of one team snapshot.

    ``distances`` (N, N): ||q_i - q_j|| [m] (zero diagonal); ``min_gap``: the smallest
    gap ||q_ij|| - (R_lo_i + R_lo_j) over pairs i < j [m], negative when two safety discs
    overlap; ``min_gap_pair``: that pair (i, j); ``log10_gap_all``: log10 of Gap_all, nan
    when any gap is <= 0; ``negative_gaps``: the number of pairs with a negative gap.
    From :func:`close_gaps`, ``distances`` is a :class:`ClosePairs` instead of (N, N).
    """

    distances: np.ndarray | ClosePairs
    min_gap: float
    min_gap_pair: tuple[int, int]
    log10_gap_all: float
    negative_gaps: int


@dataclass(frozen=True)
class PairIndex:
    """The pairs i < j of a team in ``np.triu_indices`` order and their safety reach
    R_lo_i + R_lo_j [m]: what :func:`team_gaps` needs besides the positions, built once
    per run (:func:`pair_index`)."""

    i: np.ndarray
    j: np.ndarray
    reach: np.ndarray


@dataclass(frozen=True)
class ClosePairs:
    """The pairs i < j of a team (ascending (i, j)) closer than a radius that holds every
    pair with a negative gap and the pair of the min gap, with ``distances`` (K,)
    ||q_i - q_j|| [m] computed as in :func:`distance_matrix` (bit for bit)."""

    i: np.ndarray
    j: np.ndarray
    distances: np.ndarray


def distance_matrix(q: np.ndarray, rows: np.ndarray | None = None) -> np.ndarray:
    """(N, N) ||q_i - q_j|| [m] of positions ``q`` (N, 2) [m], zero diagonal; only the
    rows i in ``rows`` ((K, N), the same numbers) if given."""
    q = np.asarray(q, dtype=float)
    q_i = q if rows is None else q[rows]
    dx = q_i[:, None, 0] - q[None, :, 0]
    dy = q_i[:, None, 1] - q[None, :, 1]
    return np.sqrt(dx * dx + dy * dy)  # no (N, N, 2) temporary: ≈ 4x cheaper at N = 1000


@jit
def _dense_gaps(q: np.ndarray, iu: np.ndarray, ju: np.ndarray, reach: np.ndarray):
    """The dense path of :func:`team_gaps` in one compiled call: ``(distances, gaps, k,
    negative)`` = :func:`distance_matrix` of ``q`` (every entry by its formula, bit for
    bit: a non-finite position gives its NaN/inf diagonal too), the pair gaps
    ``distances[iu, ju] - reach``, ``k`` = ``np.argmin(gaps)`` (the first NaN if any, else
    the first minimum) and the number of negative gaps."""
    n = q.shape[0]
    distances = np.empty((n, n))
    for i in range(n):
        for j in range(n):
            dx = q[i, 0] - q[j, 0]
            dy = q[i, 1] - q[j, 1]
            distances[i, j] = np.sqrt(dx * dx + dy * dy)
    m = iu.shape[0]
    gaps = np.empty(m)
    k = 0
    negative = 0
    for p in range(m):
        g = distances[iu[p], ju[p]] - reach[p]
        gaps[p] = g
        if g < 0.0:
            negative += 1
        if not np.isnan(gaps[k]) and (np.isnan(g) or g < gaps[k]):
            k = p
    return distances, gaps, k, negative


def pair_index(R_lo: np.ndarray) -> PairIndex:
    """The :class:`PairIndex` of a team with safety radii ``R_lo`` (N,) [m], N >= 2."""
    R_lo = np.asarray(R_lo, dtype=float)
    n = R_lo.shape[0]
    if n < 2:
        raise ValueError(f"team_gaps needs at least 2 robots, got {n}")
    iu, ju = np.triu_indices(n, k=1)
    return PairIndex(i=iu, j=ju, reach=R_lo[iu] + R_lo[ju])


def team_gaps(
    q: np.ndarray,
    R_lo: np.ndarray,
    pairs: PairIndex | None = None,
    with_product: bool = True,
    dense: bool = True,
) -> TeamGaps:
    """Fig. 4(e) of [Do2008]: Gap_all = prod_{i<j} (||q_ij|| - (R_lo_i + R_lo_j))  [m^(N(N-1)/2)].

    The paper writes the product over (i, j), i != j, which takes every pair twice and so
    equals the square of this one (twice its log10) and can never be negative; over i < j,
    as here, an odd number of overlapping pairs makes it negative (log10: nan) and
    ``negative_gaps`` counts them. The product is formed as a sum of log10 so that it
    neither overflows nor underflows for large teams. ``q`` is (N, 2) positions of P0 [m],
    ``R_lo`` (N,) safety radii [m]; ``pairs``: :func:`pair_index` of ``R_lo``, to skip
    rebuilding it at every call; ``with_product=False`` skips Gap_all (``log10_gap_all`` nan),
    its N(N-1)/2 logarithms being most of the cost, for ticks that are not recorded.
    The dense path is one compiled call (:func:`_dense_gaps`, bit for bit the numpy
    forms; N = 10 without Gap_all: 7 µs, 24 µs in numpy). ``dense=False``: ``distances``
    is the :class:`ClosePairs` of every pair i < j instead of the (N, N), formed pair by
    pair with :func:`distance_matrix`'s formula (the same numbers; no N^2 matrix for the
    recorder to index: it computes the rows it records). Needs N >= 2.
    """
    q = np.asarray(q, dtype=float)
    if pairs is None:
        pairs = pair_index(R_lo)
    iu, ju = pairs.i, pairs.j
    if dense:  # one compiled call: the numbers of distance_matrix, argmin, count_nonzero
        distances, gaps, k, negative = _dense_gaps(q, iu, ju, pairs.reach)
    else:
        x, y = q[:, 0], q[:, 1]
        rows = np.arange(x.size - 1, -1, -1)  # pair (i, j) of row i for j > i: x_i repeated
        dx = np.repeat(x, rows)
        dx -= x[ju]
        dx *= dx
        dy = np.repeat(y, rows)
        dy -= y[ju]
        dy *= dy
        dx += dy
        pair_distances = np.sqrt(dx, out=dx)
        distances = ClosePairs(i=iu, j=ju, distances=pair_distances)
        gaps = pair_distances - pairs.reach
        k = int(np.argmin(gaps))
        negative = int(np.count_nonzero(gaps < 0.0))
    if with_product and gaps[k] > 0.0:  # all gaps positive (argmin picks a nan if any)
        log10_gap_all = float(np.sum(np.log10(gaps)))
    else:
        log10_gap_all = float("nan")
    return TeamGaps(
        distances=distances,
        min_gap=float(gaps[k]),
        min_gap_pair=(int(iu[k]), int(ju[k])),
        log10_gap_all=log10_gap_all,
        negative_gaps=int(negative),
    )


def close_gaps(q: np.ndarray, R_lo: np.ndarray) -> TeamGaps:
    """What :func:`team_gaps` gives without Gap_all (``log10_gap_all`` nan), in O(N log N)
    instead of O(N^2): the same ``min_gap``, ``min_gap_pair`` (ties to the first pair in
    ``np.triu_indices`` order) and ``negative_gaps``, from the pairs closer than
    r = max(g, 0) + 2 max R_lo only (``distances`` a :class:`ClosePairs`), where g is the gap
    of some robot to its nearest neighbour: any pair whose gap is <= g or negative is closer
    than r. ``q`` (N, 2) [m] must be finite (else use :func:`team_gaps`), N >= 2.
    """
    q = np.asarray(q, dtype=float)
    R_lo = np.asarray(R_lo, dtype=float)
    if q.shape[0] < 2:
        raise ValueError(f"close_gaps needs at least 2 robots, got {q.shape[0]}")
    d_nn, k_nn = nearest(q)
    g = float(np.min(d_nn - R_lo - R_lo[k_nn]))
    # r is rounded arithmetic: widened by the search's margin, it holds every pair whose
    # gap (computed in _pair_gaps' own formula) is <= g
    r = (max(g, 0.0) + 2.0 * float(np.max(R_lo))) * (1.0 + SEARCH_MARGIN)
    pairs = close_pairs(q, r)
    return _pair_gaps(q, R_lo, pairs.i, pairs.j)


def covered_gaps(
    q: np.ndarray, R_lo: np.ndarray, i: np.ndarray, j: np.ndarray, covered: float
) -> TeamGaps | None:
    """:func:`close_gaps` from candidate pairs found elsewhere (the sensing relation): the
    same ``min_gap``, ``min_gap_pair`` and ``negative_gaps``, bit for bit, with no search.

    ``i``, ``j`` (K,): pairs i < j, ascending, holding every pair closer than ``covered``
    [m]. A pair left out is at least ``covered`` apart, so its gap is at least
    ``covered - 2 max R_lo``: when the smallest candidate gap is below that bound (and
    ``covered >= 2 max R_lo``, so that every overlapping pair is a candidate) it is the
    team's min gap, with all its ties, and the result is exact; otherwise None (use
    :func:`close_gaps`). ``q`` (N, 2) [m] must be finite.
    """
    if i.size == 0:
        return None
    R_lo = np.asarray(R_lo, dtype=float)
    bound = covered - 2.0 * float(np.max(R_lo))
    if bound < 0.0:
        return None
    gaps = _pair_gaps(q, R_lo, i, j)
    return gaps if gaps.min_gap < bound else None


def _pair_gaps(q: np.ndarray, R_lo: np.ndarray, i: np.ndarray, j: np.ndarray) -> TeamGaps:
    """The gaps of the pairs ``(i, j)`` (K,) only, i < j ascending, K >= 1: a
    :class:`TeamGaps` without Gap_all whose ``distances`` is their :class:`ClosePairs`
    (:func:`distance_matrix`'s formula), the min gap the first smallest in pair order."""
    dx = q[i, 0] - q[j, 0]
    dy = q[i, 1] - q[j, 1]
    distances = np.sqrt(dx * dx + dy * dy)
    gaps = distances - (R_lo[i] + R_lo[j])
    k = int(np.argmin(gaps))
    return TeamGaps(
        distances=ClosePairs(i=i, j=j, distances=distances),
        min_gap=float(gaps[k]),
        min_gap_pair=(int(i[k]), int(j[k])),
        log10_gap_all=float("nan"),
        negative_gaps=int(np.count_nonzero(gaps < 0.0)),
    )
