"""One robot as it runs on its own: the paper's controller plus its actuator and the
named adaptation options of :mod:`formation_ctrl.physical`.

A :class:`RobotNode` is what a controller process hosts in ``--processes`` mode (and what
the in-process per-robot path hosts): it sees its own state, the messages it heard, the
reference, its dimensions, gains and torque limit — never a true mass, inertia or damping.

Its messages are fixed-layout float64 vectors, so that a process host sends them as raw
bytes (:mod:`formation_ctrl.nodes.worker`): the contents of
:class:`~formation_ctrl.control.StateMsg`, :class:`~formation_ctrl.control.StageOneMsg`
and :class:`~formation_ctrl.reference.ReferenceSample`, field by field in their order,
with a sender's index as a float (exact below 2**53):

- a state message: ``STATE = [sender, x, y, phi, v, w, l_x, l_y]``;
- a reference sample: ``REF = [q_od (2), q_od_dot (2), q_od_ddot (2), phi_od, phi_od_dot,
  phi_od_ddot, u_od, u_od_dot, u_od_ddot]``;
- a stage-one message: ``ONE = [sender, alpha_v, alpha_v_dot, c_x, c_y]``;
- the node's output after stage two: ``OUT`` (:data:`OUTPUT_FIELDS`).
"""

from __future__ import annotations

import numpy as np

from formation_ctrl.control import Gains, RobotController, RobotDims, StageOneMsg, StateMsg
from formation_ctrl.control.kernel import Kernel, ref_vector_of
from formation_ctrl.physical import AdaptationOptions, adaptation_rate, limit_torque
from formation_ctrl.reference import ReferenceSample, q_od_dddot_of

STATE_WIDTH = 8
REF_WIDTH = 12
ONE_WIDTH = 5
OUTPUT_FIELDS: dict[str, slice] = {
    "tau": slice(0, 2),  # applied after the actuator limit [N m]
    "tau_requested": slice(2, 4),  # the law's [N m]
    "saturated": slice(4, 5),  # 1.0 when a wheel torque was clipped, else 0.0
    "theta_hat": slice(5, 13),  # the estimate used this tick
    "rate": slice(13, 21),  # the update actually applied (eq. 46 unless an option changed it)
    "alpha_phi": slice(21, 22),
    "alpha_v": slice(22, 23),
    "alpha_w": slice(23, 24),
    "phi_e": slice(24, 25),
}
"""Where each output lies in ``OUT`` (25 values)."""
OUTPUT_WIDTH = 25


def pack_reference(ref: ReferenceSample) -> np.ndarray:
    """``REF`` of the module docstring."""
    return np.concatenate([
        ref.q_od, ref.q_od_dot, ref.q_od_ddot,
        [ref.phi_od, ref.phi_od_dot, ref.phi_od_ddot, ref.u_od, ref.u_od_dot, ref.u_od_ddot],
    ])  # fmt: skip


def unpack_reference(a: np.ndarray) -> ReferenceSample:
    """The :class:`ReferenceSample` that :func:`pack_reference` packed into ``a`` (its
    arrays are views of ``a``)."""
    return ReferenceSample(
        q_od=a[0:2], q_od_dot=a[2:4], q_od_ddot=a[4:6],
        phi_od=float(a[6]), phi_od_dot=float(a[7]), phi_od_ddot=float(a[8]),
        u_od=float(a[9]), u_od_dot=float(a[10]), u_od_ddot=float(a[11]),
    )  # fmt: skip


def kernel_reference(a: np.ndarray) -> np.ndarray:
    """Eq. (8)-(9) of [Do2008]: ``REF`` as the compiled kernel's reference vector, the
    value of :func:`~formation_ctrl.control.kernel.ref_vector` of
    ``unpack_reference(a)`` bit for bit (the same operations on the same numbers, with
    ``q_od_dddot`` of :class:`ReferenceSample`) without building the sample."""
    phi, phi_dot, phi_ddot, u, u_dot, u_ddot = a[6:12].tolist()
    cp, sp = np.cos(phi), np.sin(phi)
    dddot = q_od_dddot_of(cp, sp, phi_dot, phi_ddot, u, u_dot, u_ddot)
    return ref_vector_of((a[0:6],), dddot, cp, sp, phi, u, u_dot, u_ddot)


def _state(row: np.ndarray) -> StateMsg:
    """A ``STATE`` row as a message; its arrays are views of ``row``."""
    return StateMsg(int(row[0]), row[1:4], row[4:6], row[6:8])


class RobotNode:
    """Robot ``index``'s controller of [Do2008] with its actuator limit and update options."""

    def __init__(
        self,
        index: int,
        offset: np.ndarray,
        dims: RobotDims,
        gains: Gains,
        theta_hat0: np.ndarray,
        torque_limit: float | None,
        adaptation: AdaptationOptions,
        control_dt: float,
        kernel: Kernel | None = None,
    ) -> None:
        self.controller = RobotController(
            index, offset, dims, gains, theta_hat0, adapt=True, kernel=kernel
        )
        self.torque_limit = torque_limit
        self.adaptation = adaptation
        self.control_dt = control_dt
        self._rate = np.zeros(8)

    @property
    def theta_hat(self) -> np.ndarray:
        return self.controller.theta_hat

    def stage_one(self, packed: np.ndarray) -> np.ndarray:
        """``packed = [REF, own STATE, one STATE per broadcast heard]`` -> ``ONE``.

        The messages given to the controller are views of ``packed``, which the caller
        hands over (the hosts pass a fresh array per robot and tick)."""
        rows = packed[REF_WIDTH:].reshape(-1, STATE_WIDTH)
        if self.controller.rows is not None:  # compiled: straight on the rows
            return self.controller.stage_one_rows(
                rows[0], rows[1:], kernel_reference(packed[:REF_WIDTH])
            )
        ref = unpack_reference(packed[:REF_WIDTH])
        msg = self.controller.stage_one(_state(rows[0]), [_state(r) for r in rows[1:]], ref)
        return np.array([msg.sender, msg.alpha_v, msg.alpha_v_dot, msg.c[0], msg.c[1]])

    def stage_two(self, packed: np.ndarray) -> np.ndarray:
        """``packed = [one ONE per stage-one broadcast heard]`` -> ``OUT``."""
        if self.controller.rows is not None:  # compiled: straight on the rows, (1, k) each
            t = self.controller.stage_two_rows(packed)
            return self._output(t.tau, t.theta_hat_dot, t.alpha_phi, t.alpha_v, t.alpha_w, t.phi_ie)
        heard = [
            StageOneMsg(int(r[0]), float(r[1]), float(r[2]), r[3:5])
            for r in packed.reshape(-1, ONE_WIDTH)
        ]
        out = self.controller.stage_two(heard)
        return self._output(
            out.tau[None], out.theta_hat_dot[None],
            np.array([out.alpha_phi, out.alpha_v, out.alpha_w, out.phi_e]),
        )  # fmt: skip

    def _output(
        self, tau_law: np.ndarray, theta_hat_dot: np.ndarray, *diagnostics: np.ndarray
    ) -> np.ndarray:
        """The actuator limit and the update options applied to the law's outputs
        ``tau_law`` (1, 2) and ``theta_hat_dot`` (1, 8): ``OUT``, its last four values
        ``diagnostics`` (alpha_phi, alpha_v, alpha_w, phi_e; 1-D, in that order)."""
        tau, saturated = limit_torque(tau_law, self.torque_limit)
        theta_hat = self.controller.theta_hat
        rate = adaptation_rate(
            theta_hat_dot, theta_hat[None], saturated, self.adaptation, self.control_dt
        )
        packed_out = np.concatenate(  # in the order of OUTPUT_FIELDS; saturated as 1.0/0.0
            (tau[0], tau_law[0], saturated, theta_hat, rate[0], *diagnostics)
        )
        self._rate = packed_out[13:21].copy()  # OUT is handed to the caller
        return packed_out

    def advance(self, dt: float, _unused: object = None) -> None:
        """Integrate theta_hat over the control period with this tick's applied rate."""
        self.controller.advance(dt, self._rate)
