"""Stage I of [Do2008] (eq. 15-42, derivation.md §3-§4): virtual controls and their rates.

Robot quantities have the robot on axis 0 (M robots), neighbour quantities the padded
(M, K) layout of :mod:`formation_ctrl.control.neighbours`. Everything here is what robot i
can compute from exchange 1 (its own and its neighbours' state) and the reference.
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
from formation_ctrl.control.potential import beta_derivs
from formation_ctrl.reference import ReferenceSample


class PairTerms(NamedTuple):
    """``q_ij = q_i - q_j`` (M, K, 2) [m] and ``beta'_ij, beta''_ij, beta'''_ij`` (M, K).

    Primes are d/ds with ``s = |q_ij|^2 / 2`` (eq. 21-22); masked slots hold exact zeros.
    """

    q_ij: np.ndarray
    beta1: np.ndarray
    beta2: np.ndarray
    beta3: np.ndarray


def pair_terms(q: np.ndarray, nb: PaddedNeighbours, bump: object) -> PairTerms:
    """Eq. (21)-(22) of [Do2008]: derivatives of beta_ij(|q_ij|^2/2, a_ij^2/2, b_ij^2/2)."""
    q_ij = q[:, None, :] - nb.q
    if not nb.mask.any():  # nobody heard: every beta term is exactly 0 (property 3)
        zeros = np.zeros(nb.mask.shape)
        return PairTerms(q_ij=q_ij, beta1=zeros, beta2=zeros, beta3=zeros)
    s = 0.5 * dot2(q_ij, q_ij)
    A, B = 0.5 * nb.a * nb.a, 0.5 * nb.b * nb.b
    if not nb.mask.all():
        # padded slots: a valid band (A, B) = (0.5, 1) and s = B, where the beta's are
        # exactly 0 (property 3), whatever the slot's arbitrary contents
        A = np.where(nb.mask, A, 0.5)
        B = np.where(nb.mask, B, 1.0)
        s = np.where(nb.mask, s, B)
    _, beta1, beta2, beta3 = beta_derivs(s, A, B, bump)
    return PairTerms(q_ij=q_ij, beta1=beta1, beta2=beta2, beta3=beta3)


def D_Omega(
    z_i: np.ndarray, z_ij: np.ndarray, pairs: PairTerms, q_od_dot: np.ndarray
) -> np.ndarray:
    """Rate of eq. (24) along a velocity field z (derivation.md §4) [m/s], (M, 2).

    ``D_z Omega_i = (z_i - q_od_dot) + sum_j [beta''_ij (q_ij . z_ij) q_ij + beta'_ij z_ij]``.
    """
    qz = dot2(pairs.q_ij, z_ij)
    terms = (pairs.beta2 * qz)[..., None] * pairs.q_ij + pairs.beta1[..., None] * z_ij
    return z_i - q_od_dot + sum_neighbours(terms)


def D_u(
    DOmega: np.ndarray, Psi: np.ndarray, Psi1: np.ndarray, ref: ReferenceSample, k0: float
) -> np.ndarray:
    """Rate of eq. (25) along a velocity field (derivation.md §4) [m/s^2], (M, 2).

    ``D_z u_i = -k0 [2 u_od u_od_dot Psi + u_od^2 Psi'(Omega_i) . D_z Omega_i] + q_od_ddot``.
    """
    u_od, u_od_dot = ref.u_od, ref.u_od_dot
    return -k0 * (2.0 * u_od * u_od_dot * Psi + u_od * u_od * Psi1 * DOmega) + ref.q_od_ddot


class StageOne(NamedTuple):
    """Robot i's Stage-I quantities (M robots).

    ``Omega`` (M, 2) eq. (24) [m]; ``Psi, Psi1, Psi2`` (M, 2) psi, psi', psi'' at Omega;
    ``u`` (M, 2) eq. (25) [m/s], ``u_sq = |u|^2``; ``alpha_phi, alpha_v`` (M,) eq. (30);
    ``phi_ie`` (M,) eq. (15), never wrapped; ``heading`` (M, 2) ``[cos phi_i, sin phi_i]``
    and ``heading_j`` (M, K, 2) the neighbours'; ``vartheta_ij`` (M, K, 2) differences of
    the actual velocities; ``Omega_dot, u_dot`` (M, 2), ``alpha_phi_dot, alpha_v_dot`` (M,):
    rates along the actual motion (eq. 42); ``g`` (M, 2) = d alpha_phi_i / d Omega_i;
    ``c`` (M, 2) = ``phi_ie g_i``, the third value of exchange 2 (derivation.md §6).
    """

    pairs: PairTerms
    Omega: np.ndarray
    Psi: np.ndarray
    Psi1: np.ndarray
    Psi2: np.ndarray
    u: np.ndarray
    u_sq: np.ndarray
    alpha_phi: np.ndarray
    alpha_v: np.ndarray
    phi_ie: np.ndarray
    heading: np.ndarray
    heading_j: np.ndarray
    vartheta_ij: np.ndarray
    Omega_dot: np.ndarray
    u_dot: np.ndarray
    alpha_phi_dot: np.ndarray
    alpha_v_dot: np.ndarray
    g: np.ndarray
    c: np.ndarray


def Omega_i(q: np.ndarray, q_id: np.ndarray, pairs: PairTerms) -> np.ndarray:
    """Eq. (24) of [Do2008]: ``Omega_i = q_i - q_id + sum_j beta'_ij q_ij`` [m], (M, 2)."""
    return q - q_id + sum_neighbours(pairs.beta1[..., None] * pairs.q_ij)


def u_i(Psi: np.ndarray, ref: ReferenceSample, k0: float) -> np.ndarray:
    """Eq. (25) of [Do2008] (derivation.md §3): ``u_i = -k0 u_od^2 Psi(Omega_i) + q_od_dot``
    [m/s], (M, 2), from ``Psi`` (M, 2) psi at Omega_i."""
    return -k0 * (ref.u_od * ref.u_od) * Psi + ref.q_od_dot


def virtual_controls(u: np.ndarray, ref: ReferenceSample) -> tuple[np.ndarray, np.ndarray]:
    """Eq. (30) of [Do2008] (with the errata of derivation.md §3): ``(alpha_phi, alpha_v)``.

    ``alpha_phi = phi_od + atan2(e_perp . u, e_par . u)`` (within pi/2 of phi_od under
    condition (26)) [rad], ``alpha_v = |u|`` [m/s].
    """
    cp, sp = np.cos(ref.phi_od), np.sin(ref.phi_od)
    along = cp * u[:, 0] + sp * u[:, 1]
    across = -sp * u[:, 0] + cp * u[:, 1]
    return ref.phi_od + np.arctan2(across, along), np.sqrt(dot2(u, u))


def g_i(
    u: np.ndarray, u_sq: np.ndarray, Psi1: np.ndarray, ref: ReferenceSample, k0: float
) -> np.ndarray:
    """The gradient of eq. (46) of [Do2008] (derivation.md §4): ``g_i = d alpha_phi_i /
    d Omega_i = (-k0 u_od^2 / |u_i|^2) [-u_iy psi'(Omega_ix), u_ix psi'(Omega_iy)]``
    [rad/m], (M, 2); ``u_sq = |u_i|^2``, ``Psi1`` psi' at Omega_i."""
    u_od2 = ref.u_od * ref.u_od
    return (-k0 * u_od2 / u_sq)[:, None] * perp2(u) * Psi1


def stage_one(
    pose: np.ndarray,
    vel: np.ndarray,
    offset: np.ndarray,
    nb: PaddedNeighbours,
    ref: ReferenceSample,
    k0: float,
    psi: object,
    bump: object,
) -> StageOne:
    """Stage I of [Do2008], eq. (15)-(30) and the first line of (42), for M robots.

    ``pose`` (M, 3) [x, y, phi], ``vel`` (M, 2) [v, w], ``offset`` (M, 2) l_i (eq. 8),
    ``nb`` the heard neighbours; returns :class:`StageOne`. ``alpha_v_dot`` is
    ``D_vartheta alpha_v_i = u_i . D_vartheta u_i / |u_i|``, ``vartheta_k = [cos phi_k,
    sin phi_k] v_k`` the actual velocity of robot k (derivation.md §4).
    """
    q, phi, v = pose[:, :2], pose[:, 2], vel[:, 0]
    pairs = pair_terms(q, nb, bump)
    Omega = Omega_i(q, ref.q_od + offset, pairs)
    Psi, Psi1, Psi2 = psi.value(Omega), psi.d1(Omega), psi.d2(Omega)
    u = u_i(Psi, ref, k0)
    alpha_phi, alpha_v = virtual_controls(u, ref)
    phi_ie = phi - alpha_phi  # eq. (15), not wrapped
    heading = vec2(np.cos(phi), np.sin(phi))
    heading_j = vec2(np.cos(nb.phi), np.sin(nb.phi))
    vartheta = heading * v[:, None]
    vartheta_ij = vartheta[:, None, :] - heading_j * nb.v[..., None]
    Omega_dot = D_Omega(vartheta, vartheta_ij, pairs, ref.q_od_dot)
    u_dot = D_u(Omega_dot, Psi, Psi1, ref, k0)
    u_sq = dot2(u, u)
    alpha_phi_dot = cross2(u, u_dot) / u_sq
    alpha_v_dot = dot2(u, u_dot) / alpha_v  # eq. (42), first line
    g = g_i(u, u_sq, Psi1, ref, k0)
    return StageOne(
        pairs=pairs,
        Omega=Omega,
        Psi=Psi,
        Psi1=Psi1,
        Psi2=Psi2,
        u=u,
        u_sq=u_sq,
        alpha_phi=alpha_phi,
        alpha_v=alpha_v,
        phi_ie=phi_ie,
        heading=heading,
        heading_j=heading_j,
        vartheta_ij=vartheta_ij,
        Omega_dot=Omega_dot,
        u_dot=u_dot,
        alpha_phi_dot=alpha_phi_dot,
        alpha_v_dot=alpha_v_dot,
        g=g,
        c=phi_ie[:, None] * g,
    )
