"""One robot's controller as a lock-step host serves it: in this process, or in a process
of its own (``--processes``), exchanging fixed-layout float64 vectors.

A :class:`RobotNode` builds robot i's :class:`~formation_ctrl.controllers.Controller`
(from its :class:`~formation_ctrl.controllers.registry.ControllerRef`, so that a worker
process resolves the class itself) and answers the two requests of a tick. Its messages
are flat float64 vectors, sent between processes as raw bytes (never unpickled:
:mod:`formation_ctrl.nodes.worker`); indices travel as floats (exact below 2**53):

- an observation: ``OBS = [t, REF (12), pose (3), vel (2), k, k rows of
  [sender, x, y, phi, v, w, l_x, l_y], o, o rows of [obstacle id, point x, point y,
  distance]]`` (what the channel delivered, and the obstacles the robot sensed);
- a reference sample: ``REF = [q_od (2), q_od_dot (2), q_od_ddot (2), phi_od, phi_od_dot,
  phi_od_ddot, u_od, u_od_dot, u_od_ddot]``;
- the broadcast reply: ``[1, data (m)]``, or ``[0]`` for None;
- messages heard: ``MSG = [k, m, k rows of [sender, data (m)]]``, or ``[-1]`` for None;
- the step reply: ``[tau (2), the series flattened in the order of series_layout()]``;
- with the velocity face (a level-1 safety filter, docs/safety.md), ``velocity_command``
  answers ``MSG`` with ``[v, w]`` and ``track`` answers ``[v, w]`` (the filtered command)
  with the step reply.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from formation_ctrl.controllers.base import (
    Messages,
    NeighbourStates,
    Observation,
    RobotInfo,
    SensedObstacles,
    TeamMessages,
    TeamObservation,
)
from formation_ctrl.controllers.exchange import call, checked_torque
from formation_ctrl.controllers.registry import ControllerRef
from formation_ctrl.reference import ReferenceSample

REF_WIDTH = 12
STATE_WIDTH = 8
OBSTACLE_WIDTH = 4
_HEAD = 1 + REF_WIDTH + 5  # t, REF, pose, vel


def pack_reference(ref: ReferenceSample) -> np.ndarray:
    """``REF`` of the module docstring."""
    return np.concatenate(
        [
            ref.q_od,
            ref.q_od_dot,
            ref.q_od_ddot,
            [ref.phi_od, ref.phi_od_dot, ref.phi_od_ddot, ref.u_od, ref.u_od_dot, ref.u_od_ddot],
        ]
    )


def unpack_reference(a: np.ndarray) -> ReferenceSample:
    """The :class:`ReferenceSample` that :func:`pack_reference` packed into ``a``."""
    return ReferenceSample(
        q_od=a[0:2],
        q_od_dot=a[2:4],
        q_od_ddot=a[4:6],
        phi_od=float(a[6]),
        phi_od_dot=float(a[7]),
        phi_od_ddot=float(a[8]),
        u_od=float(a[9]),
        u_od_dot=float(a[10]),
        u_od_ddot=float(a[11]),
    )


def _first(index: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per robot the number of senders (entries >= 0) of a padded ``index`` (N, K), and
    the (N, K) mask of its first that many slots (the senders come first)."""
    counts = np.count_nonzero(index >= 0, axis=1)
    return counts, np.arange(index.shape[1]) < counts[:, None]


def _scatter(flat: np.ndarray, at: np.ndarray, widths: np.ndarray, values: np.ndarray) -> None:
    """Write robot i's ``widths[i]`` consecutive ``values`` (all robots back to back) into
    ``flat`` from ``at[i]`` on."""
    total = int(widths.sum())
    if total == 0:
        return
    begin = np.cumsum(widths) - widths
    flat[np.repeat(at - begin, widths) + np.arange(total)] = values


def pack_observations(obs: TeamObservation) -> tuple[np.ndarray, np.ndarray]:
    """Every robot's ``OBS`` back to back and the bounds of each in the flat buffer (one
    vectorised gather for the team, not a loop over robots)."""
    nb, ob = obs.neighbours, obs.obstacles
    n = obs.pose.shape[0]
    c, taken = _first(nb.index)
    rows = np.concatenate([nb.index[..., None], nb.pose, nb.vel, nb.offset], axis=2)[taken]
    if ob is None:
        o, sensed = np.zeros(n, dtype=np.intp), np.zeros((0, OBSTACLE_WIDTH))
    else:
        o, kept = _first(ob.index)
        sensed = np.concatenate([ob.index[..., None], ob.point, ob.distance[..., None]], axis=2)
        sensed = sensed[kept]
    lengths = _HEAD + 2 + STATE_WIDTH * c + OBSTACLE_WIDTH * o
    bounds = _bounds(lengths)
    flat = np.empty(int(bounds[-1]))
    start = bounds[:-1]
    head = np.concatenate([[obs.t], pack_reference(obs.ref)])
    fixed = np.column_stack([np.broadcast_to(head, (n, head.shape[0])), obs.pose, obs.vel])
    flat[start[:, None] + np.arange(_HEAD)] = fixed
    flat[start + _HEAD] = c
    _scatter(flat, start + _HEAD + 1, STATE_WIDTH * c, rows.ravel())
    after = start + _HEAD + 1 + STATE_WIDTH * c
    flat[after] = o
    _scatter(flat, after + 1, OBSTACLE_WIDTH * o, sensed.ravel())
    return flat, bounds


def unpack_observation(a: np.ndarray) -> Observation:
    """The :class:`Observation` of an ``OBS`` vector (its arrays are views of ``a``)."""
    c = int(a[_HEAD])
    end = _HEAD + 1 + STATE_WIDTH * c
    rows = a[_HEAD + 1 : end].reshape(c, STATE_WIDTH)
    heard = NeighbourStates(
        index=rows[:, 0].astype(np.intp), pose=rows[:, 1:4], vel=rows[:, 4:6], offset=rows[:, 6:8]
    )
    sensed = a[end + 1 :].reshape(int(a[end]), OBSTACLE_WIDTH)
    obstacles = SensedObstacles(
        index=sensed[:, 0].astype(np.intp), point=sensed[:, 1:3], distance=sensed[:, 3]
    )
    return Observation(
        t=float(a[0]),
        pose=a[1 + REF_WIDTH : 4 + REF_WIDTH],
        vel=a[4 + REF_WIDTH : _HEAD],
        ref=unpack_reference(a[1 : 1 + REF_WIDTH]),
        neighbours=heard,
        obstacles=obstacles,
    )


def pack_messages(messages: TeamMessages | None, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Every robot's ``MSG`` back to back and their bounds (vectorised as
    :func:`pack_observations`)."""
    if messages is None:
        return np.full(n, -1.0), _bounds([1] * n)
    m = messages.data.shape[2]
    c, taken = _first(messages.index)
    rows = np.concatenate([messages.index[..., None], messages.data], axis=2)[taken]
    bounds = _bounds(2 + (1 + m) * c)
    flat = np.empty(int(bounds[-1]))
    start = bounds[:-1]
    flat[start] = c
    flat[start + 1] = m
    _scatter(flat, start + 2, (1 + m) * c, rows.ravel())
    return flat, bounds


def unpack_messages(a: np.ndarray) -> Messages | None:
    """The :class:`Messages` of a ``MSG`` vector (None for ``[-1]``)."""
    if a[0] < 0:
        return None
    c, m = int(a[0]), int(a[1])
    rows = a[2:].reshape(c, 1 + m)
    return Messages(index=rows[:, 0].astype(np.intp), data=rows[:, 1:])


def pack_rows(rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Every robot's row of ``rows`` (N, m) back to back (e.g. the velocity commands
    ``track`` gets) and their bounds."""
    rows = np.ascontiguousarray(rows, dtype=float)
    return rows.ravel().copy(), _bounds([rows.shape[1]] * rows.shape[0])


def _bounds(lengths: Sequence[int]) -> np.ndarray:
    """Where each robot's vector starts in one flat buffer, and where the last ends."""
    bounds = np.zeros(len(lengths) + 1, dtype=np.intp)
    np.cumsum(lengths, out=bounds[1:])
    return bounds


class RobotNode:
    """Robot ``robot.index``'s controller (class from ``ref``) behind the vector requests."""

    def __init__(
        self, ref: ControllerRef, robot: RobotInfo, params: dict[str, Any], name: str
    ) -> None:
        self.name, self.kind = name, ref.label
        self.controller = ref.load()(robot, params)
        self._obs: Observation | None = None
        self._layout: list[tuple[str, int]] | None = None

    def broadcast(self, packed: np.ndarray) -> np.ndarray:
        """``OBS`` -> ``[1, data]`` or ``[0]``."""
        self._obs = unpack_observation(packed)
        sent = call(self.controller, "broadcast", self.name, self.kind, self._obs)
        if sent is None:
            return np.zeros(1)
        return np.concatenate([[1.0], np.asarray(sent, dtype=float).ravel()])

    def step(self, packed: np.ndarray) -> np.ndarray:
        """``MSG`` -> ``[tau (2), series]``."""
        tau = call(
            self.controller, "step", self.name, self.kind, self._obs, unpack_messages(packed)
        )
        return self._reply(checked_torque(tau, self.name, self.kind))

    def velocity_command(self, packed: np.ndarray) -> np.ndarray:
        """``MSG`` -> ``[v, w]`` (the controller's velocity face)."""
        messages = unpack_messages(packed)
        vel = call(self.controller, "velocity_command", self.name, self.kind, self._obs, messages)
        return checked_torque(vel, self.name, self.kind, "velocity_command", "velocity command")

    def track(self, packed: np.ndarray) -> np.ndarray:
        """``[v, w]`` -> ``[tau (2), series]``."""
        tau = call(self.controller, "track", self.name, self.kind, self._obs, packed.copy())
        return self._reply(checked_torque(tau, self.name, self.kind, "track"))

    def _reply(self, tau: np.ndarray) -> np.ndarray:
        series = call(self.controller, "series", self.name, self.kind)
        values = [np.atleast_1d(np.asarray(series[name], dtype=float)).ravel() for name in series]
        if self._layout is None:
            self._layout = [(name, v.shape[0]) for name, v in zip(series, values, strict=True)]
        return np.concatenate([tau, *values])

    def series_layout(self) -> list[tuple[str, int]]:
        """The names and widths of the series in the step reply (after the first step)."""
        return list(self._layout or [])
