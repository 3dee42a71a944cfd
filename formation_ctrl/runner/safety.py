"""The scenario's ``safety_filter:`` around the run's controller, per robot, per tick.

Two levels (``safety_filter.level``, resolved on load): level 1 filters the velocity
command [v, w] of a controller with the velocity face
(:class:`~formation_ctrl.controllers.base.VelocityCommand`, the consensus baseline) before
its own inner loop turns it into torques (:func:`~formation_ctrl.safety.filter_velocity`);
level 2 filters the wheel torques every controller returns
(:func:`~formation_ctrl.safety.filter_torque`, the exponential barrier on the nominal
eq. (5) of [Do2008]). Either runs in the runner, on what each controller returned, with
that robot's :class:`~formation_ctrl.controllers.base.Observation` only (its own state, the
robots it heard — their poses, velocities and, from the team's configuration, their
safety radii — and the obstacles it sensed): the same numbers whether the controllers run
in process or one per OS process (``--processes``), and decentralised, since robot i's
filter never reads another robot's observation. A QP whose barriers cannot all hold
applies the least-violating command (inside the motors' box at level 2; docs/safety.md).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from formation_ctrl.controllers.base import RobotInfo, TeamObservation
from formation_ctrl.controllers.exchange import robot_observations
from formation_ctrl.deviations import limit_torque
from formation_ctrl.params import DiffDriveParams
from formation_ctrl.runner.controllers import ControlledTeam, TeamTick
from formation_ctrl.safety import (
    BarrierParams,
    NominalDynamics,
    Situation,
    filter_torque,
    filter_velocity,
)
from formation_ctrl.scenario.schema import SafetyFilter


@dataclass(frozen=True)
class FilteredTick:
    """The filter's tick, robot on axis 0: ``requested`` (N, 2) the commands it was given
    (the controllers' torques [N m] at level 2, their [v, w] at level 1), ``command`` (N, 2)
    the filtered ones, ``active`` (N,) the active barrier rows, ``min_barrier`` (N,) the
    smallest barrier value [m] (nan: nothing heard or sensed), ``infeasible`` and
    ``certified`` (N,) bool (:class:`~formation_ctrl.safety.FilterInfo`)."""

    requested: np.ndarray
    command: np.ndarray
    active: np.ndarray
    min_barrier: np.ndarray
    infeasible: np.ndarray
    certified: np.ndarray

    def series(self) -> dict[str, np.ndarray]:
        """The recorded series (``/metrics/robot_NN/safety/NAME``), each (N, w)."""
        return {
            "requested": np.asarray(self.requested, dtype=float),
            "filtered": self.command,
            "active": self.active[:, None].astype(float),
            "min_barrier": self.min_barrier[:, None],
            "infeasible": self.infeasible[:, None].astype(float),
        }


def nominal_models(spec: SafetyFilter, robots: Sequence[RobotInfo]) -> list[NominalDynamics]:
    """Each robot's nominal eq. (5): its known r and b with the scenario's nominal values
    (``safety_filter.nominal``, defaults the paper's Section V robot)."""
    return [
        NominalDynamics.of(DiffDriveParams(r=rb.r, b=rb.b, **spec.nominal.model_dump()))
        for rb in robots
    ]


def barrier_params(spec: SafetyFilter) -> BarrierParams:
    """The :class:`BarrierParams` of the scenario's section (``gamma`` -> barrier_gain)."""
    return BarrierParams(
        barrier_gain=spec.gamma,
        margin=spec.margin,
        projection_distance=spec.projection_distance,
        wheel_force_limit=spec.wheel_force_limit,
    )


class TeamSafetyFilter:
    """The run's filter: one QP per robot per tick, at the section's resolved ``level``
    (module docstring)."""

    def __init__(
        self, spec: SafetyFilter, robots: Sequence[RobotInfo], torque_limit: float | None
    ) -> None:
        self.level = spec.level
        self.fallback = (
            "the least-violating velocity command [v, w]"
            if spec.level == "velocity"
            else "the least-violating torque inside the torque box"
        )
        """What a robot whose QP is infeasible applies (the event ``filter_infeasible``)."""
        self.params = barrier_params(spec)
        self.models = nominal_models(spec, robots)
        self.R_lo = np.array([rb.R_lo for rb in robots], dtype=float)
        self.torque_limit = torque_limit

    def filter(self, obs: TeamObservation, requested: np.ndarray) -> FilteredTick:
        """Every robot's filtered command from its own observation and ``requested`` (N, 2):
        the controllers' torques (level 2) or velocity commands (level 1). A non-finite
        request or velocity passes unfiltered (the run stops on it). At level 2 the QP's
        request is the controller's torque after the motors' limit (what an unfiltered run
        applies): the filtered torque is the safe one closest to that, and a diverging
        law's request (1e14 N m) does not ill-condition the QP."""
        requested = np.asarray(requested, dtype=float)
        asked = requested
        if self.level == "torque":
            asked, _ = limit_torque(requested, self.torque_limit)
        n = asked.shape[0]
        out, active, value = np.empty((n, 2)), np.zeros(n, dtype=int), np.empty(n)
        infeasible, certified = np.zeros(n, dtype=bool), np.zeros(n, dtype=bool)
        for i, o in enumerate(robot_observations(obs)):
            if not (np.all(np.isfinite(asked[i])) and np.all(np.isfinite(o.vel))):
                # nothing to filter: the fault monitor stops the run on it (non-finite
                # torque), or the plant's state check one tick later
                out[i], value[i] = asked[i], np.nan
                continue
            nb = o.neighbours
            s = Situation.of(
                o.pose, o.vel, self.R_lo[i], nb.pose, nb.vel, self.R_lo[nb.index], o.obstacles
            )
            if self.level == "velocity":
                out[i], info = filter_velocity(s, asked[i], self.params)
            else:
                out[i], info = filter_torque(
                    s, asked[i], self.models[i], self.torque_limit, self.params
                )
            active[i], infeasible[i], certified[i] = info.active, info.infeasible, info.certified
            value[i] = info.min_barrier if np.isfinite(info.min_barrier) else np.nan
        return FilteredTick(requested, out, active, value, infeasible, certified)


def filtered_tick(
    team: ControlledTeam, safety: TeamSafetyFilter, obs: TeamObservation
) -> tuple[TeamTick, FilteredTick]:
    """One control tick of ``team`` through ``safety``: at level 1 the controllers'
    velocity commands are filtered before their inner loops; at level 2 their torques
    after. The applied torque is inside the torque box; ``tau_requested`` and
    ``saturated`` stay the controllers' (what they asked for, and whether that was
    limited). ValueError if the solver fails on a fallback QP."""
    if safety.level == "velocity":
        kept: list[FilteredTick] = []

        def velocity_filter(vel: np.ndarray) -> np.ndarray:
            kept.append(safety.filter(obs, vel))
            return kept[0].command

        return team.tick(obs, velocity_filter), kept[0]
    ctl = team.tick(obs)
    filtered = safety.filter(obs, ctl.tau_requested)
    tau, _ = limit_torque(filtered.command, safety.torque_limit)  # against rounding only
    return TeamTick(
        tau=tau, tau_requested=ctl.tau_requested, saturated=ctl.saturated, series=ctl.series
    ), filtered
