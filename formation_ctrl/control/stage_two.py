"""Step I.2 and Stage II of [Do2008] (eq. 34-46, derivation.md §4-§5).

What robot i computes after exchange 2 (its neighbours' ``alpha_v_j``, ``alpha_v_dot_j``
and ``c_j = phi_je g_j``): the virtual control ``alpha_w_i`` (38) and its total rate
(42, second line), the regressor ``Phi_i`` (43), the wheel torques and the update law (46).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from formation_ctrl.control.neighbours import (
    PaddedNeighbours,
    cross2,
    dot2,
    perp2,
    sum_neighbours,
    vec2,
)
from formation_ctrl.control.stage_one import D_Omega, D_u, PairTerms, StageOne
from formation_ctrl.control.trig import heading_trig
from formation_ctrl.reference import ReferenceSample


class StageOneHeard(NamedTuple):
    """Exchange 2 (derivation.md §6) in the padded layout: the neighbours' ``alpha_v`` (M, K)
    [m/s], ``alpha_v_dot`` (M, K) [m/s^2] and ``c = phi_je g_j`` (M, K, 2) [rad/m]."""

    alpha_v: np.ndarray
    alpha_v_dot: np.ndarray
    c: np.ndarray


class StageTwo(NamedTuple):
    """Robot i's Step-I.2 / Stage-II quantities (M robots).

    ``alpha_w, alpha_w_dot`` (M,) eq. (38) and (42) [rad/s, rad/s^2]; ``phi_ie_dot`` (M,);
    ``D_nu_alpha_phi`` (M,) the last term of (38), the rate of alpha_phi_i along nu [rad/s];
    ``varpi_ie`` (M, 2) ``[v_ie, w_ie]`` (eq. 15, 34); ``regressor`` (M, 2, 8) Phi_i (43);
    ``sigma`` (M, 2) the row vector of (46) that multiplies Delta2bar_i;
    ``tau`` (M, 2) wheel torques [N m]; ``theta_hat_dot`` (M, 8) eq. (46).
    """

    alpha_w: np.ndarray
    alpha_w_dot: np.ndarray
    phi_ie_dot: np.ndarray
    D_nu_alpha_phi: np.ndarray
    varpi_ie: np.ndarray
    regressor: np.ndarray
    sigma: np.ndarray
    tau: np.ndarray
    theta_hat_dot: np.ndarray


def W_and_rate(
    s1: StageOne,
    nu_i: np.ndarray,
    nu_ij: np.ndarray,
    nu_i_dot: np.ndarray,
    nu_ij_dot: np.ndarray,
    ref: ReferenceSample,
) -> tuple[np.ndarray, np.ndarray]:
    """``W = D_nu Omega_i`` and its total rate ``W_dot`` (derivation.md §4), each (M, 2).

    ``W_dot = nu_i_dot - q_od_ddot + sum_j [beta''' (q.vartheta)(q.nu) q + beta'' ((vartheta.nu
    + q.nu_dot) q + (q.nu) vartheta + (q.vartheta) nu) + beta' nu_dot]`` (pair differences).
    """
    pairs: PairTerms = s1.pairs
    q, th = pairs.q_ij, s1.vartheta_ij
    W = D_Omega(nu_i, nu_ij, pairs, ref.q_od_dot)
    qv, qn = dot2(q, th), dot2(q, nu_ij)
    vn, qnd = dot2(th, nu_ij), dot2(q, nu_ij_dot)
    terms = (
        (pairs.beta3 * qv * qn)[..., None] * q
        + pairs.beta2[..., None]
        * ((vn + qnd)[..., None] * q + qn[..., None] * th + qv[..., None] * nu_ij)
        + pairs.beta1[..., None] * nu_ij_dot
    )
    return W, nu_i_dot - ref.q_od_ddot + sum_neighbours(terms)


def regressor(
    v: np.ndarray,
    w: np.ndarray,
    alpha_v: np.ndarray,
    alpha_w: np.ndarray,
    alpha_v_dot: np.ndarray,
    alpha_w_dot: np.ndarray,
) -> np.ndarray:
    """Eq. (43) of [Do2008] as derived from (41) (derivation.md §5): Phi_i (M, 2, 8).

    ``Phi_i = [[w^2, -alpha_v, -alpha_w, -alpha_v_dot, 0, 0, 0, 0],
    [0, 0, 0, 0, -v w, -alpha_v, -alpha_w, -alpha_w_dot]]``, so that
    ``Phi_i Theta_i = -Cbar(w) varpi - Dbar alpha - Mbar alpha_dot``.
    """
    Phi = np.zeros((*v.shape, 2, 8))
    Phi[:, 0, 0] = w * w
    Phi[:, 0, 1] = -alpha_v
    Phi[:, 0, 2] = -alpha_w
    Phi[:, 0, 3] = -alpha_v_dot
    Phi[:, 1, 4] = -v * w
    Phi[:, 1, 5] = -alpha_v
    Phi[:, 1, 6] = -alpha_w
    Phi[:, 1, 7] = -alpha_w_dot
    return Phi


def sigma_row(s1: StageOne, c_j: np.ndarray) -> np.ndarray:
    """The bracket of eq. (46) of [Do2008] (derivation.md §5), (M, 2):

    ``sigma_i = Omega_i - phi_ie g_i - sum_j (phi_ie g_i - phi_je g_j) M_ij``,
    ``M_ij = beta'_ij I + beta''_ij q_ij q_ij^T`` (symmetric, so ``M_ji = M_ij``).
    """
    pairs = s1.pairs
    x = s1.c[:, None, :] - c_j
    xM = pairs.beta1[..., None] * x + (pairs.beta2 * dot2(x, pairs.q_ij))[..., None] * pairs.q_ij
    return s1.Omega - s1.c - sum_neighbours(xM)


def U_rate(
    s1: StageOne, W: np.ndarray, W_dot: np.ndarray, ref: ReferenceSample, k0: float
) -> np.ndarray:
    """The total rate of ``U = D_nu u_i`` (derivation.md §4, in eq. 42's second line),
    (M, 2) [m/s^3]: ``U_dot = -k0 [2 (u_od_dot^2 + u_od u_od_ddot) Psi + 2 u_od u_od_dot
    Psi' (Omega_dot + W) + u_od^2 Psi'' Omega_dot W + u_od^2 Psi' W_dot] + q_od_dddot``."""
    u_od, u_od_dot, u_od_ddot = ref.u_od, ref.u_od_dot, ref.u_od_ddot
    Od = s1.Omega_dot
    return (
        -k0
        * (
            2.0 * (u_od_dot * u_od_dot + u_od * u_od_ddot) * s1.Psi
            + 2.0 * u_od * u_od_dot * s1.Psi1 * (Od + W)
            + u_od * u_od * s1.Psi2 * Od * W
            + u_od * u_od * s1.Psi1 * W_dot
        )
        + ref.q_od_dddot
    )


class HeadingTerms(NamedTuple):
    """What eq. (38) and its rate share (derivation.md §3): ``e_a``, ``e_ap`` (M, 2) the
    unit vectors along and across alpha_phi_i; ``s, c, s_1, c_1`` (M,) the functions of
    :func:`.trig.heading_trig` at phi_ie; ``Om_a``, ``Om_ap`` (M,) Omega_i along them."""

    e_a: np.ndarray
    e_ap: np.ndarray
    s: np.ndarray
    c: np.ndarray
    s_1: np.ndarray
    c_1: np.ndarray
    Om_a: np.ndarray
    Om_ap: np.ndarray


def heading_terms(s1: StageOne) -> HeadingTerms:
    """``Omega_i . delta_1i / phi_ie = alpha_v [c Omega.e_a + s Omega.e_a_perp]``'s parts
    (eq. 17, 37; derivation.md §3), never dividing by phi_ie."""
    e_a = vec2(np.cos(s1.alpha_phi), np.sin(s1.alpha_phi))
    e_ap = perp2(e_a)
    s, c, s_1, c_1 = heading_trig(s1.phi_ie)
    return HeadingTerms(e_a, e_ap, s, c, s_1, c_1, dot2(s1.Omega, e_a), dot2(s1.Omega, e_ap))


def alpha_w_i(
    s1: StageOne, h: HeadingTerms, k: np.ndarray, D_nu_alpha_phi: np.ndarray
) -> np.ndarray:
    """Eq. (38) of [Do2008] (derivation.md §4): ``alpha_w_i = -k_i phi_ie - alpha_v_i
    [c Omega_i.e_a + s Omega_i.e_a_perp] + D_nu alpha_phi_i`` [rad/s], (M,)."""
    F = s1.alpha_v * (h.c * h.Om_a + h.s * h.Om_ap)
    return -k * s1.phi_ie - F + D_nu_alpha_phi


def alpha_w_rate(
    s1: StageOne,
    h: HeadingTerms,
    k: np.ndarray,
    phi_ie_dot: np.ndarray,
    U: np.ndarray,
    U_dot: np.ndarray,
) -> np.ndarray:
    """Eq. (42) of [Do2008], second line (derivation.md §4): ``alpha_w_dot_i = -k_i
    phi_ie_dot - F_dot + A_dot`` [rad/s^2], (M,), the total rate of (38) along the true
    motion, with ``A = D_nu alpha_phi_i = (u x U)/|u|^2`` and ``F = alpha_v [c Omega.e_a +
    s Omega.e_a_perp]``; ``U = D_nu u_i`` and its rate ``U_dot`` (:func:`U_rate`)."""
    u, u_dot, u_sq = s1.u, s1.u_dot, s1.u_sq
    alpha_v, alpha_v_dot, Od = s1.alpha_v, s1.alpha_v_dot, s1.Omega_dot
    uxU = cross2(u, U)
    A_dot = (cross2(u_dot, U) + cross2(u, U_dot)) / u_sq - 2.0 * uxU * dot2(u, u_dot) / (
        u_sq * u_sq
    )
    F_dot = alpha_v_dot * (h.c * h.Om_a + h.s * h.Om_ap) + alpha_v * (
        (h.c_1 * h.Om_a + h.s_1 * h.Om_ap) * phi_ie_dot
        + h.c * dot2(Od, h.e_a)
        + h.s * dot2(Od, h.e_ap)
        + (h.c * h.Om_ap - h.s * h.Om_a) * s1.alpha_phi_dot
    )
    return -k * phi_ie_dot - F_dot + A_dot


def torques(
    varpi_ie: np.ndarray,
    Phi: np.ndarray,
    theta_hat: np.ndarray,
    sigma: np.ndarray,
    s1: StageOne,
    L: np.ndarray,
    r: np.ndarray,
    b: np.ndarray,
) -> np.ndarray:
    """Eq. (46) of [Do2008], the torque (derivation.md §5): ``tau_i = B_w (-L_i varpi_ie -
    Phi_i theta_hat_i - [sigma_i . Delta2bar_i, phi_ie])`` [N m], (M, 2) (right, left),
    ``B_w = Bbar^-1 = (1/r) [[1, b], [1, -b]]``, ``Delta2bar_i = [cos phi_i, sin phi_i]``."""
    x = (
        -(L @ varpi_ie[..., None])[..., 0]
        - (Phi @ theta_hat[..., None])[..., 0]
        - vec2(dot2(sigma, s1.heading), s1.phi_ie)
    )
    return vec2((x[:, 0] + b * x[:, 1]) / r, (x[:, 0] - b * x[:, 1]) / r)


def update_law(Gamma: np.ndarray, Phi: np.ndarray, varpi_ie: np.ndarray) -> np.ndarray:
    """Eq. (46) of [Do2008], the update law (derivation.md §5): ``theta_hat_dot_i =
    Gamma_i Phi_i^T varpi_ie``, (M, n)."""
    Phi_T_varpi = (np.swapaxes(Phi, -1, -2) @ varpi_ie[..., None])[..., 0]
    return (Gamma @ Phi_T_varpi[..., None])[..., 0]


def stage_two(
    s1: StageOne,
    vel: np.ndarray,
    nb: PaddedNeighbours,
    heard: StageOneHeard,
    theta_hat: np.ndarray,
    ref: ReferenceSample,
    k0: float,
    k: np.ndarray,
    L: np.ndarray,
    Gamma: np.ndarray,
    r: np.ndarray,
    b: np.ndarray,
) -> StageTwo:
    """Eq. (38), (42), (43) and (46) of [Do2008] for M robots (derivation.md §4-§5).

    ``vel`` (M, 2) [v, w]; ``nb`` exchange 1 and ``heard`` exchange 2 in the padded
    layout; ``theta_hat`` (M, 8); ``k`` (M,), ``L`` (M, 2, 2), ``Gamma`` (M, 8, 8); ``r, b``
    (M,) wheel radius and half axle [m]. ``nu_k = [cos phi_k, sin phi_k] alpha_v_k``.
    """
    v, w = vel[:, 0], vel[:, 1]
    alpha_v, alpha_v_dot = s1.alpha_v, s1.alpha_v_dot
    h_i, h_j = s1.heading, s1.heading_j
    # nu and its total rate, own and neighbours' (derivation.md §4)
    nu_i = h_i * alpha_v[:, None]
    nu_ij = nu_i[:, None, :] - h_j * heard.alpha_v[..., None]
    nu_i_dot = perp2(h_i) * (w * alpha_v)[:, None] + h_i * alpha_v_dot[:, None]
    nu_j_dot = perp2(h_j) * (nb.w * heard.alpha_v)[..., None] + h_j * heard.alpha_v_dot[..., None]
    nu_ij_dot = nu_i_dot[:, None, :] - nu_j_dot
    W, W_dot = W_and_rate(s1, nu_i, nu_ij, nu_i_dot, nu_ij_dot, ref)
    U = D_u(W, s1.Psi, s1.Psi1, ref, k0)
    A_nu = cross2(s1.u, U) / s1.u_sq  # D_nu alpha_phi_i = (u x U)/|u|^2, the last term of (38)
    h = heading_terms(s1)
    alpha_w = alpha_w_i(s1, h, k, A_nu)
    phi_ie_dot = w - s1.alpha_phi_dot
    alpha_w_dot = alpha_w_rate(s1, h, k, phi_ie_dot, U, U_rate(s1, W, W_dot, ref, k0))
    Phi = regressor(v, w, alpha_v, alpha_w, alpha_v_dot, alpha_w_dot)
    varpi_ie = vec2(v - alpha_v, w - alpha_w)  # eq. (15), (34)
    sigma = sigma_row(s1, heard.c)
    return StageTwo(
        alpha_w=alpha_w,
        alpha_w_dot=alpha_w_dot,
        phi_ie_dot=phi_ie_dot,
        D_nu_alpha_phi=A_nu,
        varpi_ie=varpi_ie,
        regressor=Phi,
        sigma=sigma,
        tau=torques(varpi_ie, Phi, theta_hat, sigma, s1, L, r, b),
        theta_hat_dot=update_law(Gamma, Phi, varpi_ie),
    )
