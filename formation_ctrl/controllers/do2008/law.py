"""The law of [Do2008] for M robots of a team: stage one as the broadcast, stage two as the
step (eq. 15-46), on the padded layout — what both faces of the ``do2008`` controller run.

:class:`LawRows` holds robots ``indices``' constants (their gains, dimensions, offsets)
and estimates theta_hat; :meth:`LawRows.broadcast` runs Stage I (eq. 15-30 and the first
line of 42) and returns each robot's exchange-2 message ``[alpha_v, alpha_v_dot, c_x, c_y]``
(``c = phi_ie g_i``, eq. 46; derivation.md §6), :meth:`LawRows.step` runs Stage II (eq. 38,
42, 43, 46) on the messages heard. The per-robot face has M = 1, the team face M = N: the
same stage functions (:mod:`.backend`) on the same numbers. The exchange between the two
is the runner's (:func:`formation_ctrl.controllers.exchange.exchange`).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from formation_ctrl.control.neighbours import PaddedNeighbours
from formation_ctrl.control.stage_one import StageOne
from formation_ctrl.control.stage_two import StageOneHeard, StageTwo
from formation_ctrl.controllers.base import RobotInfo, TeamNeighbours
from formation_ctrl.controllers.do2008.backend import STAGES, Stages, resolve_backend
from formation_ctrl.controllers.do2008.params import Do2008Params
from formation_ctrl.deviations import compose
from formation_ctrl.errors import FormationCtrlError
from formation_ctrl.reference import ReferenceSample

MESSAGE_WIDTH = 4
"""The exchange-2 message: ``[alpha_v, alpha_v_dot, c_x, c_y]``."""


class LawRows:
    """Robots ``robots``' law (M of them, in that order) with the team's ``params``."""

    def __init__(self, robots: Sequence[RobotInfo], params: Do2008Params) -> None:
        g = params.gains
        self.gains = g
        self.indices = np.array([r.index for r in robots], dtype=np.intp)
        self.backend = resolve_backend(params.backend, g)
        self.stages = STAGES[self.backend]
        M = len(robots)
        self.k0 = float(g.k0)
        self.k = np.array(np.broadcast_to(g.robot_k(self.indices), (M,)), dtype=float)
        self.L = np.array([g.robot_L(i) for i in self.indices], dtype=float).reshape(M, 2, 2)
        self.Gamma = np.array([g.robot_Gamma(i) for i in self.indices], dtype=float).reshape(
            M, *g.Gamma.shape[-2:]
        )
        self.r = np.array([r.r for r in robots], dtype=float)
        self.b = np.array([r.b for r in robots], dtype=float)
        self.offsets = np.array([r.offset for r in robots], dtype=float).reshape(M, 2)
        self.torque_limit = robots[0].torque_limit if robots else None
        self.control_dt = robots[0].control_dt if robots else None
        self.adaptation = params.adaptation
        self.deviations = compose(self.torque_limit, params.adaptation)
        self.theta_hat = params.theta_hat0_of(self.indices)
        self.used = self.theta_hat
        """The estimate the last step used (theta_hat moves on after it)."""
        self.rate = np.zeros_like(self.theta_hat)
        """The update actually applied at the last step (eq. 46 unless an option changed it)."""
        self._unsaturated = np.zeros(M, dtype=bool)
        self._workspaces: dict[tuple[int, int], object] = {}
        self._shared_ab: dict[tuple[int, ...], tuple[np.ndarray, np.ndarray]] = {}
        self.s1: StageOne | None = None
        self.s2: StageTwo | None = None
        self._tick: tuple[object, PaddedNeighbours, np.ndarray, ReferenceSample] | None = None

    def broadcast(
        self, pose: np.ndarray, vel: np.ndarray, heard: TeamNeighbours, ref: ReferenceSample
    ) -> np.ndarray:
        """Stage I from exchange 1 (``heard``, M rows): the (M, 4) exchange-2 messages."""
        mask = heard.mask
        a, b = self._pair_ab(heard.index, mask)
        nb = PaddedNeighbours(
            mask=mask,
            q=heard.pose[..., :2],
            phi=heard.pose[..., 2],
            v=heard.vel[..., 0],
            w=heard.vel[..., 1],
            a=a,
            b=b,
        )
        g = self.gains
        stages = self._stages_for(mask.shape)
        s1 = stages.stage_one(pose, vel, self.offsets, nb, ref, self.k0, g.psi_fn, g.bump_fn)
        self.s1, self._tick = s1, (stages, nb, vel, ref)
        message = np.empty((s1.alpha_v.shape[0], MESSAGE_WIDTH))
        message[:, 0], message[:, 1], message[:, 2:] = s1.alpha_v, s1.alpha_v_dot, s1.c
        return message

    def _stages_for(self, shape: tuple[int, int]) -> Stages:
        """The stages for M robots and K slots: the backend's workspace for that K (kept),
        or its functions."""
        if self.stages.workspace is None:
            return self.stages
        ws = self._workspaces.get(shape)
        if ws is None:
            ws = self._workspaces[shape] = self.stages.workspace(*shape)
        return ws

    def _pair_ab(self, index: np.ndarray, mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``a_ij, b_ij`` (eq. 22) of each neighbour slot: one pair of constant arrays per
        slot count when every pair shares them, else looked up (padding: the pair (i, 0))."""
        if self.gains.a_ij.ndim or self.gains.b_ij.ndim:
            return self.gains.pair_ab(self.indices[:, None], np.where(mask, index, 0))
        shared = self._shared_ab.get(index.shape)
        if shared is None:
            shared = self._shared_ab[index.shape] = self.gains.pair_ab(index, index)
        return shared

    def step(self, data: np.ndarray) -> np.ndarray:
        """Stage II from exchange 2, ``data`` (M, K, 4) the messages in the slots of this
        tick's neighbours: the (M, 2) torques the law asks for [N m]. Applies the
        deviations (:func:`formation_ctrl.deviations.compose`) and, in sampled control,
        moves theta_hat on by ``control_dt`` (forward Euler of eq. 46, the estimate of the
        next tick)."""
        if self._tick is None:
            raise FormationCtrlError("do2008: step called before broadcast")
        stages, nb, vel, ref = self._tick
        heard = StageOneHeard(alpha_v=data[..., 0], alpha_v_dot=data[..., 1], c=data[..., 2:4])
        s2 = stages.stage_two(
            self.s1,
            vel,
            nb,
            heard,
            self.theta_hat,
            ref,
            self.k0,
            k=self.k,
            L=self.L,
            Gamma=self.Gamma,
            r=self.r,
            b=self.b,
        )
        self.s2, self._tick = s2, None
        saturated = (  # what the runner's limit will clip (the anti-windup freeze reads it)
            self.deviations.torque(s2.tau)[1]
            if self.adaptation.freeze_while_saturated
            else self._unsaturated
        )
        self.rate = np.array(  # a copy: a workspace's theta_hat_dot is overwritten
            self.deviations.rate(s2.theta_hat_dot, self.theta_hat, saturated, self.control_dt)
        )
        self.used = self.theta_hat
        if self.control_dt is not None:  # continuous time: the integrator owns theta_hat
            self.theta_hat = self.theta_hat + self.control_dt * self.rate
        return s2.tau.copy()  # a workspace's tau is overwritten by the next tick

    def series(self) -> dict[str, np.ndarray]:
        """``theta_hat`` (M, 8) the estimate used; ``alpha`` (M, 3) alpha_phi, alpha_v
        (eq. 30), alpha_w (eq. 38) of the last step; ``phi_ie`` (M, 1) phi_i - alpha_phi_i
        (eq. 15, not wrapped), which Stage I computes anyway."""
        if self.s1 is None or self.s2 is None:
            return {}
        alpha = np.empty((self.s1.alpha_phi.shape[0], 3))
        alpha[:, 0], alpha[:, 1], alpha[:, 2] = self.s1.alpha_phi, self.s1.alpha_v, self.s2.alpha_w
        return {"theta_hat": self.used, "alpha": alpha, "phi_ie": self.s1.phi_ie[:, None].copy()}


SERIES_COLUMNS = {
    "theta_hat": tuple(f"theta_hat_{k}" for k in range(8)),
    "alpha": ("alpha_phi", "alpha_v", "alpha_w"),
    "phi_ie": ("phi_ie",),
}
"""Column names of the law's series."""
