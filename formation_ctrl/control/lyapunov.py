"""The Lyapunov function (44) of [Do2008] and its rate (48): the end-to-end check of the law.

Both need the true ``Theta``, ``Mbar`` and ``Dbar``, which the controller never knows;
they are arguments here, given by whoever evaluates the theory (a test, a recording).

By property 3 of (21), ``beta_ij`` is exactly 0 for ``|q_ij| >= b_ij``: the sum of (44)
runs over the pairs closer than that only (:func:`beta_support`, a KD-tree beyond a few
dozen robots), so (44) costs O(N log N), not the O(N^2) of :func:`beta_all_pairs` (kept as
the all-pairs reference form). The same pairs, as :func:`support_padded`, are the
neighbours the law's default ``|q_ij| < b_ij`` relation gives.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from scipy.spatial import cKDTree

from formation_ctrl.control.bump import PolynomialBump
from formation_ctrl.control.compiled.scalar import beta_sum_poly, quadratic_sum
from formation_ctrl.control.gains import Gains
from formation_ctrl.control.potential import beta_derivs
from formation_ctrl.jit import jit
from formation_ctrl.reference import ReferenceSample

if TYPE_CHECKING:
    from formation_ctrl.controllers.do2008 import TeamOutput


def _per_robot(x: np.ndarray, n: int, tail: tuple[int, ...]) -> np.ndarray:
    x = np.asarray(x, dtype=float)
    shape = (n, *tail)
    return x if x.shape == shape else np.broadcast_to(x, shape)


def beta_all_pairs(q: np.ndarray, gains: Gains) -> np.ndarray:
    """Eq. (22) of [Do2008] for every ordered pair: ``beta_ij`` (N, N), diagonal 0."""
    n = q.shape[0]
    d = q[:, None, :] - q[None, :, :]
    s = 0.5 * (d[..., 0] ** 2 + d[..., 1] ** 2)
    off = ~np.eye(n, dtype=bool)
    A = np.where(off, 0.5 * np.broadcast_to(gains.a_ij, (n, n)) ** 2, 0.5)
    B = np.where(off, 0.5 * np.broadcast_to(gains.b_ij, (n, n)) ** 2, 1.0)
    beta, *_ = beta_derivs(np.where(off, s, B), A, B, gains.bump_fn)
    return np.where(off, beta, 0.0)


_DENSE_MAX = 48
"""Teams up to this size find the pairs of :func:`beta_support` from the dense (N, N)
distances instead of a KD-tree (the same pairs; a tree does not pay for small teams)."""
_SEARCH_MARGIN = 1e-9
"""Relative margin on the KD-tree radius: pairs the tree's rounding might drop at
``r = max b_ij`` are kept, then decided exactly by ``dx*dx + dy*dy < b_ij**2``."""


def beta_support(
    q: np.ndarray, b_ij: float | np.ndarray, b_max: float | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Property 3 of eq. (21) of [Do2008]: the pairs ``i < j`` with ``|q_ij| < b_ij``,
    outside which ``beta_ij`` and its derivatives are exactly 0; ``(i, j)`` int arrays,
    ascending (i, then j).

    ``q`` (N, 2) [m]; ``b_ij`` scalar or (N, N) symmetric [m] (diagonal ignored);
    ``b_max``: the largest off-diagonal ``b_ij``, if the caller knows it. The test is
    ``dx*dx + dy*dy < b_ij**2`` on ``dx = x_i - x_j``, ``dy = y_i - y_j``, bit for bit the
    default neighbour relation of the law (``control.neighbours.sensing_neighbours``).
    """
    q = np.asarray(q, dtype=float)
    b = np.asarray(b_ij, dtype=float)
    n = q.shape[0]
    if n <= _DENSE_MAX or not np.all(np.isfinite(q)):  # a tree takes finite points only
        return _dense_support(q, np.broadcast_to(np.square(b), (n, n)))
    if b_max is None:
        b_max = largest_b(b_ij, n)
    ij = cKDTree(q).query_pairs(b_max * (1.0 + _SEARCH_MARGIN), output_type="ndarray")
    i, j = ij[:, 0], ij[:, 1]
    dx = q[i, 0] - q[j, 0]
    dy = q[i, 1] - q[j, 1]
    bb = b if b.ndim == 0 else b[i, j]
    keep = dx * dx + dy * dy < np.square(bb)
    i, j = i[keep], j[keep]
    order = np.lexsort((j, i))
    return i[order], j[order]


def largest_b(b_ij: float | np.ndarray, n: int) -> float:
    """The largest ``b_ij`` of a team of ``n`` (scalar, or (N, N) off the diagonal) [m]:
    the search radius of :func:`beta_support`."""
    b = np.asarray(b_ij, dtype=float)
    return float(b) if b.ndim == 0 else float(np.max(b[~np.eye(n, dtype=bool)]))


@jit
def _dense_support(q: np.ndarray, b2: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The dense path of :func:`beta_support` in one compiled call: the pairs ``i < j``
    (row by row, ascending) with ``dx*dx + dy*dy < b2[i, j]``, ``b2`` (N, N) = ``b_ij**2``."""
    n = q.shape[0]
    inside = np.zeros((n, n), dtype=np.bool_)
    count = 0
    for i in range(n):
        for j in range(i + 1, n):
            dx = q[i, 0] - q[j, 0]
            dy = q[i, 1] - q[j, 1]
            if dx * dx + dy * dy < b2[i, j]:
                inside[i, j] = True
                count += 1
    pi = np.empty(count, dtype=np.intp)
    pj = np.empty(count, dtype=np.intp)
    k = 0
    for i in range(n):
        for j in range(i + 1, n):
            if inside[i, j]:
                pi[k] = i
                pj[k] = j
                k += 1
    return pi, pj


@jit
def _padded_from_pairs(n: int, i: np.ndarray, j: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`support_padded` in one compiled call. Pairs ascending (i, then j) give each
    row its neighbours ascending when appended in pair order: row r gets the pairs
    ``(x, r)``, ``x < r``, before the pairs ``(r, y)``, each group in ascending order."""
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


def support_padded(n: int, pairs: tuple[np.ndarray, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """The pairs of :func:`beta_support` (``i < j``, ascending (i, then j), as it gives them)
    as the law's padded neighbours ``(idx, mask)`` (N, K): row i = the j with
    ``|q_ij| < b_ij`` ascending, as ``control.neighbours.padded_indices`` lays out
    ``sensing_neighbours`` (padding 0)."""
    i, j = pairs
    return _padded_from_pairs(n, np.asarray(i, dtype=np.intp), np.asarray(j, dtype=np.intp))


def beta_sum(
    q: np.ndarray, gains: Gains, pairs: tuple[np.ndarray, np.ndarray] | None = None
) -> float:
    """``sum_i beta_i / 2 = sum_{i<j} beta_ij`` of eq. (44) of [Do2008] (``beta_i`` of (20),
    ``beta_ij`` of (22) symmetric), over the pairs of :func:`beta_support` (given, or
    found here): the all-pairs sum of :func:`beta_all_pairs` to the rounding of the sum.
    With the polynomial bump the values come from the compiled scalar form
    (:func:`~formation_ctrl.control.compiled.scalar.beta_sum_poly`, beta only, one call; equal
    to the numpy form to a few units in the last place), else from :func:`beta_derivs`."""
    q = np.asarray(q, dtype=float)
    i, j = beta_support(q, gains.b_ij) if pairs is None else pairs
    a, b = gains.pair_ab(i, j)
    bump = gains.bump_fn
    if isinstance(bump, PolynomialBump):
        return float(beta_sum_poly(q, i, j, a, b, bump.p, bump.K, bump.binom))
    dx = q[i, 0] - q[j, 0]
    dy = q[i, 1] - q[j, 1]
    beta, *_ = beta_derivs(0.5 * (dx * dx + dy * dy), 0.5 * a**2, 0.5 * b**2, bump)
    return float(np.sum(beta))


def phi_II(
    pose: np.ndarray,
    vel: np.ndarray,
    theta_hat: np.ndarray,
    offsets: np.ndarray,
    ref: ReferenceSample,
    out: TeamOutput,
    gains: Gains,
    Theta: np.ndarray,
    M_bar: np.ndarray,
    pairs: tuple[np.ndarray, np.ndarray] | None = None,
    Gamma_inv: np.ndarray | None = None,
) -> float:
    """Eq. (44) of [Do2008] with (18), (19), (20), (36):

    ``phi_II = sum_i [ |q_i - q_id|^2/2 + beta_i/2 + phi_ie^2/2
    + varpi_ie^T Mbar_i varpi_ie / 2 + Theta_tilde_i^T Gamma_i^-1 Theta_tilde_i / 2 ]``,
    ``beta_i = sum_{j != i} beta_ij``, ``Theta_tilde_i = Theta_i - theta_hat_i``. ``out`` is
    :func:`~formation_ctrl.control.team.team_control` at the same state; ``Theta`` (8,) or
    (N, 8) and ``M_bar`` (2, 2) or (N, 2, 2) are the true parameters; ``pairs``:
    :func:`beta_support` of ``pose[:, :2]`` if the caller has it (the beta term sums over
    those pairs only, :func:`beta_sum`); ``Gamma_inv``: :func:`Gamma_inverse` of the
    gains, for a caller that evaluates (44) often (N 8 x 8 inverses otherwise).
    """
    n = pose.shape[0]
    e = pose[:, :2] - (ref.q_od + offsets)
    gamma = 0.5 * np.sum(e * e)
    beta = beta_sum(pose[:, :2], gains, pairs)
    heading = 0.5 * np.sum(out.phi_ie**2)
    varpi = np.stack([out.v_ie, out.w_ie], axis=-1)
    M = _per_robot(M_bar, n, (2, 2))
    kinetic = 0.5 * quadratic_sum(varpi, M)
    Theta_tilde = _per_robot(Theta, n, (8,)) - theta_hat
    if Gamma_inv is None:
        Gamma_inv = Gamma_inverse(gains, n)
    estimate = 0.5 * quadratic_sum(Theta_tilde, Gamma_inv)
    return float(gamma + beta + heading + kinetic + estimate)


def Gamma_inverse(gains: Gains, n: int) -> np.ndarray:
    """(N, 8, 8): Gamma_i^-1 of eq. (44) of [Do2008], per robot of a team of ``n``."""
    return np.linalg.inv(_per_robot(gains.Gamma, n, (8, 8)))


def phi_II_rate(out: TeamOutput, ref: ReferenceSample, gains: Gains, D_bar: np.ndarray) -> float:
    """Eq. (48) of [Do2008]: the rate of phi_II along the closed loop (<= 0),

    ``-k0 u_od^2 sum_i Omega_i . Psi(Omega_i) - sum_i k_i phi_ie^2
    - sum_i varpi_ie^T (Dbar_i + L_i) varpi_ie``; ``D_bar`` (2, 2) or (N, 2, 2) the true damping.
    """
    n = out.Omega.shape[0]
    varpi = np.stack([out.v_ie, out.w_ie], axis=-1)
    DL = _per_robot(D_bar, n, (2, 2)) + _per_robot(gains.L, n, (2, 2))
    k = _per_robot(gains.k, n, ())
    return float(
        -gains.k0 * ref.u_od**2 * np.sum(out.Omega * out.Psi)
        - np.sum(k * out.phi_ie**2)
        - np.einsum("ni,nij,nj->", varpi, DL, varpi)
    )
