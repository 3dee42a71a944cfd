"""The Lyapunov function (44) of [Do2008] and its rate (48): the end-to-end check of the law.

Both need the true ``Theta``, ``Mbar`` and ``Dbar``, which the controller never knows;
they are arguments here, given by whoever evaluates the theory (a test, a recording).

By property 3 of (21), ``beta_ij`` is exactly 0 for ``|q_ij| >= b_ij``: the sum of (44)
runs over the pairs closer than that only (the one pair search,
:func:`formation_ctrl.sensing.pairs.close_pairs` with radius ``b_ij``), so (44) costs
O(N log N), not the O(N^2) of the sum over every pair. The same pairs, as
:meth:`~formation_ctrl.sensing.pairs.Pairs.rows`, are the neighbours the law's default
``|q_ij| < b_ij`` relation gives.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from formation_ctrl.control.bump import PolynomialBump
from formation_ctrl.control.compiled.scalar import beta_sum_poly, quadratic_sum
from formation_ctrl.control.gains import Gains
from formation_ctrl.control.potential import beta_derivs
from formation_ctrl.reference import ReferenceSample
from formation_ctrl.sensing.pairs import close_pairs

if TYPE_CHECKING:
    from formation_ctrl.controllers.do2008 import TeamOutput


class TrackingErrors(NamedTuple):
    """What (44) takes of the law's output at a state: ``phi_ie`` (N,) [rad] of eq. (15)
    and ``v_ie``, ``w_ie`` (N,) [m/s, rad/s] of eq. (34) — the fields of that name of a
    :class:`~formation_ctrl.controllers.do2008.TeamOutput`, for a caller that has them
    without one (the compiled ticks, :mod:`formation_ctrl.runner.fast_tick`)."""

    phi_ie: np.ndarray
    v_ie: np.ndarray
    w_ie: np.ndarray


def _per_robot(x: np.ndarray, n: int, tail: tuple[int, ...]) -> np.ndarray:
    x = np.asarray(x, dtype=float)
    shape = (n, *tail)
    return x if x.shape == shape else np.broadcast_to(x, shape)


def beta_sum(
    q: np.ndarray, gains: Gains, pairs: tuple[np.ndarray, np.ndarray] | None = None
) -> float:
    """``sum_i beta_i / 2 = sum_{i<j} beta_ij`` of eq. (44) of [Do2008] (``beta_i`` of (20),
    ``beta_ij`` of (22) symmetric), over the pairs closer than ``b_ij`` (given, or found
    here by :func:`~formation_ctrl.sensing.pairs.close_pairs`): the sum over every pair to
    the rounding of the sum. With the polynomial bump the values come from the compiled
    scalar form (:func:`~formation_ctrl.control.compiled.scalar.beta_sum_poly`, beta only,
    one call; equal to the numpy form to a few units in the last place), else from
    :func:`beta_derivs`."""
    q = np.asarray(q, dtype=float)
    if pairs is None:
        found = close_pairs(q, gains.b_ij)
        pairs = found.i, found.j
    i, j = pairs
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
    out: TeamOutput | TrackingErrors,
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
    :func:`~formation_ctrl.control.team.team_control` at the same state (or its
    :class:`TrackingErrors`, all that is read of it); ``Theta`` (8,) or
    (N, 8) and ``M_bar`` (2, 2) or (N, 2, 2) are the true parameters; ``pairs``:
    the pairs ``(i, j)`` of :func:`~formation_ctrl.sensing.pairs.close_pairs` of
    ``pose[:, :2]`` at radius ``b_ij``, if the caller has them (the beta term sums over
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
