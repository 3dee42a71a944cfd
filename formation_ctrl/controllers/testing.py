"""Test a controller without a run: a team of per-robot controllers on the ideal channel.

:func:`observations` builds every robot's :class:`Observation` from team arrays (robot on
axis 0) with the disc of Assumption 1 of [Do2008] (i hears j iff ||q_i - q_j|| < R_hi_i,
:func:`formation_ctrl.sensing.who_hears`) and no noise, delay or loss;
:func:`exchange` plays one control tick the way a run does (``broadcast`` for every
robot, then ``step`` with the broadcasts each robot heard). On top of them:

- :func:`check_team_face`: a vectorised team face gives the per-robot face's torques;
- :func:`check_locality`: moving a robot outside another's disc (and outside the discs of
  the robots that one hears, if the controller broadcasts) cannot change its torque;
- :func:`close_loop`: the controllers driving any plant (e.g. the ideal plant of eq. 5).

Both raise ``AssertionError`` naming the tick and the robot. See docs/controllers.md.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from formation_ctrl.controllers.base import (
    Controller,
    Messages,
    NeighbourStates,
    Observation,
    RobotInfo,
)
from formation_ctrl.params import PAPER_ROBOT
from formation_ctrl.plants.base import Plant
from formation_ctrl.reference import Reference, ReferenceSample
from formation_ctrl.sensing import Heard, who_hears

TeamFace = Callable[[float, np.ndarray, np.ndarray, ReferenceSample, Heard], np.ndarray]
"""``team_step(t, pose (N, 3), vel (N, 2), ref, heard) -> (N, 2)`` torques [N m]: a
controller's vectorised face over the whole team, called once per tick (it keeps its own
state between calls); ``heard`` is the padded layout (``index`` (N, K), -1 padding)."""


@dataclass(frozen=True)
class Tick:
    """One control tick of a team: time ``t`` [s], ``pose`` (N, 3) [x, y, phi], ``vel``
    (N, 2) [v, w], the reference ``ref`` at t."""

    t: float
    pose: np.ndarray
    vel: np.ndarray
    ref: ReferenceSample


def robot_infos(
    offsets: np.ndarray,
    R_hi: float = 5.0,
    R_lo: float = 1.8,
    torque_limit: float | None = None,
    control_dt: float | None = 0.01,
    r: float = PAPER_ROBOT.r,
    b: float = PAPER_ROBOT.b,
) -> list[RobotInfo]:
    """One :class:`RobotInfo` per row of ``offsets`` (N, 2) [m], named ``robot_NN``; the
    defaults are the paper's robot and radii (Section V of [Do2008])."""
    offsets = np.asarray(offsets, dtype=float)
    return [
        RobotInfo(
            i, f"robot_{i:02d}", offsets[i].copy(), r, b, R_lo, R_hi, torque_limit, control_dt
        )
        for i in range(offsets.shape[0])
    ]


def make_team(
    controller_cls: type[Controller], infos: Sequence[RobotInfo], params: dict[str, Any]
) -> list[Controller]:
    """One fresh controller per robot, each given its own copy of ``params``."""
    return [controller_cls(info, dict(params)) for info in infos]


def observations(tick: Tick, infos: Sequence[RobotInfo]) -> tuple[list[Observation], Heard]:
    """Every robot's observation of ``tick`` on the ideal channel, and who heard whom."""
    R_hi = np.array([info.R_hi for info in infos])
    offsets = np.array([info.offset for info in infos]).reshape(-1, 2)
    heard = who_hears(tick.pose[:, :2], R_hi)
    obs = []
    for i in range(len(infos)):
        j = heard.of(i)
        states = NeighbourStates(
            index=j.astype(int), pose=tick.pose[j], vel=tick.vel[j], offset=offsets[j]
        )
        obs.append(Observation(tick.t, tick.pose[i].copy(), tick.vel[i].copy(), tick.ref, states))
    return obs, heard


def exchange(controllers: Sequence[Controller], obs: Sequence[Observation]) -> np.ndarray:
    """One tick: ``broadcast`` for every robot, then ``step`` with the broadcasts each
    heard (``messages`` None for a controller that broadcasts nothing): (N, 2) torques.
    ValueError naming the robot if a torque is not a finite (2,) vector."""
    sent = [ctrl.broadcast(o) for ctrl, o in zip(controllers, obs, strict=True)]
    tau = np.empty((len(controllers), 2))
    for i, (ctrl, o) in enumerate(zip(controllers, obs, strict=True)):
        tau[i] = _checked(ctrl.step(o, _messages(o.neighbours.index, sent)), ctrl)
    return tau


def _messages(heard: np.ndarray, sent: Sequence[np.ndarray | None]) -> Messages | None:
    senders = [int(j) for j in heard if sent[j] is not None]
    if all(s is None for s in sent):
        return None
    width = next(np.size(s) for s in sent if s is not None)
    data = np.array([np.asarray(sent[j], dtype=float).ravel() for j in senders]).reshape(-1, width)
    return Messages(index=np.array(senders, dtype=int), data=data)


def _checked(tau: object, ctrl: Controller) -> np.ndarray:
    tau = np.asarray(tau, dtype=float)
    if tau.shape != (2,) or not np.all(np.isfinite(tau)):
        raise ValueError(
            f"robot {ctrl.robot.index} ({type(ctrl).__name__}): step returned {tau!r}; "
            "allowed: a finite (2,) torque vector"
        )
    return tau


def run_ticks(
    controllers: Sequence[Controller], ticks: Sequence[Tick], infos: Sequence[RobotInfo]
) -> np.ndarray:
    """The per-robot face over ``ticks`` (T of them): (T, N, 2) torques."""
    return np.array([exchange(controllers, observations(tick, infos)[0]) for tick in ticks])


def check_team_face(
    team_step: TeamFace,
    controller_cls: type[Controller],
    infos: Sequence[RobotInfo],
    params: dict[str, Any],
    ticks: Sequence[Tick],
    atol: float = 1e-12,
) -> float:
    """Assert that ``team_step`` (see :data:`TeamFace`) gives, tick after tick, the
    torques of one fresh ``controller_cls`` per robot within ``atol`` [N m]; returns the
    largest difference seen."""
    team = make_team(controller_cls, infos, params)
    worst = 0.0
    for k, tick in enumerate(ticks):
        obs, heard = observations(tick, infos)
        per_robot = exchange(team, obs)
        vectorised = np.asarray(team_step(tick.t, tick.pose, tick.vel, tick.ref, heard), float)
        if vectorised.shape != per_robot.shape:
            raise AssertionError(
                f"tick {k}: the team face returned shape {vectorised.shape}, "
                f"expected {per_robot.shape}"
            )
        diff = np.abs(vectorised - per_robot).max(axis=1)
        if not np.all(diff <= atol):
            i = int(np.argmax(diff))
            raise AssertionError(
                f"tick {k} (t = {tick.t:g} s), robot {i}: team face {vectorised[i]} != "
                f"per-robot face {per_robot[i]} (|diff| = {diff[i]:.3g} > {atol:g})"
            )
        worst = max(worst, float(diff.max()))
    return worst


def check_locality(
    controller_cls: type[Controller],
    infos: Sequence[RobotInfo],
    params: dict[str, Any],
    ticks: Sequence[Tick],
    moved: int,
    to: np.ndarray,
) -> int:
    """Assert that putting robot ``moved`` at position ``to`` (2,) [m] in every tick
    leaves bit-identical the torques of every robot that, before and after the move,
    neither hears it nor — when ``controller_cls`` broadcasts — hears a robot that
    hears it. Returns how many (tick, robot) torques were compared (at least 1, or
    AssertionError: nothing was tested)."""
    relays = controller_cls.broadcast is not Controller.broadcast
    shifted = [_moved(tick, moved, to) for tick in ticks]
    base_team = make_team(controller_cls, infos, params)
    moved_team = make_team(controller_cls, infos, params)
    compared = 0
    for k, (tick, other) in enumerate(zip(ticks, shifted, strict=True)):
        obs_a, heard_a = observations(tick, infos)
        obs_b, heard_b = observations(other, infos)
        tau_a, tau_b = exchange(base_team, obs_a), exchange(moved_team, obs_b)
        for i in range(len(infos)):
            if (
                i == moved
                or _reaches(heard_a, moved, i, relays)
                or _reaches(heard_b, moved, i, relays)
            ):
                continue
            if not np.array_equal(tau_a[i], tau_b[i]):
                raise AssertionError(
                    f"tick {k} (t = {tick.t:g} s): moving robot {moved} outside robot {i}'s "
                    f"disc changed robot {i}'s torque {tau_a[i]} -> {tau_b[i]}"
                )
            compared += 1
    if compared == 0:
        raise AssertionError(f"no robot was out of robot {moved}'s reach: nothing was compared")
    return compared


def _moved(tick: Tick, robot: int, to: np.ndarray) -> Tick:
    pose = tick.pose.copy()
    pose[robot, :2] = to
    return Tick(tick.t, pose, tick.vel, tick.ref)


def _reaches(heard: Heard, sender: int, receiver: int, relays: bool) -> bool:
    """Whether what ``sender`` is can reach ``receiver`` within one tick."""
    direct = heard.of(receiver)
    if sender in direct:
        return True
    return relays and any(sender in heard.of(int(j)) for j in direct)


@dataclass(frozen=True)
class Trace:
    """A closed loop sampled at every control tick (T of them, the start included):
    ``t`` (T,) [s], ``pose`` (T, N, 3), ``vel`` (T, N, 2), ``tau`` (T, N, 2) [N m] applied
    from that tick on, ``contacts`` (T,) the number of touching robot pairs the plant
    reported over the period that followed (0 on a plant without contacts)."""

    t: np.ndarray
    pose: np.ndarray
    vel: np.ndarray
    tau: np.ndarray
    contacts: np.ndarray


def close_loop(
    plant: Plant,
    controllers: Sequence[Controller],
    infos: Sequence[RobotInfo],
    reference: Reference,
    control_dt: float,
    horizon: float,
) -> Trace:
    """Drive ``plant`` (any :class:`~formation_ctrl.plants.base.Plant`) with the
    per-robot controllers on the ideal channel, one :func:`exchange` every
    ``control_dt`` [s], torques held in between, for ``horizon`` [s]."""
    ts, poses, vels, taus, contacts = [], [], [], [], []
    for _ in range(round(horizon / control_dt)):
        state = plant.read()
        tick = Tick(state.t, state.pose, state.vel, reference.sample(state.t))
        tau = exchange(controllers, observations(tick, infos)[0])
        plant.apply(tau)
        report = plant.advance(control_dt)
        ts.append(state.t)
        poses.append(state.pose)
        vels.append(state.vel)
        taus.append(tau)
        contacts.append(len(report.contacts))
    return Trace(np.array(ts), np.array(poses), np.array(vels), np.array(taus), np.array(contacts))
