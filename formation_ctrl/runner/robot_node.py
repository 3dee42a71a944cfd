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
from formation_ctrl.jit import jit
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


def pack_observations(obs: TeamObservation) -> tuple[np.ndarray, np.ndarray]:
    """Every robot's ``OBS`` back to back and the bounds of each in the flat buffer (one
    compiled pass over the team, :func:`_pack_observations`; the host does it every tick)."""
    nb, ob = obs.neighbours, obs.obstacles
    n = obs.pose.shape[0]
    head = np.concatenate([[obs.t], pack_reference(obs.ref)])
    if ob is None:  # a world without obstacles: every robot's o = 0
        ob_index, ob_point, ob_distance = np.zeros((n, 0)), np.zeros((n, 0, 2)), np.zeros((n, 0))
    else:
        ob_index, ob_point, ob_distance = ob.index, ob.point, ob.distance
    return _pack_observations(
        head,
        _floats(obs.pose),
        _floats(obs.vel),
        _indices(nb.index),
        _floats(nb.pose),
        _floats(nb.vel),
        _floats(nb.offset),
        _indices(ob_index),
        _floats(ob_point),
        _floats(ob_distance),
    )


def _floats(a: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=np.float64)


def _indices(a: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=np.intp)


@jit
def _senders(index: np.ndarray) -> np.ndarray:
    """Per robot the number of senders (entries >= 0) of a padded ``index`` (N, K): its
    first that many slots are taken (the senders come first)."""
    n, k = index.shape
    counts = np.zeros(n, dtype=np.intp)
    for i in range(n):
        for j in range(k):
            if index[i, j] >= 0:
                counts[i] += 1
    return counts


@jit
def _bounds(lengths: np.ndarray) -> np.ndarray:
    """Where each robot's vector starts in one flat buffer, and where the last ends
    (``lengths`` (N,) int; also called from Python)."""
    bounds = np.zeros(lengths.shape[0] + 1, dtype=np.intp)
    for i in range(lengths.shape[0]):
        bounds[i + 1] = bounds[i] + lengths[i]
    return bounds


@jit
def _pack_observations(
    head, pose, vel, index, nb_pose, nb_vel, nb_offset, ob_index, ob_point, ob_distance
):
    """``OBS`` of every robot (module docstring) into one flat buffer: ``head`` the
    ``[t, REF]`` all share, the neighbours' slots (N, K, ...) and the obstacles' (N, Ko,
    ...) in the padded layout; (flat, bounds)."""
    n = pose.shape[0]
    c, o = _senders(index), _senders(ob_index)
    bounds = _bounds(_HEAD + 2 + STATE_WIDTH * c + OBSTACLE_WIDTH * o)
    flat = np.empty(bounds[n])
    for i in range(n):
        at = bounds[i]
        flat[at : at + head.shape[0]] = head
        at += head.shape[0]
        flat[at : at + 3] = pose[i]
        flat[at + 3 : at + 5] = vel[i]
        at += 5
        flat[at] = c[i]
        at += 1
        for k in range(c[i]):
            flat[at] = index[i, k]
            flat[at + 1 : at + 4] = nb_pose[i, k]
            flat[at + 4 : at + 6] = nb_vel[i, k]
            flat[at + 6 : at + 8] = nb_offset[i, k]
            at += STATE_WIDTH
        flat[at] = o[i]
        at += 1
        for k in range(o[i]):
            flat[at] = ob_index[i, k]
            flat[at + 1 : at + 3] = ob_point[i, k]
            flat[at + 3] = ob_distance[i, k]
            at += OBSTACLE_WIDTH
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
    """Every robot's ``MSG`` back to back and their bounds (one compiled pass, as
    :func:`pack_observations`)."""
    if messages is None:
        return np.full(n, -1.0), _bounds(np.ones(n, dtype=np.intp))
    return _pack_messages(_indices(messages.index), _floats(messages.data))


@jit
def _pack_messages(index, data):
    """``MSG`` of every robot from the padded exchange 2: ``index`` (N, K), ``data``
    (N, K, m); (flat, bounds)."""
    n, m = index.shape[0], data.shape[2]
    c = _senders(index)
    bounds = _bounds(2 + (1 + m) * c)
    flat = np.empty(bounds[n])
    for i in range(n):
        at = bounds[i]
        flat[at] = c[i]
        flat[at + 1] = m
        at += 2
        for k in range(c[i]):
            flat[at] = index[i, k]
            flat[at + 1 : at + 1 + m] = data[i, k]
            at += 1 + m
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
    return rows.ravel().copy(), _bounds(np.full(rows.shape[0], rows.shape[1], dtype=np.intp))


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
