"""The control tick's two exchanges, written once for every controller.

Every tick, for every controller kind and every way of running it (architecture.md):
every robot's ``broadcast`` first, then each broadcast routed to the robots that heard its
sender this tick (exchange 2 of derivation.md §6), then every robot's ``step``.
:func:`exchange` does this for a :class:`~formation_ctrl.controllers.base.TeamController`:
a kind's own team face, :class:`PerRobotTeam` (its per-robot objects in this process), or
the runner's host of one OS process per robot.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from formation_ctrl.controllers.base import (
    Controller,
    ControllerError,
    Messages,
    NeighbourStates,
    Observation,
    SensedObstacles,
    TeamController,
    TeamMessages,
    TeamObservation,
    TeamVelocityCommand,
)
from formation_ctrl.jit import jit


def route(index: np.ndarray, sent: np.ndarray) -> TeamMessages:
    """Exchange 2: slot ``(i, k)`` gets robot ``index[i, k]``'s broadcast ``sent`` (N, m);
    padded slots (-1) get zeros, never another robot's values. IndexError for a sender
    that ``sent`` has no row of. One compiled pass over the slots (the runner calls it
    every tick, docs/performance.md)."""
    index = np.ascontiguousarray(index)
    sent = np.ascontiguousarray(sent, dtype=float)
    if sent.ndim != 2:
        raise ValueError(f"route: broadcasts must have shape (N, m), got {sent.shape}")
    data = np.empty((*index.shape, sent.shape[1]))
    _route_into(index, sent, data)
    return TeamMessages(index=index, data=data)


@jit
def _route_into(index, sent, data):
    """``data[i, k] = sent[index[i, k]]`` on real slots, zeros on padding (index < 0)."""
    n = sent.shape[0]
    for i in range(index.shape[0]):
        for k in range(index.shape[1]):
            j = index[i, k]
            if j < 0:
                data[i, k, :] = 0.0
            elif j >= n:
                raise IndexError("route: a slot names a sender without a broadcast")
            else:
                data[i, k, :] = sent[j, :]


def exchange(team: TeamController, obs: TeamObservation) -> np.ndarray:
    """One tick of ``team``: broadcast, route, step; the (N, 2) torques it returns."""
    return team.step(obs, broadcast_messages(team, obs))


def exchange_velocity(team: TeamVelocityCommand, obs: TeamObservation) -> np.ndarray:
    """One tick's first half for a team with the velocity face: broadcast, route, the
    (N, 2) velocity commands [v, w] (the runner's filter then calls ``team.track``)."""
    return team.velocity_command(obs, broadcast_messages(team, obs))


def broadcast_messages(team: TeamController, obs: TeamObservation) -> TeamMessages | None:
    """Exchange 2 of a tick: every robot's broadcast routed to the robots that heard it
    (None: nobody broadcasts)."""
    sent = team.broadcast(obs)
    return None if sent is None else route(obs.neighbours.index, np.asarray(sent, float))


_NO_OBSTACLES = SensedObstacles()
"""Every robot's obstacles until the world has some (immutable: one instance serves all)."""


def robot_observations(obs: TeamObservation) -> list[Observation]:
    """Every robot's :class:`Observation` from the team's: its own state and the senders
    it heard and the obstacles it sensed (their slots without the padding)."""
    nb, ob = obs.neighbours, obs.obstacles
    counts = np.count_nonzero(nb.index >= 0, axis=1).tolist()
    return [
        Observation(
            t=obs.t,
            pose=obs.pose[i],
            vel=obs.vel[i],
            ref=obs.ref,
            obstacles=_NO_OBSTACLES if ob is None else ob.robot(i),
            neighbours=NeighbourStates(
                index=nb.index[i, :c],
                pose=nb.pose[i, :c],
                vel=nb.vel[i, :c],
                offset=nb.offset[i, :c],
            ),
        )
        for i, c in enumerate(counts)
    ]


def robot_messages(messages: TeamMessages) -> list[Messages]:
    """Every robot's :class:`Messages` from the team's (its real slots)."""
    counts = np.count_nonzero(messages.index >= 0, axis=1).tolist()
    return [
        Messages(index=messages.index[i, :c], data=messages.data[i, :c])
        for i, c in enumerate(counts)
    ]


def checked_torque(
    tau: object, robot: str, kind: str, method: str = "step", what: str = "wheel torques"
) -> np.ndarray:
    """``tau`` as (2,) float64, or :class:`ControllerError` naming ``robot``, ``kind`` and
    the ``method`` that returned it (finiteness is the fault monitor's, which stops the
    run on it too); ``what`` the pair it should be (a velocity command [v, w])."""
    try:
        out = np.asarray(tau, dtype=float)
    except (TypeError, ValueError):
        raise ControllerError(
            robot, kind, f"{method} returned {type(tau).__name__}, not (2,) {what}"
        ) from None
    if out.shape != (2,):
        raise ControllerError(robot, kind, f"{method} returned shape {out.shape}, not (2,) {what}")
    return out


def call(controller: Controller, method: str, robot: str, kind: str, *args: object) -> object:
    """``controller.method(*args)``; an exception it raises becomes a one-line
    :class:`ControllerError` naming the robot and the controller's ``kind``."""
    try:
        return getattr(controller, method)(*args)
    except ControllerError:
        raise
    except Exception as exc:
        first = str(exc).splitlines()[0] if str(exc) else ""
        raise ControllerError(
            robot, kind, f"{method} raised {type(exc).__name__}: {first}"
        ) from exc


def stack_series(rows: Sequence[dict[str, object]]) -> dict[str, np.ndarray]:
    """Per-robot ``series()`` dicts as one dict of (N, w) arrays (a float: w = 1)."""
    if not rows or not rows[0]:
        return {}
    return {
        name: np.array([np.atleast_1d(np.asarray(r[name], dtype=float)) for r in rows])
        for name in rows[0]
    }


class PerRobotTeam(TeamController, TeamVelocityCommand):
    """N per-robot :class:`Controller` objects in this process, one after the other, as a
    team: what runs a kind without a team face. ``kind`` names them in errors. Its
    velocity face (:class:`TeamVelocityCommand`) calls the controllers' own
    (:class:`~formation_ctrl.controllers.base.VelocityCommand`), for a kind that has it."""

    def __init__(self, controllers: Sequence[Controller], names: Sequence[str], kind: str) -> None:
        super().__init__([c.robot for c in controllers], {})
        self.controllers = list(controllers)
        self.names = tuple(names)
        self.kind = kind
        self._obs: tuple[TeamObservation | None, list[Observation]] = (None, [])

    def broadcast(self, obs: TeamObservation) -> np.ndarray | None:
        self._obs = (obs, robot_observations(obs))
        sent = [
            call(c, "broadcast", name, self.kind, o)
            for c, name, o in zip(self.controllers, self.names, self._obs[1], strict=True)
        ]
        if all(s is None for s in sent):
            return None
        return broadcasts(sent, self.names, self.kind)

    def step(self, obs: TeamObservation, messages: TeamMessages | None = None) -> np.ndarray:
        return self._each("step", obs, self._heard(obs, messages), "wheel torques")

    def velocity_command(
        self, obs: TeamObservation, messages: TeamMessages | None = None
    ) -> np.ndarray:
        heard = self._heard(obs, messages)
        return self._each("velocity_command", obs, heard, "velocity command [v, w]")

    def track(self, obs: TeamObservation, vel_cmd: np.ndarray) -> np.ndarray:
        return self._each("track", obs, list(np.asarray(vel_cmd, dtype=float)), "wheel torques")

    def _heard(self, obs: TeamObservation, messages: TeamMessages | None) -> list:
        n = len(self.controllers)
        return [None] * n if messages is None else robot_messages(messages)

    def _each(self, method: str, obs: TeamObservation, args: list, what: str) -> np.ndarray:
        """(N, 2): ``controller_i.method(observation_i, args[i])``, each checked."""
        mine = self._obs[1] if self._obs[0] is obs else robot_observations(obs)
        out = np.empty((len(self.controllers), 2))
        for i, (c, name) in enumerate(zip(self.controllers, self.names, strict=True)):
            value = call(c, method, name, self.kind, mine[i], args[i])
            out[i] = checked_torque(value, name, self.kind, method, what)
        return out

    def series(self) -> dict[str, np.ndarray]:
        return stack_series(
            [
                call(c, "series", name, self.kind)
                for c, name in zip(self.controllers, self.names, strict=True)
            ]
        )


def broadcasts(sent: Sequence[object], names: Sequence[str], kind: str) -> np.ndarray:
    """Every robot's broadcast as (N, m); :class:`ControllerError` for a robot that sent
    nothing while others did, or a vector of another length."""
    rows = []
    for s, name in zip(sent, names, strict=True):
        if s is None:
            raise ControllerError(
                name, kind, "broadcast returned None while other robots broadcast"
            )
        rows.append(np.asarray(s, dtype=float).ravel())
    widths = {r.shape[0] for r in rows}
    if len(widths) != 1:
        raise ControllerError(names[0], kind, f"broadcasts of different lengths {sorted(widths)}")
    return np.array(rows)
