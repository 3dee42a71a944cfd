"""The law of [Do2008] (eq. 15-46) compiled with numba: the stage functions, loop by loop.

:func:`stage_one` and :func:`stage_two` take and return exactly what
:func:`.stage_one.stage_one` and :func:`.stage_two.stage_two` do (M robots, neighbours in
the padded (M, K) layout, :class:`.stage_one.StageOne` / :class:`.stage_two.StageTwo`): the
compiled stages as a library user would call the numpy ones, tested against them
(tests/test_kernel.py); the ``do2008`` controller's ``backend: compiled``
(:mod:`formation_ctrl.controllers.do2008.backend`). Inside, one compiled loop per robot and
neighbour slot (``_stage_one_rows``, ``_stage_two_rows``) writes into preallocated arrays: no
temporary arrays, no per-call overhead of a few hundred small numpy operations.

The formulas and their order of operations are the numpy code's (the same equations, the
same cancellation-free forms, the same constants from :mod:`.trig` and the bump); only the
elementary functions (sin, cos, atan, atan2, tanh, cosh) come from the C library instead of
numpy's vector library (integer powers are the C library's pow, as numpy's), so results
agree to a few units in the last place, not bit for bit (tests/test_kernel.py: 1e-12 of
each output's scale).
Neighbour sums go slot by slot in order and skip padded slots (whose terms are exact zeros
on the numpy path), so padding never changes a result.

Supported: the polynomial bump (eq. 14, f = y^p, any p >= 1) and psi = arctan or tanh. The
smooth bump (f = exp(-1/y)) needs a quadrature for ``1 - h`` (Remark 2) and stays on the
numpy path: :func:`supports` says which, and the law's ``backend: compiled`` is refused for
it (:mod:`formation_ctrl.controllers.do2008.backend`).
"""

from __future__ import annotations

import math

import numpy as np

from formation_ctrl.control.bump import PolynomialBump
from formation_ctrl.control.kernel_math import (
    PSI_ARCTAN,
    PSI_TANH,
    beta_derivs_poly,
    heading_trig,
    psi_derivs,
)
from formation_ctrl.control.neighbours import PaddedNeighbours
from formation_ctrl.control.psi import Psi
from formation_ctrl.control.stage_one import PairTerms, StageOne
from formation_ctrl.control.stage_two import StageOneHeard, StageTwo
from formation_ctrl.errors import ConfigError
from formation_ctrl.jit import jit
from formation_ctrl.reference import ReferenceSample

# the reference sample as one vector (see ref_vector)
_Q_OD, _Q_OD_DOT, _Q_OD_DDOT, _Q_OD_DDDOT = 0, 2, 4, 6
_COS_PHI_OD, _SIN_PHI_OD, _PHI_OD, _U_OD, _U_OD_DOT, _U_OD_DDOT = 8, 9, 10, 11, 12, 13


def supports(psi: Psi, bump: object) -> bool:
    """Whether the compiled kernel implements this psi (eq. 25) and bump (eq. 14)."""
    return isinstance(bump, PolynomialBump) and psi.name in ("arctan", "tanh")


def psi_code(psi: Psi) -> int:
    """The kernel's code of psi (:data:`.kernel_math.PSI_ARCTAN`, ``PSI_TANH``)."""
    return PSI_ARCTAN if psi.name == "arctan" else PSI_TANH


def ref_vector(ref: ReferenceSample) -> np.ndarray:
    """Eq. (8)-(9): the reference sample as a flat vector for the kernel.

    ``cos phi_od, sin phi_od`` are numpy's, exactly those of :func:`.stage_one.virtual_controls`.
    """
    phi = ref.phi_od
    return ref_vector_of(
        (ref.q_od, ref.q_od_dot, ref.q_od_ddot), ref.q_od_dddot, np.cos(phi), np.sin(phi), phi,
        ref.u_od, ref.u_od_dot, ref.u_od_ddot,
    )  # fmt: skip


def ref_vector_of(
    q_od_to_ddot: tuple[np.ndarray, ...],
    q_od_dddot: np.ndarray,
    cos_phi: float,
    sin_phi: float,
    phi_od: float,
    u_od: float,
    u_od_dot: float,
    u_od_ddot: float,
) -> np.ndarray:
    """The kernel's reference vector (14,) from its parts: ``q_od_to_ddot`` the arrays
    holding q_od, q_od_dot, q_od_ddot in order (6 values), then q_od_dddot and the scalars
    (the layout of this module's ``_Q_OD`` … ``_U_OD_DDOT``)."""
    scalars = (cos_phi, sin_phi, phi_od, u_od, u_od_dot, u_od_ddot)
    return np.concatenate((*q_od_to_ddot, q_od_dddot, scalars))


@jit
def _stage_one_rows(
    pose, vel, offset, mask, nq, nphi, nv, na, nb, refv, k0, psi_kind, p, K, binom,
    headings_given, q_ij, beta1, beta2, beta3, heading_j, vartheta_ij,
    Omega, Psi, Psi1, Psi2, u, heading, Omega_dot, u_dot, g, c,
    u_sq, alpha_phi, alpha_v, phi_ie, alpha_phi_dot, alpha_v_dot,
):  # fmt: skip
    """Eq. (15)-(30) and (42), first line, of [Do2008] for M robots (see :func:`stage_one`).

    ``headings_given``: ``heading`` and the real slots of ``heading_j`` already hold
    ``[cos phi, sin phi]`` (the team path computes each robot's once); else they are
    computed here. Padded slots get ``heading_j = 0``, ``vartheta_ij = vartheta_i``.
    """
    M, Kn = mask.shape
    u_od, u_od_dot = refv[_U_OD], refv[_U_OD_DOT]
    u_od2 = u_od * u_od
    cp, sp = refv[_COS_PHI_OD], refv[_SIN_PHI_OD]
    for i in range(M):
        qx, qy, phi, v = pose[i, 0], pose[i, 1], pose[i, 2], vel[i, 0]
        if not headings_given:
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
            if not headings_given:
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
            q_id = refv[_Q_OD + d] + offset[i, d]
            Om = (qx if d == 0 else qy) - q_id + (S0 if d == 0 else S1)
            Omega[i, d] = Om
            P0, P1, P2 = psi_derivs(psi_kind, Om)
            Psi[i, d], Psi1[i, d], Psi2[i, d] = P0, P1, P2
            u[i, d] = -k0 * u_od2 * P0 + refv[_Q_OD_DOT + d]
            Od = (vtx if d == 0 else vty) - refv[_Q_OD_DOT + d] + (D0 if d == 0 else D1)
            Omega_dot[i, d] = Od
            u_dot[i, d] = (
                -k0 * (2.0 * u_od * u_od_dot * P0 + u_od * u_od * P1 * Od) + refv[_Q_OD_DDOT + d]
            )
        ux, uy = u[i, 0], u[i, 1]
        along = cp * ux + sp * uy  # eq. (30)
        across = -sp * ux + cp * uy
        alpha_phi[i] = refv[_PHI_OD] + math.atan2(across, along)
        alpha_v[i] = math.sqrt(ux * ux + uy * uy)
        phi_ie[i] = phi - alpha_phi[i]  # eq. (15), never wrapped
        usq = ux * ux + uy * uy
        u_sq[i] = usq
        alpha_phi_dot[i] = (ux * u_dot[i, 1] - uy * u_dot[i, 0]) / usq
        alpha_v_dot[i] = (ux * u_dot[i, 0] + uy * u_dot[i, 1]) / alpha_v[i]  # eq. (42)
        coef = -k0 * u_od2 / usq  # g_i = d alpha_phi_i / d Omega_i (eq. 46)
        g[i, 0], g[i, 1] = coef * -uy * Psi1[i, 0], coef * ux * Psi1[i, 1]
        c[i, 0], c[i, 1] = phi_ie[i] * g[i, 0], phi_ie[i] * g[i, 1]


def stage_one(
    pose: np.ndarray,
    vel: np.ndarray,
    offset: np.ndarray,
    nb: PaddedNeighbours,
    ref: ReferenceSample,
    k0: float,
    psi: Psi,
    bump: PolynomialBump,
) -> StageOne:
    """Stage I of [Do2008], eq. (15)-(30) and the first line of (42), compiled.

    Arguments and result as :func:`.stage_one.stage_one` (M robots, padded neighbours);
    ``psi`` arctan or tanh, ``bump`` polynomial (:func:`supports`). Fresh arrays: a
    :class:`Workspace` of its own.
    """
    return Workspace(*np.shape(nb.mask)).stage_one(pose, vel, offset, nb, ref, k0, psi, bump)


@jit
def _stage_two_rows(
    vel, mask, nw, av_j, avd_j, c_j, theta_hat, refv, k0, k, L, Gamma, r, b,
    q_ij, beta1, beta2, beta3, heading_j, vartheta_ij,
    Omega, Psi, Psi1, Psi2, u, heading, Omega_dot, u_dot, c,
    u_sq, alpha_phi, alpha_v, phi_ie, alpha_phi_dot, alpha_v_dot,
    alpha_w, alpha_w_dot, phi_ie_dot, D_nu_alpha_phi, varpi_ie, Phi, sigma, tau, theta_hat_dot,
):  # fmt: skip
    """Eq. (38), (42), (43) and (46) of [Do2008] for M robots (see :func:`stage_two`)."""
    M, Kn = mask.shape
    n_theta = theta_hat.shape[1]
    u_od, u_od_dot, u_od_ddot = refv[_U_OD], refv[_U_OD_DOT], refv[_U_OD_DDOT]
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
        W[0] = nux - refv[_Q_OD_DOT] + S0  # W = D_nu Omega_i (derivation.md §4)
        W[1] = nuy - refv[_Q_OD_DOT + 1] + S1
        W_dot[0] = ndx - refv[_Q_OD_DDOT] + T0
        W_dot[1] = ndy - refv[_Q_OD_DDOT + 1] + T1
        for d in range(2):  # U = D_nu u_i and its total rate
            P0, P1, P2, Od = Psi[i, d], Psi1[i, d], Psi2[i, d], Omega_dot[i, d]
            U[d] = (
                -k0 * (2.0 * u_od * u_od_dot * P0 + u_od * u_od * P1 * W[d]) + refv[_Q_OD_DDOT + d]
            )
            U_dot[d] = (
                -k0
                * (
                    2.0 * (u_od_dot * u_od_dot + u_od * u_od_ddot) * P0
                    + 2.0 * u_od * u_od_dot * P1 * (Od + W[d])
                    + u_od * u_od * P2 * Od * W[d]
                    + u_od * u_od * P1 * W_dot[d]
                )
                + refv[_Q_OD_DDDOT + d]
            )
        ux, uy, usq = u[i, 0], u[i, 1], u_sq[i]
        udx, udy = u_dot[i, 0], u_dot[i, 1]
        uxU = ux * U[1] - uy * U[0]
        A_nu = uxU / usq  # D_nu alpha_phi_i, the last term of (38)
        ap, apd = alpha_phi[i], alpha_phi_dot[i]
        ex, ey = math.cos(ap), math.sin(ap)  # e_a and e_a_perp = [-ey, ex]
        s, cc, s_1, c_1 = heading_trig(ph)  # eq. (37)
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
    """Eq. (38), (42), (43) and (46) of [Do2008] for M robots, compiled.

    Arguments and result as :func:`.stage_two.stage_two`: ``s1`` this tick's Stage I (from
    either implementation), ``nb`` exchange 1 and ``heard`` exchange 2 in the padded layout.
    Fresh arrays: a :class:`Workspace` of its own.
    """
    return Workspace(*np.shape(nb.mask)).stage_two(
        s1, vel, nb, heard, theta_hat, ref, k0, k, L, Gamma, r, b
    )


class Workspace:
    """The arrays of the compiled stages for M robots with K neighbour slots, allocated
    once: a caller that evaluates the law every tick (the do2008 controller) keeps one per
    K, so that a call copies its inputs into place and runs the loop, without the ~50
    allocations and conversions per call of a fresh evaluation. :meth:`stage_one` and
    :meth:`stage_two` take and return what :func:`stage_one` and :func:`stage_two` do; the
    returned arrays are this workspace's, overwritten by its next call (copy what you
    keep). The gains ``k, L, Gamma, r, b``, the offsets and the pair constants ``nb.a, nb.b``
    are copied in once while the same arrays are passed; Stage II reuses Stage I's
    reference vector for the same sample, and its ``vel`` and ``nb.mask`` for the same
    ``vel`` and ``nb`` after this workspace's own Stage I: change none of them in place
    between calls."""

    def __init__(self, M: int, K: int) -> None:
        self.M, self.K = M, K
        e = np.empty
        self.pose, self.vel, self.offset = e((M, 3)), e((M, 2)), e((M, 2))
        self.mask = np.zeros((M, K), dtype=np.bool_)
        self.nq, self.nphi, self.nv, self.nw = e((M, K, 2)), e((M, K)), e((M, K)), e((M, K))
        self.na, self.nb = e((M, K)), e((M, K))
        self.refv = e(14)
        self.pairs = PairTerms(q_ij=e((M, K, 2)), beta1=e((M, K)), beta2=e((M, K)),
                               beta3=e((M, K)))  # fmt: skip
        self.heading_j, self.vartheta_ij = e((M, K, 2)), e((M, K, 2))
        self.vec = [e((M, 2)) for _ in range(10)]
        self.sca = [e(M) for _ in range(6)]
        Omega, Psi_, Psi1, Psi2, u, heading, Omega_dot, u_dot, g, c = self.vec
        u_sq, alpha_phi, alpha_v, phi_ie, alpha_phi_dot, alpha_v_dot = self.sca
        self.one = StageOne(
            pairs=self.pairs, Omega=Omega, Psi=Psi_, Psi1=Psi1, Psi2=Psi2, u=u, u_sq=u_sq,
            alpha_phi=alpha_phi, alpha_v=alpha_v, phi_ie=phi_ie, heading=heading,
            heading_j=self.heading_j, vartheta_ij=self.vartheta_ij, Omega_dot=Omega_dot,
            u_dot=u_dot, alpha_phi_dot=alpha_phi_dot, alpha_v_dot=alpha_v_dot, g=g, c=c,
        )  # fmt: skip
        self.av_j, self.avd_j, self.c_j = e((M, K)), e((M, K)), e((M, K, 2))
        self.two: StageTwo | None = None
        self._law: tuple[np.ndarray, ...] = ()
        self._law_of: tuple[object, ...] = ()  # the arrays self._law holds copies of
        self._ref: ReferenceSample | None = None  # whose vector self.refv holds
        self._constants_of: tuple[object, ...] = ()  # the offset, a, b self holds copies of
        self._one_of: tuple[object, ...] = (None, None)  # vel, nb of the last Stage I

    def _stage_two_arrays(self, n_theta: int) -> StageTwo:
        if self.two is None or self.two.theta_hat_dot.shape[1] != n_theta:
            M, e = self.M, np.empty
            self.theta_hat = e((M, n_theta))
            self._law = (e(M), e((M, 2, 2)), e((M, n_theta, n_theta)), e(M), e(M))
            self._law_of = ()
            self.two = StageTwo(
                alpha_w=e(M), alpha_w_dot=e(M), phi_ie_dot=e(M), D_nu_alpha_phi=e(M),
                varpi_ie=e((M, 2)), regressor=e((M, 2, n_theta)), sigma=e((M, 2)),
                tau=e((M, 2)), theta_hat_dot=e((M, n_theta)),
            )  # fmt: skip
        return self.two

    def stage_one(
        self,
        pose: np.ndarray,
        vel: np.ndarray,
        offset: np.ndarray,
        nb: PaddedNeighbours,
        ref: ReferenceSample,
        k0: float,
        psi: Psi,
        bump: PolynomialBump,
    ) -> StageOne:
        """As :func:`stage_one`, into this workspace."""
        if not supports(psi, bump):
            raise ConfigError(
                f"compiled kernel: implements the polynomial bump and psi arctan/tanh, not "
                f"{bump!r} with psi {psi.name!r}"
            )
        ins = [(self.pose, pose), (self.vel, vel), (self.mask, nb.mask), (self.nq, nb.q),
               (self.nphi, nb.phi), (self.nv, nb.v)]  # fmt: skip
        constants = (offset, nb.a, nb.b)
        if any(x is not y for x, y in zip(constants, self._constants_of, strict=False)) or (
            not self._constants_of
        ):  # the offsets and a_ij, b_ij: once, while the same arrays are passed
            ins += [(self.offset, offset), (self.na, nb.a), (self.nb, nb.b)]
            self._constants_of = constants
        for dst, src in ins:
            np.copyto(dst, src, casting="unsafe")
        self._one_of = (vel, nb)  # Stage II of the same tick finds them in place
        self.refv[:] = ref_vector(ref)
        self._ref = ref  # Stage II of the same tick reuses its vector
        p = self.pairs
        _stage_one_rows(
            self.pose, self.vel, self.offset, self.mask, self.nq, self.nphi, self.nv, self.na,
            self.nb, self.refv, float(k0), psi_code(psi), bump.p, bump._K, bump._binom, False,
            p.q_ij, p.beta1, p.beta2, p.beta3, self.heading_j, self.vartheta_ij, *self.vec,
            *self.sca,
        )  # fmt: skip
        return self.one

    def stage_two(
        self,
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
        """As :func:`stage_two`, into this workspace (``s1`` may be its own)."""
        two = self._stage_two_arrays(np.shape(theta_hat)[1])
        ins = [
            (self.nw, nb.w), (self.av_j, heard.alpha_v), (self.avd_j, heard.alpha_v_dot),
            (self.c_j, heard.c), (self.theta_hat, theta_hat),
        ]  # fmt: skip
        if s1 is not self.one or self._one_of[0] is not vel or self._one_of[1] is not nb:
            ins += [(self.vel, vel), (self.mask, nb.mask)]
        law = (k, L, Gamma, r, b)
        if any(x is not y for x, y in zip(law, self._law_of, strict=False)) or not self._law_of:
            ins += list(zip(self._law, law, strict=True))  # the gains: once, while the same
            self._law_of = law
        if s1 is not self.one:  # another evaluation's Stage I: copy it in
            ins += [
                (self.pairs.q_ij, s1.pairs.q_ij), (self.pairs.beta1, s1.pairs.beta1),
                (self.pairs.beta2, s1.pairs.beta2), (self.pairs.beta3, s1.pairs.beta3),
                *((getattr(self.one, f), getattr(s1, f)) for f in _STAGE_ONE_ARRAYS),
            ]  # fmt: skip
        for dst, src in ins:
            np.copyto(dst, src, casting="unsafe")
        if ref is not self._ref:
            self.refv[:] = ref_vector(ref)
        o, p = self.one, self.pairs
        _stage_two_rows(
            self.vel, self.mask, self.nw, self.av_j, self.avd_j, self.c_j, self.theta_hat,
            self.refv, float(k0), *self._law, p.q_ij, p.beta1, p.beta2, p.beta3,
            o.heading_j, o.vartheta_ij, o.Omega, o.Psi, o.Psi1, o.Psi2, o.u, o.heading,
            o.Omega_dot, o.u_dot, o.c, o.u_sq, o.alpha_phi, o.alpha_v, o.phi_ie,
            o.alpha_phi_dot, o.alpha_v_dot, two.alpha_w, two.alpha_w_dot, two.phi_ie_dot,
            two.D_nu_alpha_phi, two.varpi_ie, two.regressor, two.sigma, two.tau,
            two.theta_hat_dot,
        )  # fmt: skip
        return two


_STAGE_ONE_ARRAYS = (
    "heading_j", "vartheta_ij", "Omega", "Psi", "Psi1", "Psi2", "u", "heading", "Omega_dot",
    "u_dot", "c", "u_sq", "alpha_phi", "alpha_v", "phi_ie", "alpha_phi_dot", "alpha_v_dot",
)  # fmt: skip
"""The Stage-I arrays Stage II reads (besides the pair terms)."""
