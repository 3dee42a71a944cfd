"""Imported by the fork server of ``--processes`` runs of the ``do2008`` controller, never
by the runner itself: one tick of two made-up robots' :class:`~formation_ctrl.runner.
robot_node.RobotNode` s loads the compiled law (:mod:`formation_ctrl.control.compiled`,
numba's on-disk cache) into the fork server, so that every worker forked from it starts
with the law loaded (and the compiled actuator limit and projection of
:mod:`formation_ctrl.deviations`).

Without it each worker loads (or compiles) the law in its first tick: measured 0.5–1 s of
CPU per worker, 10 workers on 2 cores ≈ 4–8 s for the first tick, past the 5 s a request
may take (the run stops with "no reply … (hung)"). Compiled code is specialised by
argument types, so the tick covers both forms of the pair gains ``a_ij, b_ij`` (a scalar
for the team, or an (N, N) matrix) and a robot that hears one neighbour and one that hears
none; a type it does not cover is compiled by the worker that first needs it.
"""

from __future__ import annotations

import numpy as np

from formation_ctrl.control import Gains
from formation_ctrl.control.gains import N_THETA
from formation_ctrl.controllers.base import (
    RobotInfo,
    TeamMessages,
    TeamNeighbours,
    TeamObservation,
)
from formation_ctrl.controllers.registry import ControllerRef
from formation_ctrl.deviations import AdaptationOptions
from formation_ctrl.reference import ReferenceSample
from formation_ctrl.runner.robot_node import RobotNode, pack_messages, pack_observations

_REF = ReferenceSample(
    q_od=np.zeros(2),
    q_od_dot=np.array([1.0, 0.0]),
    q_od_ddot=np.zeros(2),
    phi_od=0.0,
    phi_od_dot=0.0,
    phi_od_ddot=0.0,
    u_od=1.0,
    u_od_dot=0.0,
    u_od_ddot=0.0,
)


def _tick(pair_gains: float | np.ndarray) -> None:
    """Robot 0 hears robot 1 at 3 m (inside b_ij = 5 m), robot 1 hears nobody."""
    gains = Gains(
        k0=1.0,
        k=1.0,
        L=np.eye(2),
        Gamma=np.eye(N_THETA),
        a_ij=pair_gains,
        b_ij=5.0 * np.ones_like(pair_gains) if np.ndim(pair_gains) else 5.0,
    )
    offsets = np.array([[0.0, 0.0], [0.0, 3.0]])
    projection = AdaptationOptions(
        freeze_while_saturated=True, lower=np.zeros(N_THETA), upper=np.full(N_THETA, 2.0)
    )
    ref = ControllerRef("do2008")
    nodes = [  # robot 0: the actuator limit and the projection (compiled in deviations)
        RobotNode(
            ref,
            RobotInfo(i, f"robot {i}", offsets[i], 0.1, 0.2, 1.0, 5.0, limit, 0.01),
            {
                "gains": gains,
                "theta_hat0": np.ones(N_THETA),
                "adaptation": options,
                "backend": "compiled",
            },
            f"robot {i}",
        )
        for i, (limit, options) in enumerate(((1.0, projection), (None, AdaptationOptions())))
    ]
    pose = np.array([[0.1, 0.0, 0.2], [0.1, 3.0, 0.2]])
    vel = np.array([[1.0, 0.0], [1.0, 0.0]])
    index = np.array([[1], [-1]])
    heard = TeamNeighbours(
        index=index, pose=pose[[1, 0], None], vel=vel[[1, 0], None], offset=offsets[[1, 0], None]
    )  # robot 0 hears 1 (slot 0 of each)
    flat, bounds = pack_observations(TeamObservation(0.0, pose, vel, _REF, heard))
    sent = [node.broadcast(flat[bounds[i] : bounds[i + 1]]) for i, node in enumerate(nodes)]
    data = np.zeros((2, 1, 4))
    data[0, 0] = sent[1][1:]
    flat, bounds = pack_messages(TeamMessages(index, data), 2)
    for i, node in enumerate(nodes):
        node.step(flat[bounds[i] : bounds[i + 1]])


def warm_up() -> None:
    """Run :func:`_tick` with team-wide and with per-pair gains ``a_ij``, ``b_ij``."""
    with np.errstate(all="ignore"):
        _tick(1.0)
        _tick(np.ones((2, 2)))


warm_up()
