"""One robot's controller (equations.md §6): the per-robot path of the law.

A :class:`RobotController` knows its index, offset ``l_i``, dimensions ``r, b``, its own
gains and its estimate ``theta_hat``; per control tick it is given its own state, the
messages it heard and the reference, nothing else (never a mass, inertia or damping).
It runs the same stage functions as :func:`~formation_ctrl.control.team.team_control`
(compiled or numpy, ``kernel``), with M = 1 and its heard neighbours as the padded axis
(sorted by sender); compiled, through :class:`~.kernel_robot.RobotRows` (the same loops on
flat rows, bit for bit), whose row interface :meth:`RobotController.stage_one_rows` /
:meth:`RobotController.stage_two_rows` a host with fixed-layout messages calls directly.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from formation_ctrl.control.gains import N_THETA, Gains, RobotDims
from formation_ctrl.control.kernel import Kernel, ref_vector, resolve_kernel
from formation_ctrl.control.kernel_robot import RobotRows
from formation_ctrl.control.neighbours import Neighbours
from formation_ctrl.control.stage_one import StageOne, stage_one
from formation_ctrl.control.stage_two import StageOneHeard, stage_two
from formation_ctrl.errors import ConfigError, FormationCtrlError
from formation_ctrl.reference import ReferenceSample


@dataclass(frozen=True)
class StateMsg:
    """Exchange 1: robot ``sender``'s ``pose`` (3,) [x, y, phi], ``vel`` (2,) [v, w] and
    ``offset`` (2,) l_j [m]."""

    sender: int
    pose: np.ndarray
    vel: np.ndarray
    offset: np.ndarray


@dataclass(frozen=True)
class StageOneMsg:
    """Exchange 2: ``alpha_v`` [m/s], ``alpha_v_dot`` [m/s^2] and ``c = phi_je g_j`` (2,)
    of robot ``sender``."""

    sender: int
    alpha_v: float
    alpha_v_dot: float
    c: np.ndarray


@dataclass(frozen=True)
class RobotOutput:
    """One robot's law outputs: ``tau`` (2,) [N m] and ``theta_hat_dot`` (8,) (eq. 46), and
    the diagnostics ``Omega`` (2,), ``alpha_phi, alpha_v, alpha_w, alpha_v_dot, alpha_w_dot,
    phi_e, v_ie, w_ie`` and ``sigma`` (2,), as in
    :class:`~formation_ctrl.control.team.TeamOutput`."""

    tau: np.ndarray
    theta_hat_dot: np.ndarray
    Omega: np.ndarray
    alpha_phi: float
    alpha_v: float
    alpha_w: float
    alpha_v_dot: float
    alpha_w_dot: float
    phi_e: float
    v_ie: float
    w_ie: float
    sigma: np.ndarray


class RobotController:
    """Robot ``index``'s controller of [Do2008], eq. (15)-(46), with two exchanges per tick.

    ``gains`` are the team's; the controller keeps only its own ``k_i, L_i, Gamma_i`` and its
    row of ``a_ij, b_ij``. ``theta_hat0`` (8,) is the initial estimate; with ``adapt=False``
    the estimate stays fixed (a control experiment, equations.md §8). ``kernel`` as for
    :class:`~formation_ctrl.control.team.TeamLaw` (default: compiled where it exists); the
    attribute ``kernel`` says which one runs.
    """

    def __init__(
        self,
        index: int,
        offset: np.ndarray,
        dims: RobotDims,
        gains: Gains,
        theta_hat0: np.ndarray,
        adapt: bool = True,
        kernel: Kernel | None = None,
    ) -> None:
        if gains.n is not None and not 0 <= index < gains.n:
            raise ConfigError(f"robot index {index} outside the team of {gains.n}")
        self.index = int(index)
        self.offset = np.asarray(offset, dtype=float).reshape(2)
        own = dims.row(index)
        self._r, self._b = np.array([float(own.r)]), np.array([float(own.b)])
        self._k0 = float(gains.k0)
        self._k = np.array([float(gains.robot_k(index))])
        self._L = np.array(gains.robot_L(index))[None]
        self._Gamma = np.array(gains.robot_Gamma(index))[None]
        self._a_row = gains.a_ij if gains.a_ij.ndim == 0 else gains.a_ij[index].copy()
        self._b_row = gains.b_ij if gains.b_ij.ndim == 0 else gains.b_ij[index].copy()
        self._psi, self._bump = gains.psi_fn, gains.bump_fn
        self.kernel: Kernel = resolve_kernel(kernel, gains)
        theta_hat0 = np.asarray(theta_hat0, dtype=float)
        if theta_hat0.shape != (N_THETA,):
            raise ConfigError(f"theta_hat0 must have shape ({N_THETA},), got {theta_hat0.shape}")
        self.theta_hat = theta_hat0.copy()
        self.adapt = bool(adapt)
        self._tick: tuple[StateMsg, list[int], Neighbours, StageOne, ReferenceSample] | None = None
        self.rows: RobotRows | None = None
        """The compiled flat-row path (None with ``kernel="numpy"``)."""
        if self.kernel == "compiled":
            self.rows = RobotRows(
                self.index, self.offset, self._k0, self._psi, self._bump, self._k, self._L,
                self._Gamma, self._r, self._b, self._a_row, self._b_row,
            )  # fmt: skip

    def _row(self, row: np.ndarray | float, senders: list[int]) -> np.ndarray:
        return np.broadcast_to(row, (len(senders),)) if np.ndim(row) == 0 else row[senders]

    def stage_one(
        self, own: StateMsg, heard: Sequence[StateMsg], ref: ReferenceSample
    ) -> StageOneMsg:
        """Stage I (eq. 15-30, 42 first line) from exchange 1; returns the exchange-2 message."""
        if own.sender != self.index:
            raise FormationCtrlError(f"robot {self.index} was given robot {own.sender}'s state")
        if self.rows is not None:
            one = self.rows.stage_one(_state_row(own), _state_rows(heard), ref_vector(ref))
            return StageOneMsg(self.index, float(one[1]), float(one[2]), one[3:5])
        msgs = sorted((m for m in heard if m.sender != self.index), key=lambda m: m.sender)
        senders = [m.sender for m in msgs]
        K = len(msgs)
        nb = Neighbours(
            mask=np.ones((1, K), dtype=bool),
            q=np.array([m.pose[:2] for m in msgs], dtype=float).reshape(1, K, 2),
            phi=np.array([m.pose[2] for m in msgs], dtype=float).reshape(1, K),
            v=np.array([m.vel[0] for m in msgs], dtype=float).reshape(1, K),
            w=np.array([m.vel[1] for m in msgs], dtype=float).reshape(1, K),
            a=self._row(self._a_row, senders).reshape(1, K),
            b=self._row(self._b_row, senders).reshape(1, K),
        )
        pose = np.asarray(own.pose, dtype=float).reshape(1, 3)
        vel = np.asarray(own.vel, dtype=float).reshape(1, 2)
        s1 = stage_one(pose, vel, self.offset[None], nb, ref, self._k0, self._psi, self._bump)
        self._tick = (own, senders, nb, s1, ref)
        return StageOneMsg(
            sender=self.index,
            alpha_v=float(s1.alpha_v[0]),
            alpha_v_dot=float(s1.alpha_v_dot[0]),
            c=s1.c[0].copy(),
        )

    def stage_two(self, heard: Sequence[StageOneMsg]) -> RobotOutput:
        """Step I.2 and Stage II (eq. 38, 42, 43, 46) from exchange 2.

        Needs a message from every robot heard in this tick's exchange 1; messages from
        others (heard only now) carry no state of this tick and are not used.
        """
        if self.rows is not None:
            return self._rows_output(_one_rows(heard))
        if self._tick is None:
            raise FormationCtrlError(f"robot {self.index}: stage_two called before stage_one")
        own, senders, nb, s1, ref = self._tick
        by_sender = {m.sender: m for m in heard}
        missing = [j for j in senders if j not in by_sender]
        if missing:
            raise FormationCtrlError(f"robot {self.index}: no stage-one message from {missing}")
        K = len(senders)
        got = [by_sender[j] for j in senders]
        heard2 = StageOneHeard(
            alpha_v=np.array([m.alpha_v for m in got], dtype=float).reshape(1, K),
            alpha_v_dot=np.array([m.alpha_v_dot for m in got], dtype=float).reshape(1, K),
            c=np.array([m.c for m in got], dtype=float).reshape(1, K, 2),
        )
        vel = np.asarray(own.vel, dtype=float).reshape(1, 2)
        s2 = stage_two(
            s1,
            vel,
            nb,
            heard2,
            self.theta_hat[None],
            ref,
            self._k0,
            k=self._k,
            L=self._L,
            Gamma=self._Gamma,
            r=self._r,
            b=self._b,
        )
        self._tick = None
        return _robot_output(s1, s2)

    def stage_one_rows(self, own: np.ndarray, heard: np.ndarray, refv: np.ndarray) -> np.ndarray:
        """Stage I on flat rows (compiled kernel only): :meth:`.kernel_robot.RobotRows.stage_one`
        (``own`` a state row ``[sender, x, y, phi, v, w, ...]``, ``heard`` (K, m) such rows,
        ``refv`` :func:`.kernel.ref_vector`); returns ``[sender, alpha_v, alpha_v_dot, c]``."""
        if self.rows is None:
            raise FormationCtrlError(f"robot {self.index}: flat rows need the compiled kernel")
        return self.rows.stage_one(own, heard, refv)

    def stage_two_rows(self, heard: np.ndarray) -> RobotRows:
        """Step I.2 and Stage II on flat rows (compiled kernel only): ``heard`` the stage-one
        rows heard, (K, 5) or flat; returns :attr:`rows`, which holds this tick's results
        (``tau``, ``theta_hat_dot``, ... of one row each, overwritten by the next tick)."""
        if self.rows is None:
            raise FormationCtrlError(f"robot {self.index}: flat rows need the compiled kernel")
        self.rows.stage_two(heard, self.theta_hat)
        return self.rows

    def _rows_output(self, heard: np.ndarray) -> RobotOutput:
        """:meth:`stage_two` through :meth:`stage_two_rows`, as a :class:`RobotOutput`."""
        t = self.stage_two_rows(heard)
        return _robot_output(t, t)

    def advance(self, dt: float, theta_hat_dot: np.ndarray) -> None:
        """Discrete-time counterpart of the update law (46): ``theta_hat += dt theta_hat_dot``.

        Forward Euler over one control period ``dt`` [s] (sampled control); does nothing
        when ``adapt`` is False. The continuous-time law integrates (46) exactly instead.
        """
        if not dt > 0.0:
            raise ConfigError(f"dt must be positive, got {dt}")
        if self.adapt:
            self.theta_hat = self.theta_hat + dt * np.asarray(theta_hat_dot, dtype=float).reshape(
                N_THETA
            )


def _state_row(m: StateMsg) -> np.ndarray:
    """A state message as the row ``[sender, x, y, phi, v, w]``."""
    row = np.empty(6)
    row[0], row[1:4], row[4:6] = m.sender, m.pose, m.vel
    return row


def _state_rows(msgs: Sequence[StateMsg]) -> np.ndarray:
    """State messages as (K, 6) rows of :func:`_state_row`."""
    rows = np.empty((len(msgs), 6))
    for row, m in zip(rows, msgs, strict=True):
        row[0], row[1:4], row[4:6] = m.sender, m.pose, m.vel
    return rows


def _one_rows(msgs: Sequence[StageOneMsg]) -> np.ndarray:
    """Stage-one messages as (K, 5) rows ``[sender, alpha_v, alpha_v_dot, c_x, c_y]``."""
    rows = np.empty((len(msgs), 5))
    for row, m in zip(rows, msgs, strict=True):
        row[0], row[1], row[2], row[3:5] = m.sender, m.alpha_v, m.alpha_v_dot, m.c
    return rows


def _robot_output(one, two) -> RobotOutput:
    """The one-robot :class:`RobotOutput` of a tick from its Stage-I quantities ``one``
    (Omega, alpha_phi, alpha_v, alpha_v_dot, phi_ie) and its Stage-II quantities ``two``
    (tau, theta_hat_dot, alpha_w, alpha_w_dot, varpi_ie, sigma), each with one row; arrays
    are copied (the compiled rows are overwritten by the next tick)."""
    return RobotOutput(
        tau=two.tau[0].copy(),
        theta_hat_dot=two.theta_hat_dot[0].copy(),
        Omega=one.Omega[0].copy(),
        alpha_phi=float(one.alpha_phi[0]),
        alpha_v=float(one.alpha_v[0]),
        alpha_w=float(two.alpha_w[0]),
        alpha_v_dot=float(one.alpha_v_dot[0]),
        alpha_w_dot=float(two.alpha_w_dot[0]),
        phi_e=float(one.phi_ie[0]),
        v_ie=float(two.varpi_ie[0, 0]),
        w_ie=float(two.varpi_ie[0, 1]),
        sigma=two.sigma[0].copy(),
    )
