"""The law of [Do2008] (eq. 15-46) compiled with numba: the two stages, loop by loop.

The compiled entries :func:`stage_one_rows` and :func:`stage_two_rows` take a few typed
records (:mod:`.records`: the constants, one tick's inputs, the messages heard) and write
into the numpy stages' own output records (:class:`.stage_one.StageOne`,
:class:`.stage_two.StageTwo`): one compiled loop per robot and neighbour slot, no
temporary arrays. A compiled caller calls them as they are; from Python,
:class:`.workspace.Workspace` keeps the records of a team between calls, and
:func:`.workspace.stage_one` / :func:`.workspace.stage_two` take and return exactly what
the numpy stages do (fresh arrays), tested against them (tests/test_kernel.py).

The formulas and their order of operations are the numpy code's (the same equations, the
same cancellation-free forms, the same constants from :mod:`formation_ctrl.control.trig`
and the bump); only the elementary functions (sin, cos, atan, atan2, tanh, cosh) come from
the C library instead of numpy's vector library (integer powers are the C library's pow,
as numpy's), so results agree to a few units in the last place, not bit for bit
(tests/test_kernel.py: 1e-12 of each output's scale). Neighbour sums go slot by slot in
order and skip padded slots (whose terms are exact zeros on the numpy path), so padding
never changes a result.

Supported: the polynomial bump (eq. 14, f = y^p, any p >= 1) and psi = arctan or tanh. The
smooth bump (f = exp(-1/y)) needs a quadrature for ``1 - h`` (Remark 2) and stays on the
numpy path: :func:`supports` says which, and the law's ``backend: compiled`` is refused for
it (:mod:`formation_ctrl.controllers.do2008.backend`).
"""

from __future__ import annotations

import math

import numpy as np

from formation_ctrl.control.bump import PolynomialBump
from formation_ctrl.control.compiled.records import (
    REF_COS_PHI_OD,
    REF_PHI_OD,
    REF_Q_OD,
    REF_Q_OD_DDDOT,
    REF_Q_OD_DDOT,
    REF_Q_OD_DOT,
    REF_SIN_PHI_OD,
    REF_U_OD,
    REF_U_OD_DDOT,
    REF_U_OD_DOT,
    StageOneConstants,
    StageTwoConstants,
    TickInputs,
)
from formation_ctrl.control.compiled.scalar import (
    beta_derivs_poly,
    heading_trig_scalar,
    psi_derivs,
)
from formation_ctrl.control.psi import Psi
from formation_ctrl.control.stage_one import StageOne
from formation_ctrl.control.stage_two import StageOneHeard, StageTwo
from formation_ctrl.jit import jit


def supports(psi: Psi, bump: object) -> bool:
    """Whether the compiled stages implement this psi (eq. 25) and bump (eq. 14)."""
    return isinstance(bump, PolynomialBump) and psi.name in ("arctan", "tanh")


@jit
def stage_one_rows(law: StageOneConstants, tick: TickInputs, out: StageOne) -> None:
    """Eq. (15)-(30) and (42), first line, of [Do2008] for M robots, into ``out``
    (docs/derivation.md §2-§4; the numpy form :func:`.stage_one.stage_one`).

    ``law`` the constants, ``tick`` exchange 1 and the robots' states, ``out`` the
    Stage-I record whose arrays are overwritten (shapes of :class:`.stage_one.StageOne`).
    Padded slots get ``beta = 0``, ``heading_j = 0``, ``vartheta_ij = vartheta_i``.
    """
    pose, vel, offset, mask, refv = tick.pose, tick.vel, tick.offset, tick.mask, tick.ref
    nq, nphi, nv, na, nb = tick.q_j, tick.phi_j, tick.v_j, tick.a_ij, tick.b_ij
    k0, psi_kind, p, K, binom = law.k0, law.psi, law.p, law.K, law.binom
    q_ij, beta1, beta2, beta3 = out.pairs
    Omega, Psi, Psi1, Psi2, u, u_sq = out.Omega, out.Psi, out.Psi1, out.Psi2, out.u, out.u_sq
    alpha_phi, alpha_v, phi_ie = out.alpha_phi, out.alpha_v, out.phi_ie
    heading, heading_j, vartheta_ij = out.heading, out.heading_j, out.vartheta_ij
    Omega_dot, u_dot, g, c = out.Omega_dot, out.u_dot, out.g, out.c
    alpha_phi_dot, alpha_v_dot = out.alpha_phi_dot, out.alpha_v_dot
    M, Kn = mask.shape
    u_od, u_od_dot = refv[REF_U_OD], refv[REF_U_OD_DOT]
    u_od2 = u_od * u_od
    cp, sp = refv[REF_COS_PHI_OD], refv[REF_SIN_PHI_OD]
    for i in range(M):
        qx, qy, phi, v = pose[i, 0], pose[i, 1], pose[i, 2], vel[i, 0]
        heading[i, 0], heading[i, 1] = math.cos(phi), math.sin(phi)
        hx, hy = heading[i, 0], heading[i, 1]
        vtx, vty = hx * v, hy * v  # vartheta_i, the actual velocity
        S0, S1, D0, D1 = 0.0, 0.0, 0.0, 0.0  # the neighbour sums of (24) and of D Omega
        for k in range(Kn):
            dx, dy = qx - nq[i, k, 0], qy - nq[i, k, 1]
            q_ij[i, k, 0], q_ij[i, k, 1] = dx, dy
            if not mask[i, k]:  # padding: every beta term exactly 0 (property 3)
                beta1[i, k], beta2[i, k], beta3[i, k] = 0.0, 0.0, 0.0
                heading_j[i, k, 0], heading_j[i, k, 1] = 0.0, 0.0
                vartheta_ij[i, k, 0], vartheta_ij[i, k, 1] = vtx, vty
                continue
            heading_j[i, k, 0], heading_j[i, k, 1] = math.cos(nphi[i, k]), math.sin(nphi[i, k])
            hjx, hjy = heading_j[i, k, 0], heading_j[i, k, 1]
            zx, zy = vtx - hjx * nv[i, k], vty - hjy * nv[i, k]
            vartheta_ij[i, k, 0], vartheta_ij[i, k, 1] = zx, zy
            s = 0.5 * (dx * dx + dy * dy)
            A, B = 0.5 * na[i, k] * na[i, k], 0.5 * nb[i, k] * nb[i, k]
            b1, b2, b3 = beta_derivs_poly(s, A, B, p, K, binom)  # eq. (21)-(22)
            beta1[i, k], beta2[i, k], beta3[i, k] = b1, b2, b3
            S0 += b1 * dx
            S1 += b1 * dy
            qz = dx * zx + dy * zy
            D0 += b2 * qz * dx + b1 * zx
            D1 += b2 * qz * dy + b1 * zy
        for d in range(2):  # eq. (24), psi (25), D_vartheta Omega and u (derivation.md §4)
            q_id = refv[REF_Q_OD + d] + offset[i, d]
            Om = (qx if d == 0 else qy) - q_id + (S0 if d == 0 else S1)
            Omega[i, d] = Om
            P0, P1, P2 = psi_derivs(psi_kind, Om)
            Psi[i, d], Psi1[i, d], Psi2[i, d] = P0, P1, P2
            u[i, d] = -k0 * u_od2 * P0 + refv[REF_Q_OD_DOT + d]
            Od = (vtx if d == 0 else vty) - refv[REF_Q_OD_DOT + d] + (D0 if d == 0 else D1)
            Omega_dot[i, d] = Od
            u_dot[i, d] = (
                -k0 * (2.0 * u_od * u_od_dot * P0 + u_od * u_od * P1 * Od) + refv[REF_Q_OD_DDOT + d]
            )
        ux, uy = u[i, 0], u[i, 1]
        along = cp * ux + sp * uy  # eq. (30)
        across = -sp * ux + cp * uy
        alpha_phi[i] = refv[REF_PHI_OD] + math.atan2(across, along)
        alpha_v[i] = math.sqrt(ux * ux + uy * uy)
        phi_ie[i] = phi - alpha_phi[i]  # eq. (15), never wrapped
        usq = ux * ux + uy * uy
        u_sq[i] = usq
        alpha_phi_dot[i] = (ux * u_dot[i, 1] - uy * u_dot[i, 0]) / usq
        alpha_v_dot[i] = (ux * u_dot[i, 0] + uy * u_dot[i, 1]) / alpha_v[i]  # eq. (42)
        coef = -k0 * u_od2 / usq  # g_i = d alpha_phi_i / d Omega_i (eq. 46)
        g[i, 0], g[i, 1] = coef * -uy * Psi1[i, 0], coef * ux * Psi1[i, 1]
        c[i, 0], c[i, 1] = phi_ie[i] * g[i, 0], phi_ie[i] * g[i, 1]


@jit
def stage_two_rows(
    law: StageTwoConstants,
    tick: TickInputs,
    heard: StageOneHeard,
    theta_hat: np.ndarray,
    s1: StageOne,
    out: StageTwo,
) -> None:
    """Eq. (38), (42), (43) and (46) of [Do2008] for M robots, into ``out``
    (docs/derivation.md §4-§5; the numpy form :func:`.stage_two.stage_two`).

    ``law`` the constants (``k0``, the per-robot gains and dimensions), ``tick`` this
    tick's inputs of Stage I (``vel``, ``mask``, ``w_j``, ``ref`` are read), ``heard``
    exchange 2 in the padded layout, ``theta_hat`` (M, n), ``s1`` this tick's Stage I;
    ``out`` the Stage-II record whose arrays are overwritten.
    """
    vel, mask, nw, refv = tick.vel, tick.mask, tick.w_j, tick.ref
    av_j, avd_j, c_j = heard.alpha_v, heard.alpha_v_dot, heard.c
    k0, k, L, Gamma, r, b = law.k0, law.k, law.L, law.Gamma, law.r, law.b
    q_ij, beta1, beta2, beta3 = s1.pairs
    Omega, Psi, Psi1, Psi2, u, u_sq = s1.Omega, s1.Psi, s1.Psi1, s1.Psi2, s1.u, s1.u_sq
    alpha_phi, alpha_v, phi_ie, heading = s1.alpha_phi, s1.alpha_v, s1.phi_ie, s1.heading
    heading_j, vartheta_ij, Omega_dot, u_dot, c = (
        s1.heading_j,
        s1.vartheta_ij,
        s1.Omega_dot,
        s1.u_dot,
        s1.c,
    )
    alpha_phi_dot, alpha_v_dot = s1.alpha_phi_dot, s1.alpha_v_dot
    alpha_w, alpha_w_dot, phi_ie_dot, D_nu_alpha_phi = (
        out.alpha_w,
        out.alpha_w_dot,
        out.phi_ie_dot,
        out.D_nu_alpha_phi,
    )
    varpi_ie, Phi, sigma, tau, theta_hat_dot = (
        out.varpi_ie,
        out.regressor,
        out.sigma,
        out.tau,
        out.theta_hat_dot,
    )
    M, Kn = mask.shape
    n_theta = theta_hat.shape[1]
    u_od, u_od_dot, u_od_ddot = refv[REF_U_OD], refv[REF_U_OD_DOT], refv[REF_U_OD_DDOT]
    W, W_dot, U, U_dot = np.empty(2), np.empty(2), np.empty(2), np.empty(2)
    PTv, x = np.empty(n_theta), np.empty(2)
    for i in range(M):
        v, w = vel[i, 0], vel[i, 1]
        av, avd, ph = alpha_v[i], alpha_v_dot[i], phi_ie[i]
        hx, hy = heading[i, 0], heading[i, 1]
        nux, nuy = hx * av, hy * av  # nu_i and its total rate
        ndx, ndy = -hy * (w * av) + hx * avd, hx * (w * av) + hy * avd
        S0, S1, T0, T1, X0, X1 = 0.0, 0.0, 0.0, 0.0, 0.0, 0.0  # sums of W, W_dot, sigma
        for kk in range(Kn):
            if not mask[i, kk]:  # padding: every beta term exactly 0 (property 3)
                continue
            b1, b2, b3 = beta1[i, kk], beta2[i, kk], beta3[i, kk]
            qx, qy = q_ij[i, kk, 0], q_ij[i, kk, 1]
            tx, ty = vartheta_ij[i, kk, 0], vartheta_ij[i, kk, 1]
            hjx, hjy = heading_j[i, kk, 0], heading_j[i, kk, 1]
            avj = av_j[i, kk]
            zx, zy = nux - hjx * avj, nuy - hjy * avj  # nu_ij
            wa = nw[i, kk] * avj
            zdx = ndx - (-hjy * wa + hjx * avd_j[i, kk])  # nu_ij_dot
            zdy = ndy - (hjx * wa + hjy * avd_j[i, kk])
            qn = qx * zx + qy * zy
            S0 += b2 * qn * qx + b1 * zx
            S1 += b2 * qn * qy + b1 * zy
            qv, vn, qnd = qx * tx + qy * ty, tx * zx + ty * zy, qx * zdx + qy * zdy
            T0 += b3 * qv * qn * qx + b2 * ((vn + qnd) * qx + qn * tx + qv * zx) + b1 * zdx
            T1 += b3 * qv * qn * qy + b2 * ((vn + qnd) * qy + qn * ty + qv * zy) + b1 * zdy
            xx, xy = c[i, 0] - c_j[i, kk, 0], c[i, 1] - c_j[i, kk, 1]  # the M_ij term of (46)
            xq = b2 * (xx * qx + xy * qy)
            X0 += b1 * xx + xq * qx
            X1 += b1 * xy + xq * qy
        W[0] = nux - refv[REF_Q_OD_DOT] + S0  # W = D_nu Omega_i (derivation.md §4)
        W[1] = nuy - refv[REF_Q_OD_DOT + 1] + S1
        W_dot[0] = ndx - refv[REF_Q_OD_DDOT] + T0
        W_dot[1] = ndy - refv[REF_Q_OD_DDOT + 1] + T1
        for d in range(2):  # U = D_nu u_i and its total rate
            P0, P1, P2, Od = Psi[i, d], Psi1[i, d], Psi2[i, d], Omega_dot[i, d]
            U[d] = (
                -k0 * (2.0 * u_od * u_od_dot * P0 + u_od * u_od * P1 * W[d])
                + refv[REF_Q_OD_DDOT + d]
            )
            U_dot[d] = (
                -k0
                * (
                    2.0 * (u_od_dot * u_od_dot + u_od * u_od_ddot) * P0
                    + 2.0 * u_od * u_od_dot * P1 * (Od + W[d])
                    + u_od * u_od * P2 * Od * W[d]
                    + u_od * u_od * P1 * W_dot[d]
                )
                + refv[REF_Q_OD_DDDOT + d]
            )
        ux, uy, usq = u[i, 0], u[i, 1], u_sq[i]
        udx, udy = u_dot[i, 0], u_dot[i, 1]
        uxU = ux * U[1] - uy * U[0]
        A_nu = uxU / usq  # D_nu alpha_phi_i, the last term of (38)
        ap, apd = alpha_phi[i], alpha_phi_dot[i]
        ex, ey = math.cos(ap), math.sin(ap)  # e_a and e_a_perp = [-ey, ex]
        s, cc, s_1, c_1 = heading_trig_scalar(ph)  # eq. (37)
        Ox, Oy = Omega[i, 0], Omega[i, 1]
        Om_a, Om_ap = Ox * ex + Oy * ey, Ox * -ey + Oy * ex
        F = av * (cc * Om_a + s * Om_ap)
        aw = -k[i] * ph - F + A_nu  # eq. (38)
        pid = w - apd
        A_dot = (udx * U[1] - udy * U[0] + (ux * U_dot[1] - uy * U_dot[0])) / usq - (
            2.0 * uxU * (ux * udx + uy * udy) / (usq * usq)
        )
        Odx, Ody = Omega_dot[i, 0], Omega_dot[i, 1]
        F_dot = avd * (cc * Om_a + s * Om_ap) + av * (
            (c_1 * Om_a + s_1 * Om_ap) * pid
            + cc * (Odx * ex + Ody * ey)
            + s * (Odx * -ey + Ody * ex)
            + (cc * Om_ap - s * Om_a) * apd
        )
        awd = -k[i] * pid - F_dot + A_dot  # eq. (42), second line
        alpha_w[i], alpha_w_dot[i], phi_ie_dot[i], D_nu_alpha_phi[i] = aw, awd, pid, A_nu
        # eq. (43): the regressor Phi_i
        Phi[i, :, :] = 0.0
        Phi[i, 0, 0], Phi[i, 0, 1], Phi[i, 0, 2], Phi[i, 0, 3] = w * w, -av, -aw, -avd
        Phi[i, 1, 4], Phi[i, 1, 5], Phi[i, 1, 6], Phi[i, 1, 7] = -v * w, -av, -aw, -awd
        vp0, vp1 = v - av, w - aw
        varpi_ie[i, 0], varpi_ie[i, 1] = vp0, vp1
        sg0, sg1 = Omega[i, 0] - c[i, 0] - X0, Omega[i, 1] - c[i, 1] - X1  # bracket of (46)
        sigma[i, 0], sigma[i, 1] = sg0, sg1
        # eq. (46): x = -L varpi - Phi theta_hat - [sigma . h_i, phi_ie]; tau = B_w x
        for row in range(2):
            Lv, Pt = 0.0, 0.0
            Lv += L[i, row, 0] * vp0
            Lv += L[i, row, 1] * vp1
            for j in range(n_theta):
                Pt += Phi[i, row, j] * theta_hat[i, j]
            x[row] = -Lv - Pt
        x[0] -= sg0 * hx + sg1 * hy
        x[1] -= ph
        tau[i, 0] = (x[0] + b[i] * x[1]) / r[i]
        tau[i, 1] = (x[0] - b[i] * x[1]) / r[i]
        for j in range(n_theta):  # theta_hat_dot = Gamma Phi^T varpi
            acc = 0.0
            acc += Phi[i, 0, j] * vp0
            acc += Phi[i, 1, j] * vp1
            PTv[j] = acc
        for row in range(n_theta):
            acc = 0.0
            for j in range(n_theta):
                acc += Gamma[i, row, j] * PTv[j]
            theta_hat_dot[i, row] = acc
