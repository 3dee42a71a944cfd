"""The whole team's law of [Do2008] (eq. 15-46) in one compiled call: the in-process team.

:func:`team_law` is what :class:`~formation_ctrl.control.team.TeamLaw` runs with
``kernel="compiled"``: from the team's arrays and the padded neighbour indices it gathers
exchange 1 (the heard states), runs :func:`.kernel._stage_one_rows`, gathers exchange 2
(``alpha_v_j, alpha_v_dot_j, c_j``, equations.md §6) and runs :func:`.kernel._stage_two_rows`
— all inside one compiled function, so a call costs the law's arithmetic plus a single
crossing from Python, whatever N. The per-robot pieces are those of :mod:`.kernel`, so the
results equal :func:`.kernel.stage_one` / :func:`.kernel.stage_two` run on the same
neighbours bit for bit. Each robot's heading ``[cos phi, sin phi]`` is computed once and
gathered for those who hear it (the same numbers the per-robot path computes).

:func:`received_law` is the same call for a team whose exchange 1 is what the channel
delivered (noisy, delayed, lost), on the channel's own arrays: what the runner's vectorised
team runs each tick (the heard states copied into the padded slots and ``a_ij, b_ij``
looked up inside the compiled call; exchange 2 gathered from this tick's stage one by
sender).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from formation_ctrl.control.gains import Gains
from formation_ctrl.control.kernel import (
    _c,
    _stage_one_rows,
    _stage_two_rows,
    psi_code,
    ref_vector,
)
from formation_ctrl.jit import jit
from formation_ctrl.reference import ReferenceSample


@jit
def _law_rows(
    pose, vel, theta_hat, offsets, idx, mask, nq, nphi, nv, nw, na, nb, heading, heading_j,
    headings_given, refv, k0, psi_kind, p, K, binom, k, L, Gamma, r, b,
    tau, theta_hat_dot, Omega, Psi, alpha_phi, alpha_v, alpha_w, alpha_v_dot, alpha_w_dot,
    phi_ie, varpi_ie, alpha_phi_dot, D_nu_alpha_phi, sigma, Phi,
):  # fmt: skip
    """Eq. (15)-(46) of [Do2008] for N robots from exchange 1 in the padded layout
    (``nq, nphi, nv, nw, na, nb``); exchange 2 is gathered here from robot ``idx[i, k]``."""
    n, Kn = mask.shape
    q_ij, vartheta_ij = np.empty((n, Kn, 2)), np.empty((n, Kn, 2))
    beta1, beta2, beta3 = np.empty((n, Kn)), np.empty((n, Kn)), np.empty((n, Kn))
    Psi1, Psi2, u, Omega_dot = (
        np.empty((n, 2)),
        np.empty((n, 2)),
        np.empty((n, 2)),
        np.empty((n, 2)),
    )
    u_dot, g, c = np.empty((n, 2)), np.empty((n, 2)), np.empty((n, 2))
    u_sq = np.empty(n)
    _stage_one_rows(
        pose, vel, offsets, mask, nq, nphi, nv, na, nb, refv, k0, psi_kind, p, K, binom,
        headings_given, q_ij, beta1, beta2, beta3, heading_j, vartheta_ij,
        Omega, Psi, Psi1, Psi2, u, heading, Omega_dot, u_dot, g, c,
        u_sq, alpha_phi, alpha_v, phi_ie, alpha_phi_dot, alpha_v_dot,
    )  # fmt: skip
    # exchange 2: alpha_v_j, alpha_v_dot_j, c_j = phi_je g_j (padded slots: zeros)
    av_j, avd_j, c_j = np.zeros((n, Kn)), np.zeros((n, Kn)), np.zeros((n, Kn, 2))
    for i in range(n):
        for kk in range(Kn):
            if mask[i, kk]:
                j = idx[i, kk]
                av_j[i, kk], avd_j[i, kk] = alpha_v[j], alpha_v_dot[j]
                c_j[i, kk, 0], c_j[i, kk, 1] = c[j, 0], c[j, 1]
    phi_ie_dot = np.empty(n)
    _stage_two_rows(
        vel, mask, nw, av_j, avd_j, c_j, theta_hat, refv, k0, k, L, Gamma, r, b,
        q_ij, beta1, beta2, beta3, heading_j, vartheta_ij,
        Omega, Psi, Psi1, Psi2, u, heading, Omega_dot, u_dot, c,
        u_sq, alpha_phi, alpha_v, phi_ie, alpha_phi_dot, alpha_v_dot,
        alpha_w, alpha_w_dot, phi_ie_dot, D_nu_alpha_phi, varpi_ie, Phi, sigma, tau, theta_hat_dot,
    )  # fmt: skip


@jit
def _team_rows(
    pose, vel, theta_hat, offsets, idx, mask, a_ij, b_ij, refv, k0, psi_kind, p, K, binom,
    k, L, Gamma, r, b,
    tau, theta_hat_dot, Omega, Psi, alpha_phi, alpha_v, alpha_w, alpha_v_dot, alpha_w_dot,
    phi_ie, varpi_ie, alpha_phi_dot, D_nu_alpha_phi, sigma, Phi,
):  # fmt: skip
    """Eq. (15)-(46) of [Do2008] for the team, neighbours ``idx``/``mask`` (N, K):
    exchange 1 gathered from the team's own arrays, then :func:`_law_rows`."""
    n, Kn = mask.shape
    shared = a_ij.shape[0] == 1  # one a_ij, b_ij for every pair (eq. 22)
    heading = np.empty((n, 2))
    for i in range(n):
        heading[i, 0], heading[i, 1] = math.cos(pose[i, 2]), math.sin(pose[i, 2])
    # exchange 1 in the padded layout (padded slots: zeros, never read)
    nq, heading_j = np.zeros((n, Kn, 2)), np.zeros((n, Kn, 2))
    nphi, nv, nw = np.zeros((n, Kn)), np.zeros((n, Kn)), np.zeros((n, Kn))
    na, nb = np.ones((n, Kn)), np.full((n, Kn), 2.0)
    for i in range(n):
        for kk in range(Kn):
            if mask[i, kk]:
                j = idx[i, kk]
                nq[i, kk, 0], nq[i, kk, 1], nphi[i, kk] = pose[j, 0], pose[j, 1], pose[j, 2]
                nv[i, kk], nw[i, kk] = vel[j, 0], vel[j, 1]
                heading_j[i, kk, 0], heading_j[i, kk, 1] = heading[j, 0], heading[j, 1]
                na[i, kk] = a_ij[0, 0] if shared else a_ij[i, j]
                nb[i, kk] = b_ij[0, 0] if shared else b_ij[i, j]
    _law_rows(
        pose, vel, theta_hat, offsets, idx, mask, nq, nphi, nv, nw, na, nb, heading, heading_j,
        True, refv, k0, psi_kind, p, K, binom, k, L, Gamma, r, b,
        tau, theta_hat_dot, Omega, Psi, alpha_phi, alpha_v, alpha_w, alpha_v_dot, alpha_w_dot,
        phi_ie, varpi_ie, alpha_phi_dot, D_nu_alpha_phi, sigma, Phi,
    )  # fmt: skip


@jit
def _received_rows(
    pose, vel, theta_hat, offsets, index, heard_pose, heard_vel, a_ij, b_ij, refv, k0,
    psi_kind, p, K, binom, k, L, Gamma, r, b,
):  # fmt: skip
    """Eq. (15)-(46) of [Do2008] for N robots from exchange 1 as received: the padded
    ``index`` (N, K) (-1 on padding), the heard ``heard_pose`` (N, K, 3) and ``heard_vel``
    (N, K, 2) copied into the slots of :func:`_law_rows`, ``a_ij, b_ij`` (eq. 22) looked up
    per slot (padding: the pair (i, 0), never read). Returns ``(tau, theta_hat_dot, alpha_phi,
    alpha_v, alpha_w, phi_ie)``, allocated here with the scratch outputs."""
    n, Kn = index.shape
    shared = a_ij.shape[0] == 1  # one a_ij, b_ij for every pair (eq. 22)
    mask = np.empty((n, Kn), dtype=np.bool_)
    nq, nphi = np.empty((n, Kn, 2)), np.empty((n, Kn))
    nv, nw, na, nb = np.empty((n, Kn)), np.empty((n, Kn)), np.empty((n, Kn)), np.empty((n, Kn))
    for i in range(n):
        for kk in range(Kn):
            mask[i, kk] = index[i, kk] >= 0
            j = index[i, kk] if mask[i, kk] else 0
            nq[i, kk, 0], nq[i, kk, 1] = heard_pose[i, kk, 0], heard_pose[i, kk, 1]
            nphi[i, kk] = heard_pose[i, kk, 2]
            nv[i, kk], nw[i, kk] = heard_vel[i, kk, 0], heard_vel[i, kk, 1]
            na[i, kk] = a_ij[0, 0] if shared else a_ij[i, j]
            nb[i, kk] = b_ij[0, 0] if shared else b_ij[i, j]
    n_theta = theta_hat.shape[1]
    tau, theta_hat_dot = np.empty((n, 2)), np.empty((n, n_theta))
    alpha_phi, alpha_v, alpha_w, phi_ie = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    _law_rows(
        pose, vel, theta_hat, offsets, index, mask, nq, nphi, nv, nw, na, nb,
        np.empty((n, 2)), np.empty((n, Kn, 2)), False, refv, k0, psi_kind, p, K, binom,
        k, L, Gamma, r, b, tau, theta_hat_dot, np.empty((n, 2)), np.empty((n, 2)), alpha_phi,
        alpha_v, alpha_w, np.empty(n), np.empty(n), phi_ie, np.empty((n, 2)), np.empty(n),
        np.empty(n), np.empty((n, 2)), np.empty((n, 2, n_theta)),
    )  # fmt: skip
    return tau, theta_hat_dot, alpha_phi, alpha_v, alpha_w, phi_ie


@jit
def _sensing_rows(q, b_ij, nbr):
    """:func:`.neighbours.sensing_neighbours` into ``nbr`` (N, N) (``|q_ij|^2 < b_ij^2``,
    the same arithmetic) and its padded layout ``(idx, mask)`` (N, K), heard j's in index
    order as :func:`.neighbours.padded_indices` gives them."""
    n = q.shape[0]
    shared = b_ij.shape[0] == 1
    count = np.zeros(n, dtype=np.int64)
    for i in range(n):
        for j in range(n):
            d0, d1 = q[i, 0] - q[j, 0], q[i, 1] - q[j, 1]
            bb = b_ij[0, 0] if shared else b_ij[i, j]
            nbr[i, j] = i != j and d0 * d0 + d1 * d1 < bb * bb
            count[i] += nbr[i, j]
    Kn = count.max() if n else 0
    idx, mask = np.zeros((n, Kn), dtype=np.int64), np.zeros((n, Kn), dtype=np.bool_)
    for i in range(n):
        kk = 0
        for j in range(n):
            if nbr[i, j]:
                idx[i, kk], mask[i, kk] = j, True
                kk += 1
    return idx, mask


def sensing(c: TeamConstants, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The default neighbours of eq. (22)'s band, ``|q_ij| < b_ij`` (property 3), compiled:
    ``(neighbours (N, N) bool, idx, mask)`` as :func:`.neighbours.sensing_neighbours` and
    :func:`.neighbours.padded_indices` give them."""
    nbr = np.empty((q.shape[0], q.shape[0]), dtype=np.bool_)
    idx, mask = _sensing_rows(_c(q), c.b_ij, nbr)
    return nbr, idx, mask


@dataclass(frozen=True)
class TeamConstants:
    """What the compiled team law keeps between calls: the per-robot gains as (n, ...)
    arrays (``k`` (n,), ``L`` (n, 2, 2), ``Gamma`` (n, 8, 8)), ``r, b`` (n,) [m], the pair
    constants ``a_ij, b_ij`` (n, n), or (1, 1) when shared [m], and the bump and psi."""

    k0: float
    k: np.ndarray
    L: np.ndarray
    Gamma: np.ndarray
    r: np.ndarray
    b: np.ndarray
    a_ij: np.ndarray
    b_ij: np.ndarray
    psi_kind: int
    p: int
    K: float
    binom: np.ndarray

    @classmethod
    def of(cls, gains: Gains, k, L, Gamma, r, b) -> TeamConstants:
        """From validated gains (polynomial bump) and the team's broadcast constants."""

        def own(x) -> np.ndarray:
            return np.array(x, dtype=float, order="C")

        bump = gains.bump_fn
        return cls(
            k0=float(gains.k0), k=own(k), L=own(L), Gamma=own(Gamma), r=own(r), b=own(b),
            a_ij=own(np.atleast_2d(gains.a_ij)), b_ij=own(np.atleast_2d(gains.b_ij)),
            psi_kind=psi_code(gains.psi_fn), p=bump.p, K=bump._K, binom=bump._binom,
        )  # fmt: skip


def team_law(
    c: TeamConstants,
    pose: np.ndarray,
    vel: np.ndarray,
    theta_hat: np.ndarray,
    offsets: np.ndarray,
    idx: np.ndarray,
    mask: np.ndarray,
    ref: ReferenceSample,
) -> dict[str, np.ndarray]:
    """Eq. (15)-(46) of [Do2008] for N robots in one compiled call.

    ``pose`` (N, 3), ``vel`` (N, 2), ``theta_hat`` (N, 8), ``offsets`` (N, 2); ``idx``,
    ``mask`` (N, K) the heard robots in the padded layout. Returns the fields of
    :class:`~formation_ctrl.control.team.TeamOutput` but ``neighbours``, by name
    (``varpi_ie`` (N, 2) in place of ``v_ie, w_ie``).
    """
    out = _outputs(*theta_hat.shape)
    _team_rows(
        _c(pose), _c(vel), _c(theta_hat), _c(offsets), np.ascontiguousarray(idx, dtype=np.int64),
        np.ascontiguousarray(mask, dtype=np.bool_), c.a_ij, c.b_ij, ref_vector(ref), c.k0,
        c.psi_kind, c.p, c.K, c.binom, c.k, c.L, c.Gamma, c.r, c.b, *out.values(),
    )  # fmt: skip
    return out


def received_law(
    c: TeamConstants,
    pose: np.ndarray,
    vel: np.ndarray,
    theta_hat: np.ndarray,
    offsets: np.ndarray,
    index: np.ndarray,
    heard_pose: np.ndarray,
    heard_vel: np.ndarray,
    ref: ReferenceSample,
) -> dict[str, np.ndarray]:
    """Eq. (15)-(46) of [Do2008] for N robots given what each heard, in one compiled call,
    on the channel's arrays, with ``a_ij, b_ij`` from ``c``.

    ``index`` (N, K) int the sender of each slot, -1 on padding; ``heard_pose`` (N, K, 3)
    and ``heard_vel`` (N, K, 2) the broadcasts received (as
    :class:`formation_ctrl.sensing.HeardStates` holds them). Returns ``tau``,
    ``theta_hat_dot``, ``alpha_phi``, ``alpha_v``, ``alpha_w``, ``phi_e``, fresh arrays.
    """
    tau, theta_hat_dot, alpha_phi, alpha_v, alpha_w, phi_e = _received_rows(
        _c(pose), _c(vel), _c(theta_hat), _c(offsets), np.ascontiguousarray(index, np.int64),
        _c(heard_pose), _c(heard_vel), c.a_ij, c.b_ij, ref_vector(ref), c.k0, c.psi_kind, c.p,
        c.K, c.binom, c.k, c.L, c.Gamma, c.r, c.b,
    )  # fmt: skip
    return {"tau": tau, "theta_hat_dot": theta_hat_dot, "alpha_phi": alpha_phi,
            "alpha_v": alpha_v, "alpha_w": alpha_w, "phi_e": phi_e}  # fmt: skip


def _outputs(n: int, n_theta: int) -> dict[str, np.ndarray]:
    """The law's output arrays for n robots, in the order the kernels write them."""
    return {
        "tau": np.empty((n, 2)), "theta_hat_dot": np.empty((n, n_theta)),
        "Omega": np.empty((n, 2)), "Psi": np.empty((n, 2)), "alpha_phi": np.empty(n),
        "alpha_v": np.empty(n), "alpha_w": np.empty(n), "alpha_v_dot": np.empty(n),
        "alpha_w_dot": np.empty(n), "phi_e": np.empty(n), "varpi_ie": np.empty((n, 2)),
        "alpha_phi_dot": np.empty(n), "D_nu_alpha_phi": np.empty(n), "sigma": np.empty((n, 2)),
        "regressor": np.empty((n, 2, n_theta)),
    }  # fmt: skip
