"""How a run evaluates its controllers, whatever their kind, with identical results.

:func:`build_team` gives a :class:`~formation_ctrl.controllers.base.TeamController` for the
run: the kind's own team face in process (if it has one), else its per-robot objects in
process (:class:`~formation_ctrl.controllers.exchange.PerRobotTeam`), or — ``--processes``,
and the per-robot path of the tests — :class:`HostedTeam`: one
:class:`~formation_ctrl.runner.robot_node.RobotNode` per robot on a lock-step host
(:mod:`formation_ctrl.nodes`), exchanging the raw float64 vectors of
:mod:`~formation_ctrl.runner.robot_node`. :class:`ControlledTeam` runs one tick of any of
them on what the channel delivered (:class:`formation_ctrl.sensing.HeardStates`) through
the one exchange (:func:`~formation_ctrl.controllers.exchange.exchange`) and applies the
motor torque limit (:func:`formation_ctrl.deviations.limit_torque`) for every kind.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from formation_ctrl.controllers.base import (
    ControllerError,
    TeamController,
    TeamMessages,
    TeamNeighbours,
    TeamObservation,
    TeamObstacles,
    TeamVelocityCommand,
)
from formation_ctrl.controllers.exchange import PerRobotTeam, exchange, exchange_velocity
from formation_ctrl.controllers.registry import ControllerSetup
from formation_ctrl.deviations import limit_torque
from formation_ctrl.nodes import ControllerProcessError, ControllerSpec, InProcessHost, ProcessHost
from formation_ctrl.reference import ReferenceSample
from formation_ctrl.runner.robot_node import (
    RobotNode,
    pack_messages,
    pack_observations,
    pack_rows,
)
from formation_ctrl.sensing import HeardStates, gather, who_hears


@dataclass(frozen=True)
class TeamTick:
    """The team's control for one tick, robot on axis 0: ``tau`` (N, 2) applied (after the
    torque limit) and ``tau_requested`` (N, 2) what the controllers returned [N m];
    ``saturated`` (N,) bool; ``series`` the controllers' series, name -> (N, w)."""

    tau: np.ndarray
    tau_requested: np.ndarray
    saturated: np.ndarray
    series: dict[str, np.ndarray]


_WARM_UP = {"do2008": ["formation_ctrl.runner.node_warmup"]}
"""What the fork server of the worker processes imports first, by kind: for do2008 it
loads the compiled law once for every worker (:mod:`formation_ctrl.runner.node_warmup`)."""


def build_team(
    setup: ControllerSetup,
    *,
    processes: bool = False,
    per_robot: bool = False,
    timeout: float = 5.0,
    velocity: bool = False,
) -> TeamController:
    """The run's team of controllers: see the module docstring. ``velocity``: the team
    must have the velocity face (a level-1 safety filter): a kind's team face without it
    gives way to its per-robot objects."""
    if processes or per_robot:
        return HostedTeam(setup, processes=processes, timeout=timeout)
    cls = setup.ref.load()
    if cls.team is not None and not (velocity and not issubclass(cls.team, TeamVelocityCommand)):
        return cls.team(setup.robots, setup.params)
    controllers = [cls(robot, setup.params) for robot in setup.robots]
    return PerRobotTeam(controllers, setup.names, setup.ref.label)


def team_observation(
    t: float,
    heard: HeardStates,
    pose: np.ndarray,
    vel: np.ndarray,
    ref: ReferenceSample,
    obstacles: TeamObstacles | None = None,
) -> TeamObservation:
    """The team's observation of a tick from what the channel delivered (and the
    obstacles each robot sensed, :mod:`formation_ctrl.runner.obstacles`)."""
    nb = TeamNeighbours(
        index=heard.heard.index, pose=heard.pose, vel=heard.vel, offset=heard.offset
    )
    return TeamObservation(t=t, pose=pose, vel=vel, ref=ref, neighbours=nb, obstacles=obstacles)


def exact_observation(
    t: float,
    pose: np.ndarray,
    vel: np.ndarray,
    offsets: np.ndarray,
    R_hi: np.ndarray,
    ref: ReferenceSample,
) -> TeamObservation:
    """The team's observation with exact states of the robots inside each one's sensing
    disc (continuous time: no channel, no noise, delay or loss)."""
    in_range = who_hears(pose[:, :2], R_hi)
    packed = gather(in_range, np.concatenate((pose, vel, offsets), axis=1, dtype=float))
    heard = HeardStates(in_range, packed[..., 0:3], packed[..., 3:5], packed[..., 5:7])
    return team_observation(t, heard, pose, vel, ref)


class ControlledTeam:
    """One tick of a run's controllers: observation, exchange, torque limit, series."""

    def __init__(self, setup: ControllerSetup, team: TeamController) -> None:
        self.setup, self.team = setup, team
        self.kind = setup.ref.label

    def tick(
        self,
        obs: TeamObservation,
        velocity_filter: Callable[[np.ndarray], np.ndarray] | None = None,
    ) -> TeamTick:
        """The tick's torques; with ``velocity_filter`` (a level-1 safety filter: (N, 2)
        commands [v, w] -> the filtered ones) the team's velocity face is called instead
        of ``step``: velocity commands, the filter, then the controllers' inner loops."""
        n = len(self.setup.robots)
        if velocity_filter is None:
            tau_requested = self._guarded(exchange, self.team, obs)
        else:
            vel = self._guarded(exchange_velocity, self.team, obs)
            tau_requested = self._guarded(self.team.track, obs, velocity_filter(vel))
        series = self._guarded(self.team.series)
        tau_requested = np.asarray(tau_requested, dtype=float)
        if tau_requested.shape != (n, 2):
            raise ControllerError(
                "the team", self.kind, f"step returned shape {tau_requested.shape}, not ({n}, 2)"
            )
        tau, saturated = limit_torque(tau_requested, self.setup.torque_limit)
        return TeamTick(tau=tau, tau_requested=tau_requested, saturated=saturated, series=series)

    def _guarded(self, fn: Callable[..., Any], *args: Any) -> Any:
        """``fn(*args)``; what the team face of a kind raises (no single robot to name)
        becomes a one-line :class:`ControllerError`."""
        try:
            return fn(*args)
        except (ControllerError, ControllerProcessError):
            raise
        except Exception as exc:
            first = str(exc).splitlines()[0] if str(exc) else ""
            raise ControllerError(
                "the team", self.kind, f"raised {type(exc).__name__}: {first}"
            ) from exc

    def close(self) -> None:
        close = getattr(self.team, "close", None)
        if close is not None:
            close()


class HostedTeam(TeamController, TeamVelocityCommand):
    """One :class:`RobotNode` per robot on a lock-step host: in this process
    (``processes=False``, the per-robot path without the transport) or one OS process per
    robot. Its velocity face serves a kind whose controllers have theirs."""

    def __init__(self, setup: ControllerSetup, processes: bool, timeout: float = 5.0) -> None:
        super().__init__(setup.robots, setup.params)
        specs = [
            ControllerSpec(RobotNode, (setup.ref, robot, setup.params, name))
            for robot, name in zip(setup.robots, setup.names, strict=True)
        ]
        self.n = len(specs)
        if processes:
            self.host = ProcessHost(
                specs, names=setup.names, timeout=timeout, preload=_WARM_UP.get(setup.ref.kind, [])
            )
        else:
            self.host = InProcessHost(specs, names=setup.names)
        self._last: np.ndarray | None = None
        self._layout: list[tuple[str, int]] | None = None

    def broadcast(self, obs: TeamObservation) -> np.ndarray | None:
        flat, bounds = pack_observations(obs)
        rows = self.host.call_vectors("broadcast", flat, bounds)
        if not np.any(rows[:, 0]):
            return None
        return rows[:, 1:]

    def step(self, obs: TeamObservation, messages: TeamMessages | None = None) -> np.ndarray:
        flat, bounds = pack_messages(messages, self.n)
        return self._torques("step", flat, bounds)

    def velocity_command(
        self, obs: TeamObservation, messages: TeamMessages | None = None
    ) -> np.ndarray:
        flat, bounds = pack_messages(messages, self.n)
        return self.host.call_vectors("velocity_command", flat, bounds)

    def track(self, obs: TeamObservation, vel_cmd: np.ndarray) -> np.ndarray:
        flat, bounds = pack_rows(vel_cmd)
        return self._torques("track", flat, bounds)

    def _torques(self, method: str, flat: np.ndarray, bounds: np.ndarray) -> np.ndarray:
        self._last = self.host.call_vectors(method, flat, bounds)
        self.host.ticks += 1  # the lock-step tick count errors are reported at
        return self._last[:, :2]

    def series(self) -> dict[str, np.ndarray]:
        if self._last is None:
            return {}
        if self._layout is None:
            self._layout = self.host.call("series_layout", [()] * self.n)[0]
        out, start = {}, 2
        for name, width in self._layout:
            out[name] = self._last[:, start : start + width]
            start += width
        return out

    def close(self) -> None:
        self.host.close()
