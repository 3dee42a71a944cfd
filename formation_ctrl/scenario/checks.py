"""The conditions of [Do2008] a scenario must meet before it runs, each a ScenarioError.

Pairs are found by the package's one pair search,
:func:`formation_ctrl.sensing.pairs.close_pairs` (only pairs closer than the largest
threshold can fail), so the checks cost O(N log N) for large teams. Robot numbers in
messages are 0-based indices, as in YAML lists.
"""

from __future__ import annotations

import numpy as np

from formation_ctrl.scenario.errors import Loc, ScenarioError
from formation_ctrl.sensing.pairs import close_pairs


def _pair_max(pairs: np.ndarray) -> float:
    """The largest pair constant; a shared value (a broadcast view) is read once."""
    if not pairs.size:
        return 0.0
    return float(pairs[0, 0]) if pairs.strides == (0, 0) else float(pairs.max())


def _worst(values: np.ndarray) -> int:
    return int(np.argmin(values))


def check_radii(R_lo: np.ndarray, R_hi: np.ndarray, source: str) -> None:
    """Assumption 1.1 of [Do2008]: the sensing disc is larger than the safety disc,
    R_lo_i < R_hi_i (the pair form R_hi_i > R_lo_i + R_lo_j follows from (21)-(22))."""
    bad = np.flatnonzero(R_lo >= R_hi)
    if bad.size:
        i = int(bad[0])
        loc: Loc = ("team", "R_lo", i) if R_lo.size > 1 and np.ptp(R_lo) > 0 else ("team", "R_lo")
        raise ScenarioError(
            source,
            loc,
            f"R_lo = {R_lo[i]:g} m >= R_hi = {R_hi[i]:g} m for robot {i}",
            "Assumption 1.1 of [Do2008] needs R_lo < R_hi",
        )


def _pair_gaps(
    points: np.ndarray, R_lo: np.ndarray, pair: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None:
    """For every pair closer than the larger of 2 max R_lo and the largest ``pair`` value:
    ``(i, j, distance, R_lo_i + R_lo_j, pair_ij)``, or None if there is none."""
    radius = max(2.0 * float(R_lo.max()), _pair_max(pair))
    # close_pairs keeps hypot < r; a pair exactly at the threshold must be checked too
    pairs = close_pairs(points, np.nextafter(radius, np.inf))
    if not len(pairs.i):
        return None
    i, j = pairs.i, pairs.j
    return i, j, np.linalg.norm(points[i] - points[j], axis=1), R_lo[i] + R_lo[j], pair[i, j]


def check_initial_gaps(
    q0: np.ndarray, R_lo: np.ndarray, a_ij: np.ndarray, source: str, loc: Loc
) -> None:
    """Eq. (7) of [Do2008]: ||q_i(t0) - q_j(t0)|| - (R_lo_i + R_lo_j) >= eps_1 > 0 for i != j;
    and, for beta_ij of eq. (22) to be finite at t0, ||q_i(t0) - q_j(t0)|| > a_ij."""
    found = _pair_gaps(q0, R_lo, a_ij)
    if found is None:
        return
    i, j, dist, lo, a = found
    for margin, text, bound in (
        (dist - lo, "eq. (7) of [Do2008] needs more than R_lo_i + R_lo_j = {:.6g} m", lo),
        (dist - a, "beta_ij of eq. (22) is infinite there: needs more than a_ij = {:.6g} m", a),
    ):
        if np.any(margin <= 0.0):
            k = _worst(margin)
            raise ScenarioError(
                source,
                loc,
                f"robots {i[k]} and {j[k]} start {dist[k]:.6g} m apart",
                text.format(bound[k]),
            )


def check_offsets(
    offsets: np.ndarray, R_lo: np.ndarray, b_ij: np.ndarray, source: str, loc: Loc
) -> None:
    """Eq. (10) of [Do2008]: ||l_i - l_j|| - (R_lo_i + R_lo_j) >= eps_2 > 0 for i != j; and
    b_ij <= ||q_ijd|| = ||l_i - l_j|| (eq. 21-22)."""
    found = _pair_gaps(offsets, R_lo, b_ij)
    if found is None:
        return
    i, j, dist, lo, b = found
    if np.any(dist - lo <= 0.0):
        k = _worst(dist - lo)
        raise ScenarioError(
            source,
            loc,
            f"||l_{i[k]} - l_{j[k]}|| = {dist[k]:.6g} m",
            f"eq. (10) of [Do2008] needs more than R_lo_i + R_lo_j = {lo[k]:.6g} m",
        )
    if np.any(dist - b < 0.0):
        k = _worst(dist - b)
        raise ScenarioError(
            source,
            loc,
            f"||l_{i[k]} - l_{j[k]}|| = {dist[k]:.6g} m < b_ij = {b[k]:.6g} m",
            "eq. (21)-(22) of [Do2008] need b_ij <= ||q_ijd|| = ||l_i - l_j||",
        )


def check_pair_constants(
    a_ij: np.ndarray, b_ij: np.ndarray, R_lo: np.ndarray, R_hi: np.ndarray, source: str
) -> None:
    """Eq. (21)-(22) of [Do2008]: R_lo_i + R_lo_j <= a_ij < b_ij <= min(R_hi_i, R_hi_j) for
    every pair i != j (the bound b_ij <= ||q_ijd|| is checked with the offsets)."""
    n = R_lo.shape[0]
    if n < 2:
        return
    if a_ij.strides == (0, 0) and b_ij.strides == (0, 0):
        # One value for every pair: the binding pairs are the two largest R_lo and the
        # smallest R_hi (O(N), any team size).
        top = np.argsort(R_lo)[-2:]
        low = int(np.argmin(R_hi))
        other = 1 if low == 0 else 0
        ia, ja = np.array([top[1]]), np.array([top[0]])
        ib, jb = np.array([low]), np.array([other])
    else:  # an explicit or mixed-radii matrix: at most DENSE_PAIR_LIMIT robots
        ia, ja = np.triu_indices(n, k=1)
        ib, jb = ia, ja
    a, b = a_ij[ia, ja], b_ij[ib, jb]
    lo_sum = R_lo[ia] + R_lo[ja]
    hi_min = np.minimum(R_hi[ib], R_hi[jb])
    loc_a = ("gains", "a_ij")
    loc_b = ("gains", "b_ij")
    if np.any(a < lo_sum):
        k = _worst(a - lo_sum)
        raise ScenarioError(
            source,
            loc_a,
            f"a_ij = {a[k]:.6g} m for robots {ia[k]} and {ja[k]}",
            f"eq. (22) of [Do2008] needs a_ij >= R_lo_i + R_lo_j = {lo_sum[k]:.6g} m",
        )
    if np.any(b > hi_min):
        k = _worst(hi_min - b)
        raise ScenarioError(
            source,
            loc_b,
            f"b_ij = {b[k]:.6g} m for robots {ib[k]} and {jb[k]}",
            f"eq. (22) of [Do2008] needs b_ij <= min(R_hi_i, R_hi_j) = {hi_min[k]:.6g} m",
        )
    if np.any(a >= b):
        k = _worst(b - a)
        raise ScenarioError(
            source,
            loc_a,
            f"a_ij = {a[k]:.6g} m >= b_ij = {b[k]:.6g} m for robots {ia[k]} and {ja[k]}",
            "the bump of eq. (12)-(13) of [Do2008] needs a_ij < b_ij",
        )


def check_bump(bump: str, p: int | None, source: str) -> int | None:
    """Eq. (22) of [Do2008]: a p times differentiable bump with p >= 3 (Section V: p = 4,
    the default); the smooth bump of Lemma 1 takes no p. Returns the order (None: smooth)."""
    if bump == "smooth":
        if p is not None:
            raise ScenarioError(
                source,
                ("gains", "p"),
                f"found {p} with bump 'smooth'",
                "null: the smooth bump is C-infinity",
            )
        return None
    order = 4 if p is None else p
    if order < 3:
        raise ScenarioError(
            source,
            ("gains", "p"),
            f"found {order}",
            "eq. (22) of [Do2008] needs p >= 3 (beta''' is used)",
        )
    return order


def check_projection(lower: list[float], upper: list[float], source: str) -> None:
    """Projection bounds of theta_hat: a non-empty box, lower < upper entry by entry."""
    for i, (lo, hi) in enumerate(zip(lower, upper, strict=True)):
        if not lo < hi:
            raise ScenarioError(
                source,
                ("adaptation", "projection", "lower", i),
                f"{lo:g} >= upper {hi:g}",
                "lower < upper for every entry",
            )


def check_reference(u_od_min: float, u_od_max: float, horizon: float, source: str) -> None:
    """Condition (9) of [Do2008]: u_od > 0 and bounded (|u_od| < u_od_max) on [t0, t0 + horizon]."""
    if not (np.isfinite(u_od_min) and np.isfinite(u_od_max)):
        raise ScenarioError(
            source,
            ("reference",),
            f"u_od unbounded on [0, {horizon:g}] s",
            "condition (9) of [Do2008] needs a bounded u_od",
        )
    if u_od_min <= 0.0:
        raise ScenarioError(
            source,
            ("reference",),
            f"u_od reaches {u_od_min:.6g} m/s on [0, {horizon:g}] s",
            "condition (9) of [Do2008] needs u_od > 0 at all times (a regular, moving reference)",
        )


def check_k0(k0: float, rho_1: float, u_od_max: float, psi: str, source: str) -> None:
    """Condition (26) of [Do2008]: k0 < 1 / (2 rho_1 u_od_max)."""
    bound = 1.0 / (2.0 * rho_1 * u_od_max)
    if not k0 < bound:
        raise ScenarioError(
            source,
            ("gains", "k0"),
            f"found {k0:g}",
            f"condition (26) of [Do2008] needs k0 < 1/(2 rho_1 u_od_max) = {bound:.6g} s/m "
            f"(psi = {psi}, rho_1 = {rho_1:.6g}, u_od_max = {u_od_max:.6g} m/s)",
        )
