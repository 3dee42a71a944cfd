"""The scenario's ``safety_filter:`` around the run's controller, per robot, per tick.

Every controller returns wheel torques, so the filter works at level 2
(:func:`~formation_ctrl.safety.filter_torque`, the exponential barrier on the nominal
eq. (5) of [Do2008]). It runs in the runner, on what each controller returned, with that
robot's :class:`~formation_ctrl.controllers.base.Observation` only (its own state, the
robots it heard — their poses, velocities and, from the team's configuration, their
safety radii — and the obstacles it sensed): the same numbers whether the controllers run
in process or one per OS process (``--processes``), and decentralised, since robot i's
filter never reads another robot's observation. A QP whose barriers cannot all hold
applies the least-violating torque inside the motors' box (docs/safety.md). See
docs/safety.md.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from formation_ctrl.controllers.base import RobotInfo, TeamObservation
from formation_ctrl.controllers.exchange import robot_observations
from formation_ctrl.deviations import limit_torque
from formation_ctrl.params import DiffDriveParams
from formation_ctrl.runner.controllers import TeamTick
from formation_ctrl.safety import BarrierParams, NominalDynamics, Situation, filter_torque
from formation_ctrl.scenario.schema import SafetyFilter


@dataclass(frozen=True)
class FilteredTick:
    """The filter's tick, robot on axis 0: ``tau`` (N, 2) the filtered torques [N m],
    ``active`` (N,) the active barrier rows, ``min_barrier`` (N,) the smallest barrier
    value [m] (nan: nothing heard or sensed), ``infeasible`` and ``certified`` (N,) bool
    (:class:`~formation_ctrl.safety.FilterInfo`)."""

    tau: np.ndarray
    active: np.ndarray
    min_barrier: np.ndarray
    infeasible: np.ndarray
    certified: np.ndarray

    def series(self, requested: np.ndarray) -> dict[str, np.ndarray]:
        """The recorded series (``/metrics/robot_NN/safety/NAME``), each (N, w), with the
        controllers' ``requested`` torques (N, 2)."""
        return {
            "requested": np.asarray(requested, dtype=float),
            "filtered": self.tau,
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
    """The run's filter: one level-2 QP per robot per tick (module docstring)."""

    def __init__(
        self, spec: SafetyFilter, robots: Sequence[RobotInfo], torque_limit: float | None
    ) -> None:
        self.params = barrier_params(spec)
        self.models = nominal_models(spec, robots)
        self.R_lo = np.array([rb.R_lo for rb in robots], dtype=float)
        self.torque_limit = torque_limit

    def filter(self, obs: TeamObservation, tau_requested: np.ndarray) -> FilteredTick:
        """Every robot's filtered torque from its own observation and request (N, 2). A
        non-finite request or velocity passes unfiltered (the run stops on it). The QP's
        request is the controller's torque after the motors' limit (what an unfiltered run
        applies): the filtered torque is the safe one closest to that, and a diverging
        law's request (1e14 N m) does not ill-condition the QP."""
        tau_requested, _ = limit_torque(tau_requested, self.torque_limit)
        n = tau_requested.shape[0]
        tau, active, value = np.empty((n, 2)), np.zeros(n, dtype=int), np.empty(n)
        infeasible, certified = np.zeros(n, dtype=bool), np.zeros(n, dtype=bool)
        for i, o in enumerate(robot_observations(obs)):
            if not (np.all(np.isfinite(tau_requested[i])) and np.all(np.isfinite(o.vel))):
                # nothing to filter: the fault monitor stops the run on it (non-finite
                # torque), or the plant's state check one tick later
                tau[i], value[i] = tau_requested[i], np.nan
                continue
            nb = o.neighbours
            s = Situation.of(o.pose, o.vel, self.R_lo[i], nb.pose, nb.vel,
                             self.R_lo[nb.index], o.obstacles)  # fmt: skip
            tau[i], info = filter_torque(
                s, tau_requested[i], self.models[i], self.torque_limit, self.params
            )
            active[i], infeasible[i], certified[i] = info.active, info.infeasible, info.certified
            value[i] = info.min_barrier if np.isfinite(info.min_barrier) else np.nan
        return FilteredTick(tau, active, value, infeasible, certified)


def filtered_team_tick(
    ctl: TeamTick, filtered: FilteredTick, torque_limit: float | None
) -> TeamTick:
    """``ctl`` with the filtered torques applied (inside the torque box already; limited
    again only against rounding); ``tau_requested`` and ``saturated`` stay the
    controllers' (what they asked for, and whether that was limited)."""
    tau, _ = limit_torque(filtered.tau, torque_limit)
    return TeamTick(tau=tau, tau_requested=ctl.tau_requested, saturated=ctl.saturated,
                    series=ctl.series)  # fmt: skip
