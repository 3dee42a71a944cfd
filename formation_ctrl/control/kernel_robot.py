"""One robot's two stages of [Do2008] (eq. 15-46) on flat float64 rows, compiled.

:class:`RobotRows` runs the compiled loops of :mod:`.kernel` (``_stage_one_rows``,
``_stage_two_rows``) for M = 1 robot whose heard neighbours fill the padded axis, on
buffers it allocates once per neighbour count K: a tick copies the heard rows into them,
writes the reference vector in place and calls each loop with a prebuilt argument tuple —
no :class:`.neighbours.Neighbours`, :class:`.stage_one.StageOne` or per-call conversions.

The loops, their inputs (the same values, in the same C-ordered float64 arrays, the
neighbours sorted by sender) and hence the results are exactly those of
:func:`.kernel.stage_one` / :func:`.kernel.stage_two` called with M = 1, bit for bit
(tests/test_kernel.py). Inputs follow the message layouts of
:mod:`formation_ctrl.runner.robot_node`: a state row ``[sender, x, y, phi, v, w, ...]``
and a stage-one row ``[sender, alpha_v, alpha_v_dot, c_x, c_y]``.
"""

from __future__ import annotations

import numpy as np

from formation_ctrl.control.bump import PolynomialBump
from formation_ctrl.control.kernel import _stage_one_rows, _stage_two_rows, psi_code
from formation_ctrl.control.psi import Psi
from formation_ctrl.errors import FormationCtrlError
from formation_ctrl.jit import jit

ONE_WIDTH = 5
"""A stage-one row: ``[sender, alpha_v, alpha_v_dot, c_x, c_y]``."""


@jit
def _heard_order(heard, index, order):
    """Writes into ``order`` the rows of ``heard`` not sent by ``index``, sorted by sender
    (stable, as Python's ``sorted``); returns their count K."""
    K = 0
    for r in range(heard.shape[0]):
        s = heard[r, 0]
        if s == index:
            continue
        k = K  # insertion: after every earlier row whose sender is <= s
        while k > 0 and heard[order[k - 1], 0] > s:
            order[k] = order[k - 1]
            k -= 1
        order[k] = r
        K += 1
    return K


@jit
def _gather_heard(
    heard, order, a_row, b_row, gather_a, gather_b, senders, nq, nphi, nv, nw, na, nb
):  # fmt: skip
    """Copies the rows ``heard[order[k]]`` (``[sender, x, y, phi, v, w, ...]``) into the
    neighbour slots k = 0..K-1 and, if gathered, ``a_row``, ``b_row`` at their senders."""
    for k in range(senders.shape[0]):
        r = order[k]
        senders[k] = heard[r, 0]
        nq[0, k, 0], nq[0, k, 1] = heard[r, 1], heard[r, 2]
        nphi[0, k], nv[0, k], nw[0, k] = heard[r, 3], heard[r, 4], heard[r, 5]
        j = int(heard[r, 0])
        if gather_a:
            na[0, k] = a_row[j]
        if gather_b:
            nb[0, k] = b_row[j]


@jit
def _gather_ones(ones, senders, av_j, avd_j, c_j, found):
    """Copies, for each neighbour slot k, the last row of ``ones`` (``[sender, alpha_v,
    alpha_v_dot, c_x, c_y]``) sent by ``senders[k]``; ``found[k]`` says whether there was
    one. Returns whether every slot found its row."""
    complete = True
    for k in range(senders.shape[0]):
        r = ones.shape[0] - 1
        while r >= 0 and ones[r, 0] != senders[k]:  # the last row first
            r -= 1
        found[k] = r >= 0
        if r < 0:
            complete = False
            continue
        av_j[0, k], avd_j[0, k] = ones[r, 1], ones[r, 2]
        c_j[0, k, 0], c_j[0, k, 1] = ones[r, 3], ones[r, 4]
    return complete


class _Slots:
    """The per-K arrays of one robot's tick (K heard neighbours, M = 1)."""

    def __init__(self, K: int, a_row: np.ndarray | float, b_row: np.ndarray | float) -> None:
        self.mask = np.ones((1, K), dtype=np.bool_)
        self.nq, self.nphi, self.nv, self.nw = (
            np.empty((1, K, 2)), np.empty((1, K)), np.empty((1, K)), np.empty((1, K)),
        )  # fmt: skip
        self.na, self.nb = np.empty((1, K)), np.empty((1, K))
        self.gather_a, self.gather_b = np.ndim(a_row) != 0, np.ndim(b_row) != 0
        if not self.gather_a:
            self.na[:] = a_row
        if not self.gather_b:
            self.nb[:] = b_row
        self.q_ij, self.beta1, self.beta2, self.beta3 = (
            np.empty((1, K, 2)), np.empty((1, K)), np.empty((1, K)), np.empty((1, K)),
        )  # fmt: skip
        self.heading_j, self.vartheta_ij = np.empty((1, K, 2)), np.empty((1, K, 2))
        self.av_j, self.avd_j, self.c_j = np.empty((1, K)), np.empty((1, K)), np.empty((1, K, 2))
        self.senders, self.found = np.empty(K), np.empty(K, dtype=np.bool_)


class RobotRows:
    """Robot ``index``'s compiled Stage I and Stage II of [Do2008] on flat rows.

    ``offset`` (2,) l_i [m], ``k0``, ``psi`` (arctan or tanh) and ``bump`` (polynomial; see
    :func:`.kernel.supports`) as for :func:`.kernel.stage_one`; ``k`` (1,), ``L`` (1, 2, 2),
    ``Gamma`` (1, 8, 8), ``r`` (1,), ``b`` (1,) the robot's own, as for
    :func:`.kernel.stage_two`; ``a_row``, ``b_row`` its row of a_ij, b_ij (N,) or a scalar.

    After :meth:`stage_one` and :meth:`stage_two` the results of the tick lie in the
    attributes named after :class:`.stage_one.StageOne` / :class:`.stage_two.StageTwo`'s
    fields, each of M = 1 rows (``Omega`` (1, 2), ``alpha_v`` (1,), ``tau`` (1, 2), ...);
    they are overwritten by the next tick.
    """

    def __init__(
        self,
        index: int,
        offset: np.ndarray,
        k0: float,
        psi: Psi,
        bump: PolynomialBump,
        k: np.ndarray,
        L: np.ndarray,
        Gamma: np.ndarray,
        r: np.ndarray,
        b: np.ndarray,
        a_row: np.ndarray | float,
        b_row: np.ndarray | float,
    ) -> None:
        self.index = int(index)
        self._a_row, self._b_row = a_row, b_row
        self._a_rows = np.ascontiguousarray(a_row if np.ndim(a_row) else [a_row], dtype=float)
        self._b_rows = np.ascontiguousarray(b_row if np.ndim(b_row) else [b_row], dtype=float)
        self._order = np.empty(0, dtype=np.intp)  # _heard_order's rows, grown on demand
        self._slots: dict[int, tuple[_Slots, tuple, tuple]] = {}
        self._K: int | None = None  # this tick's neighbour count, None outside a tick
        c = np.ascontiguousarray
        self._offset = c(np.asarray(offset, dtype=float).reshape(1, 2))
        self._k0, self._psi_kind = float(k0), psi_code(psi)
        self._bump = (bump.p, bump._K, bump._binom)
        self._law = tuple(c(np.asarray(x, dtype=float)) for x in (k, L, Gamma, r, b))
        self.pose, self.vel, self.refv = np.empty((1, 3)), np.empty((1, 2)), np.empty(14)
        self.theta_hat = np.empty((1, Gamma.shape[-1]))
        (self.Omega, self.Psi, self.Psi1, self.Psi2, self.u, self.heading, self.Omega_dot,
         self.u_dot, self.g, self.c) = (np.empty((1, 2)) for _ in range(10))  # fmt: skip
        (self.u_sq, self.alpha_phi, self.alpha_v, self.phi_ie, self.alpha_phi_dot,
         self.alpha_v_dot) = (np.empty(1) for _ in range(6))  # fmt: skip
        self.alpha_w, self.alpha_w_dot, self.phi_ie_dot, self.D_nu_alpha_phi = (
            np.empty(1) for _ in range(4)
        )
        self.varpi_ie, self.sigma, self.tau = np.empty((1, 2)), np.empty((1, 2)), np.empty((1, 2))
        n_theta = self.theta_hat.shape[1]
        self.regressor, self.theta_hat_dot = np.empty((1, 2, n_theta)), np.empty((1, n_theta))

    def _slots_for(self, K: int) -> tuple[_Slots, tuple, tuple]:
        """The buffers for K neighbours and the two loops' argument tuples over them."""
        got = self._slots.get(K)
        if got is not None:
            return got
        s = _Slots(K, self._a_row, self._b_row)
        one = (
            self.pose, self.vel, self._offset, s.mask, s.nq, s.nphi, s.nv, s.na, s.nb,
            self.refv, self._k0, self._psi_kind, *self._bump, False,
            s.q_ij, s.beta1, s.beta2, s.beta3, s.heading_j, s.vartheta_ij,
            self.Omega, self.Psi, self.Psi1, self.Psi2, self.u, self.heading, self.Omega_dot,
            self.u_dot, self.g, self.c, self.u_sq, self.alpha_phi, self.alpha_v, self.phi_ie,
            self.alpha_phi_dot, self.alpha_v_dot,
        )  # fmt: skip
        two = (
            self.vel, s.mask, s.nw, s.av_j, s.avd_j, s.c_j, self.theta_hat, self.refv,
            self._k0, *self._law,
            s.q_ij, s.beta1, s.beta2, s.beta3, s.heading_j, s.vartheta_ij,
            self.Omega, self.Psi, self.Psi1, self.Psi2, self.u, self.heading, self.Omega_dot,
            self.u_dot, self.c, self.u_sq, self.alpha_phi, self.alpha_v, self.phi_ie,
            self.alpha_phi_dot, self.alpha_v_dot,
            self.alpha_w, self.alpha_w_dot, self.phi_ie_dot, self.D_nu_alpha_phi,
            self.varpi_ie, self.regressor, self.sigma, self.tau, self.theta_hat_dot,
        )  # fmt: skip
        got = self._slots[K] = (s, one, two)
        return got

    def stage_one(self, own: np.ndarray, heard: np.ndarray, refv: np.ndarray) -> np.ndarray:
        """Stage I (eq. 15-30, 42 first line) from exchange 1; returns the stage-one row.

        ``own`` the robot's state row ``[sender, x, y, phi, v, w, ...]``; ``heard`` (K', m)
        the state rows it heard, in any order (its own, if there, is left out); ``refv``
        the reference vector (14,) of :func:`.kernel.ref_vector`.
        """
        if int(own[0]) != self.index:
            raise FormationCtrlError(f"robot {self.index} was given robot {int(own[0])}'s state")
        if heard.shape[0] > self._order.shape[0]:
            self._order = np.empty(heard.shape[0], dtype=np.intp)
        heard = np.ascontiguousarray(heard, dtype=float)
        K = _heard_order(heard, float(self.index), self._order)  # sorted, as the team path
        s, one, _ = self._slots_for(K)
        _gather_heard(
            heard, self._order, self._a_rows, self._b_rows, s.gather_a, s.gather_b, s.senders,
            s.nq, s.nphi, s.nv, s.nw, s.na, s.nb,
        )  # fmt: skip
        self.pose[0], self.vel[0] = own[1:4], own[4:6]
        self.refv[:] = refv
        _stage_one_rows(*one)
        self._K = K
        return np.array(
            [self.index, self.alpha_v[0], self.alpha_v_dot[0], self.c[0, 0], self.c[0, 1]]
        )

    def stage_two(self, heard: np.ndarray, theta_hat: np.ndarray) -> None:
        """Step I.2 and Stage II (eq. 38, 42, 43, 46) from exchange 2; results in the
        attributes (``tau``, ``theta_hat_dot``, ...).

        ``heard`` (K'', 5) the stage-one rows heard, in any order; a row is needed from every
        robot heard in this tick's :meth:`stage_one` (of several from one sender, the last
        counts), others are not used. ``theta_hat`` (8,) the robot's estimate.
        """
        K = self._K
        if K is None:
            raise FormationCtrlError(f"robot {self.index}: stage_two called before stage_one")
        s, _, two = self._slots_for(K)
        got = np.ascontiguousarray(heard, dtype=float).reshape(-1, ONE_WIDTH)
        if not _gather_ones(got, s.senders, s.av_j, s.avd_j, s.c_j, s.found):
            missing = [int(j) for j in s.senders[~s.found]]
            raise FormationCtrlError(f"robot {self.index}: no stage-one message from {missing}")
        self.theta_hat[0] = theta_hat
        _stage_two_rows(*two)
        self._K = None
