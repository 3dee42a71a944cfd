"""The two ways a run evaluates the team's controllers, with identical results.

- :class:`VectorisedTeam` (default): all N robots at once in this process, calling the
  law's stage functions with the robot on axis 0 and each receiver's heard broadcasts in
  the padded layout.
- :class:`HostedTeam`: one :class:`~formation_ctrl.runner.robot_node.RobotNode` per robot on
  a lock-step host (:mod:`formation_ctrl.nodes`): in this process, or one OS process per
  robot (``--processes``), exchanging the messages of equations.md §6.

Both are given exactly what the channel delivered (:class:`formation_ctrl.sensing.HeardStates`)
and both apply :mod:`formation_ctrl.physical` the same way, so they agree to rounding.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from formation_ctrl.control import Gains, RobotDims
from formation_ctrl.control.kernel import Kernel
from formation_ctrl.control.kernel_team import received_law
from formation_ctrl.control.neighbours import Neighbours
from formation_ctrl.control.stage_one import stage_one
from formation_ctrl.control.stage_two import gather_stage_one, stage_two
from formation_ctrl.control.team import TeamLaw
from formation_ctrl.nodes import ControllerSpec, InProcessHost, ProcessHost
from formation_ctrl.physical import AdaptationOptions, adaptation_rate, limit_torque
from formation_ctrl.reference import ReferenceSample
from formation_ctrl.runner.robot_node import (
    ONE_WIDTH,
    OUTPUT_FIELDS,
    REF_WIDTH,
    STATE_WIDTH,
    RobotNode,
    pack_reference,
)
from formation_ctrl.sensing import HeardStates


@dataclass(frozen=True)
class TeamTick:
    """The team's control for one tick, robot on axis 0 (see
    :data:`~formation_ctrl.runner.robot_node.OUTPUT_FIELDS`)."""

    tau: np.ndarray
    tau_requested: np.ndarray
    saturated: np.ndarray
    theta_hat: np.ndarray
    rate: np.ndarray
    alpha_phi: np.ndarray
    alpha_v: np.ndarray
    alpha_w: np.ndarray
    phi_e: np.ndarray


@dataclass(frozen=True)
class TeamSetup:
    """What the controllers of a team are built from (never the true parameters)."""

    offsets: np.ndarray
    dims: RobotDims
    gains: Gains
    theta_hat0: np.ndarray
    torque_limit: float | None
    adaptation: AdaptationOptions
    control_dt: float
    names: tuple[str, ...]
    kernel: Kernel | None = None  # the law's implementation (control.kernel.resolve_kernel)


class VectorisedTeam:
    """All controllers in one evaluation (the in-process default): one compiled call
    (:func:`~formation_ctrl.control.kernel_team.received_law`, straight on the channel's
    arrays) or the vectorised numpy stages, by ``setup.kernel`` (the attribute ``kernel``
    says which)."""

    def __init__(self, setup: TeamSetup) -> None:
        self.setup = setup
        n = setup.offsets.shape[0]
        self._rows = np.arange(n)
        self._law = TeamLaw(setup.gains, setup.dims, n, setup.kernel)  # its team constants
        self.kernel: Kernel = self._law.kernel
        self._offsets = np.array(setup.offsets, dtype=float, order="C")
        self.theta_hat = np.array(setup.theta_hat0, dtype=float)
        self._rate = np.zeros_like(self.theta_hat)

    def tick(
        self, heard: HeardStates, pose: np.ndarray, vel: np.ndarray, ref: ReferenceSample
    ) -> TeamTick:
        s = self.setup
        if self._law.constants is not None:
            f = received_law(
                self._law.constants, pose, vel, self.theta_hat, self._offsets, heard.heard.index,
                heard.pose, heard.vel, ref,
            )  # fmt: skip
        else:
            f = self._numpy_law(heard, pose, vel, ref)
        tau, saturated = limit_torque(f["tau"], s.torque_limit)
        self._rate = adaptation_rate(
            f["theta_hat_dot"], self.theta_hat, saturated, s.adaptation, s.control_dt
        )
        return TeamTick(  # theta_hat itself: advance() rebinds it, never writes into it
            tau=tau, tau_requested=f["tau"], saturated=saturated, theta_hat=self.theta_hat,
            rate=self._rate, alpha_phi=f["alpha_phi"], alpha_v=f["alpha_v"],
            alpha_w=f["alpha_w"], phi_e=f["phi_e"],
        )  # fmt: skip

    def _numpy_law(
        self, heard: HeardStates, pose: np.ndarray, vel: np.ndarray, ref: ReferenceSample
    ) -> dict[str, np.ndarray]:
        """The vectorised numpy stages on exchange 1 as received (``kernel="numpy"``)."""
        g, s, law = self.setup.gains, self.setup, self._law
        mask = heard.heard.mask
        index = np.where(mask, heard.heard.index, 0)
        a, b = g.pair_ab(self._rows[:, None], index)
        nb = Neighbours(
            mask=mask, q=heard.pose[..., :2], phi=heard.pose[..., 2],
            v=heard.vel[..., 0], w=heard.vel[..., 1], a=a, b=b,
        )  # fmt: skip
        s1 = stage_one(pose, vel, s.offsets, nb, ref, law.k0, g.psi_fn, g.bump_fn)
        two = gather_stage_one(s1, index, mask)
        s2 = stage_two(
            s1, vel, nb, two, self.theta_hat, ref, law.k0,
            k=law.k, L=law.L, Gamma=law.Gamma, r=law.r, b=law.b,
        )  # fmt: skip
        return {"tau": s2.tau, "theta_hat_dot": s2.theta_hat_dot, "alpha_phi": s1.alpha_phi,
                "alpha_v": s1.alpha_v, "alpha_w": s2.alpha_w, "phi_e": s1.phi_ie}  # fmt: skip

    def advance(self, dt: float) -> None:
        """theta_hat += dt * rate: the discrete-time counterpart of (46), as RobotNode does."""
        self.theta_hat = self.theta_hat + dt * self._rate

    def close(self) -> None:
        """Nothing to release."""


def _bounds(lengths: np.ndarray) -> np.ndarray:
    """Where each robot's message starts in one flat buffer, and where the last ends."""
    bounds = np.zeros(lengths.shape[0] + 1, dtype=np.intp)
    np.cumsum(lengths, out=bounds[1:])
    return bounds


def _stage_one_gather(count: np.ndarray) -> np.ndarray:
    """Indices into ``[REF, N own STATEs, the heard STATE rows receiver-major]`` that
    make every robot's stage-one message ``[REF, own STATE, heard STATEs]`` back to back
    (one gather instead of a concatenate per robot)."""
    n, head = count.shape[0], REF_WIDTH + STATE_WIDTH
    lengths = head + STATE_WIDTH * count
    robot = np.repeat(np.arange(n), lengths)
    p = np.arange(robot.shape[0]) - np.repeat(_bounds(lengths)[:-1], lengths)  # in its message
    heard_start = REF_WIDTH + STATE_WIDTH * n + STATE_WIDTH * (np.cumsum(count) - count)
    own = REF_WIDTH + STATE_WIDTH * robot + (p - REF_WIDTH)
    return np.where(p < REF_WIDTH, p, np.where(p < head, own, heard_start[robot] + (p - head)))


_WARM_UP = ["formation_ctrl.runner.node_warmup"]
"""What the fork server of the worker processes imports first: it loads the compiled law
once for every worker (:mod:`formation_ctrl.runner.node_warmup`)."""


class HostedTeam:
    """One :class:`RobotNode` per robot on a lock-step host (in-process or processes)."""

    def __init__(self, setup: TeamSetup, processes: bool, timeout: float = 5.0) -> None:
        self.setup = setup
        n = setup.offsets.shape[0]
        specs = [
            ControllerSpec(
                RobotNode,
                (i, setup.offsets[i], setup.dims.row(i), setup.gains, setup.theta_hat0[i],
                 setup.torque_limit, setup.adaptation, setup.control_dt, setup.kernel),
            )
            for i in range(n)
        ]  # fmt: skip
        self._senders = np.arange(n, dtype=float)[:, None]
        if processes:
            self.host = ProcessHost(specs, names=setup.names, timeout=timeout, preload=_WARM_UP)
        else:
            self.host = InProcessHost(specs, names=setup.names)

    def tick(
        self, heard: HeardStates, pose: np.ndarray, vel: np.ndarray, ref: ReferenceSample
    ) -> TeamTick:
        """Exchange 1 and 2 in the fixed layouts of :mod:`~formation_ctrl.runner.robot_node`:
        robot i gets its own state and, row by row, the broadcasts it heard."""
        mask, count = heard.heard.mask, heard.heard.count
        senders = heard.heard.index[mask]  # every receiver's senders, receiver-major
        own = np.hstack([self._senders, pose, vel, self.setup.offsets])
        received = np.hstack(
            [senders[:, None].astype(float), heard.pose[mask], heard.vel[mask], heard.offset[mask]]
        )
        source = np.concatenate([pack_reference(ref), own.ravel(), received.ravel()])
        ones = self.host.call_vectors("stage_one", source[_stage_one_gather(count)],
                                      _bounds(REF_WIDTH + STATE_WIDTH * (count + 1)))  # fmt: skip
        out = self.host.call_vectors("stage_two", ones[senders].ravel(), _bounds(ONE_WIDTH * count))
        f = {name: out[:, cols] for name, cols in OUTPUT_FIELDS.items()}
        return TeamTick(
            tau=f["tau"], tau_requested=f["tau_requested"], saturated=f["saturated"][:, 0] != 0.0,
            theta_hat=f["theta_hat"], rate=f["rate"], alpha_phi=f["alpha_phi"][:, 0],
            alpha_v=f["alpha_v"][:, 0], alpha_w=f["alpha_w"][:, 0], phi_e=f["phi_e"][:, 0],
        )  # fmt: skip

    def advance(self, dt: float) -> None:
        self.host.advance(dt, [None] * len(self.setup.names))

    def close(self) -> None:
        self.host.close()
