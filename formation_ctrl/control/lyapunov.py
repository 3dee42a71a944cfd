"""The Lyapunov function (44) of [Do2008] and its rate (48): the end-to-end check of the law.

Both need the true ``Theta``, ``Mbar`` and ``Dbar``, which the controller never knows;
they are arguments here, given by whoever evaluates the theory (a test, a recording).
"""

from __future__ import annotations

import numpy as np

from formation_ctrl.control.gains import Gains
from formation_ctrl.control.potential import beta_derivs
from formation_ctrl.control.team import TeamOutput
from formation_ctrl.reference import ReferenceSample


def _per_robot(x: np.ndarray, n: int, tail: tuple[int, ...]) -> np.ndarray:
    return np.broadcast_to(np.asarray(x, dtype=float), (n, *tail))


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
) -> float:
    """Eq. (44) of [Do2008] with (18), (19), (20), (36):

    ``phi_II = sum_i [ |q_i - q_id|^2/2 + beta_i/2 + phi_ie^2/2
    + varpi_ie^T Mbar_i varpi_ie / 2 + Theta_tilde_i^T Gamma_i^-1 Theta_tilde_i / 2 ]``,
    ``beta_i = sum_{j != i} beta_ij``, ``Theta_tilde_i = Theta_i - theta_hat_i``. ``out`` is
    :func:`~formation_ctrl.control.team.team_control` at the same state; ``Theta`` (8,) or
    (N, 8) and ``M_bar`` (2, 2) or (N, 2, 2) are the true parameters.
    """
    n = pose.shape[0]
    e = pose[:, :2] - (ref.q_od + offsets)
    gamma = 0.5 * np.sum(e * e)
    beta = 0.5 * np.sum(beta_all_pairs(pose[:, :2], gains))
    heading = 0.5 * np.sum(out.phi_e**2)
    varpi = np.stack([out.v_ie, out.w_ie], axis=-1)
    M = _per_robot(M_bar, n, (2, 2))
    kinetic = 0.5 * np.einsum("ni,nij,nj->", varpi, M, varpi)
    Theta_tilde = _per_robot(Theta, n, (8,)) - theta_hat
    Gamma_inv = np.linalg.inv(_per_robot(gains.Gamma, n, (8, 8)))
    estimate = 0.5 * np.einsum("ni,nij,nj->", Theta_tilde, Gamma_inv, Theta_tilde)
    return float(gamma + beta + heading + kinetic + estimate)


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
        - np.sum(k * out.phi_e**2)
        - np.einsum("ni,nij,nj->", varpi, DL, varpi)
    )
