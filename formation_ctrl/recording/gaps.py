"""Pairwise safety gaps of a team, as plotted in Fig. 4(d)-(e) of [Do2008]."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class TeamGaps:
    """Distances and safety gaps of one team snapshot.

    ``distances`` (N, N): ||q_i - q_j|| [m] (zero diagonal); ``min_gap``: the smallest
    gap ||q_ij|| - (R_lo_i + R_lo_j) over pairs i < j [m], negative when two safety discs
    overlap; ``min_gap_pair``: that pair (i, j); ``log10_gap_all``: log10 of Gap_all, nan
    when any gap is <= 0; ``negative_gaps``: the number of pairs with a negative gap.
    """

    distances: np.ndarray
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


def pair_index(R_lo: np.ndarray) -> PairIndex:
    """The :class:`PairIndex` of a team with safety radii ``R_lo`` (N,) [m], N >= 2."""
    R_lo = np.asarray(R_lo, dtype=float)
    n = R_lo.shape[0]
    if n < 2:
        raise ValueError(f"team_gaps needs at least 2 robots, got {n}")
    iu, ju = np.triu_indices(n, k=1)
    return PairIndex(i=iu, j=ju, reach=R_lo[iu] + R_lo[ju])


def team_gaps(
    q: np.ndarray, R_lo: np.ndarray, pairs: PairIndex | None = None, with_product: bool = True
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
    Needs N >= 2.
    """
    q = np.asarray(q, dtype=float)
    if pairs is None:
        pairs = pair_index(R_lo)
    iu, ju = pairs.i, pairs.j
    dx = q[:, None, 0] - q[None, :, 0]
    dy = q[:, None, 1] - q[None, :, 1]
    distances = np.sqrt(dx * dx + dy * dy)  # no (N, N, 2) temporary: ≈ 4x cheaper at N = 1000
    gaps = distances[iu, ju] - pairs.reach
    k = int(np.argmin(gaps))
    if with_product and gaps[k] > 0.0:  # all gaps positive (argmin picks a nan if any)
        log10_gap_all = float(np.sum(np.log10(gaps)))
    else:
        log10_gap_all = float("nan")
    return TeamGaps(
        distances=distances,
        min_gap=float(gaps[k]),
        min_gap_pair=(int(iu[k]), int(ju[k])),
        log10_gap_all=log10_gap_all,
        negative_gaps=int(np.count_nonzero(gaps < 0.0)),
    )
