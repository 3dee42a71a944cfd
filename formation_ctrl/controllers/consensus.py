"""``kind: consensus``: a distributed consensus formation-tracking baseline for unicycles.

The point ``h_i = q_i + ell [cos phi_i, sin phi_i]`` a distance ``ell`` ahead of the axle
is a single integrator under feedback linearisation ([Lawton2003], Sec. III):
``h_dot = [[cos phi, -ell sin phi], [sin phi, ell cos phi]] [v, w]``, invertible for
``ell > 0``. Its velocity is commanded by the consensus formation law with a reference
of [RenBeard2008], ch. 5 (and [RenAtkins2007]):

    h_dot_cmd_i = h_dot_i^d - k_p e_i + k_c sum_{j heard} (e_j - e_i),   e_i = h_i - h_i^d,

with the desired point built from eq. (8) of [Do2008] and the reference heading:
``h_i^d = q_od + l_i + ell e_par(phi_od)``, so ``h_dot_i^d = q_od_dot + ell phi_od_dot
e_perp(phi_od)`` (``l_i`` is constant in the world frame). When ``e_i = 0`` the axle sits
on its place ``q_id = q_od + l_i`` (eq. 8) exactly when the heading is ``phi_od``. The sum
runs over the robots the channel delivered (their broadcast pose and offset), nothing
else. ``(v, w)`` follow from the inverse of the map above, clipped to ``v_max``, ``w_max``.

An inner loop turns ``(v, w)`` into wheel torques: the wheel speeds by eq. (4),
``omega_ref = [(v + b w)/r, (v - b w)/r]`` (wheel 1 right), and per wheel a PI on the
speed error with the nominal damping as feed-forward,
``tau = d_nom omega_ref + k_omega (omega_ref - omega) + k_i integral(omega_ref - omega)``,
clipped to ``robot.torque_limit``; the integral is held while the clip acts in the
error's direction (conditional integration, anti-windup). The nominal damping
(``damping``, default 10 N m s/rad) is the paper's wheel damping d_11 = d_22 of its
Section V; the controller never reads the plant's. See docs/controllers.md.

[Lawton2003] J. R. T. Lawton, R. W. Beard, B. J. Young, "A decentralized approach to
formation maneuvers", IEEE Trans. Robotics and Automation 19(6), 2003.
[RenBeard2008] W. Ren, R. W. Beard, "Distributed Consensus in Multi-vehicle Cooperative
Control", Springer 2008.
[RenAtkins2007] W. Ren, E. Atkins, "Distributed multi-vehicle coordinated control via
local information exchange", Int. J. Robust Nonlinear Control 17(10-11), 2007.
"""

from __future__ import annotations

from difflib import get_close_matches
from typing import Any

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError

from formation_ctrl.controllers.base import (
    Controller,
    Messages,
    Observation,
    RobotInfo,
    VelocityCommand,
)
from formation_ctrl.errors import ConfigError
from formation_ctrl.reference import ReferenceSample


class ConsensusParams(BaseModel):
    """``controller.params`` of ``kind: consensus``; every field has a default."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True, allow_inf_nan=False)

    ell: float = Field(0.5, gt=0.0, description="distance of the controlled point ahead of P0 [m]")
    k_p: float = Field(1.0, ge=0.0, description="gain on the robot's own formation error [1/s]")
    k_c: float = Field(0.5, ge=0.0, description="consensus gain over the robots heard [1/s]")
    v_max: float = Field(4.0, gt=0.0, description="bound on the commanded forward speed [m/s]")
    w_max: float = Field(3.0, gt=0.0, description="bound on the commanded yaw rate [rad/s]")
    damping: float = Field(
        10.0, ge=0.0, description="nominal wheel damping, feed-forward [N m s/rad] (Sec. V)"
    )
    k_omega: float = Field(5.0, ge=0.0, description="proportional wheel-speed gain [N m s/rad]")
    k_i: float = Field(20.0, ge=0.0, description="integral wheel-speed gain [N m/rad]")


def parse_params(model: type[BaseModel], params: dict[str, Any]) -> BaseModel:
    """``params`` validated by ``model``; ConfigError with one line naming the first bad
    parameter (``controller.params.NAME: what was found; what is allowed``)."""
    try:
        return model.model_validate(params)
    except ValidationError as err:
        first = err.errors()[0]
        name = ".".join(str(p) for p in first["loc"]) or "(all)"
        if first["type"] == "extra_forbidden":
            close = get_close_matches(name, model.model_fields, n=1)
            hint = f"did you mean {close[0]!r}? " if close else ""
            allowed = ", ".join(model.model_fields)
            raise ConfigError(
                f"controller.params.{name}: unknown parameter; {hint}allowed: {allowed}"
            ) from None
        raise ConfigError(
            f"controller.params.{name}: found {first.get('input')!r}; {first['msg']}"
        ) from None


def point_ahead(pose: np.ndarray, ell: float) -> np.ndarray:
    """[Lawton2003]: h = q + ell [cos phi, sin phi] [m]; ``pose`` (..., 3) -> (..., 2)."""
    h = pose[..., :2].copy()
    h[..., 0] += ell * np.cos(pose[..., 2])
    h[..., 1] += ell * np.sin(pose[..., 2])
    return h


def formation_error(
    pose: np.ndarray, offset: np.ndarray, ref: ReferenceSample, ell: float
) -> np.ndarray:
    """e = h - h^d with h^d = q_od + l + ell e_par(phi_od) (eq. 8 of [Do2008] with the
    reference heading) [m]; ``pose`` (..., 3), ``offset`` (..., 2) -> (..., 2)."""
    return point_ahead(pose, ell) - (ref.q_od + offset + ell * ref.e_par)


def desired_point_velocity(ref: ReferenceSample, ell: float) -> np.ndarray:
    """h_dot^d = q_od_dot + ell phi_od_dot e_perp(phi_od) [m/s], (2,): the time derivative of
    :func:`formation_error`'s h^d (the offsets l_i are constant, eq. 8 of [Do2008])."""
    return ref.q_od_dot + ell * ref.phi_od_dot * ref.e_perp


def point_velocity_command(
    e_i: np.ndarray, e_heard: np.ndarray, h_d_dot: np.ndarray, k_p: float, k_c: float
) -> np.ndarray:
    """[RenBeard2008] ch. 5: h_dot_cmd = h_dot^d - k_p e_i + k_c sum_j (e_j - e_i) [m/s].

    ``e_i`` (2,) the robot's formation error, ``e_heard`` (k, 2) those of the robots it
    heard (k may be 0), ``h_d_dot`` (2,) -> (2,)."""
    return h_d_dot - k_p * e_i + k_c * (e_heard - e_i).sum(axis=0)


def unicycle_from_point(h_dot: np.ndarray, phi: float, ell: float) -> tuple[float, float]:
    """[Lawton2003]: the (v, w) [m/s, rad/s] that move the point ahead at ``h_dot`` (2,):
    v = cos phi hx + sin phi hy, w = (-sin phi hx + cos phi hy) / ell."""
    c, s = np.cos(phi), np.sin(phi)
    return float(c * h_dot[0] + s * h_dot[1]), float((c * h_dot[1] - s * h_dot[0]) / ell)


def wheel_speeds(v: float, w: float, r: float, b: float) -> np.ndarray:
    """Eq. (4) of [Do2008]: [omega_1, omega_2] = [(v + b w)/r, (v - b w)/r] [rad/s]."""
    return np.array([(v + b * w) / r, (v - b * w) / r])


def wheel_torque(
    omega_ref: np.ndarray,
    omega: np.ndarray,
    integral: np.ndarray,
    dt: float,
    p: ConsensusParams,
    limit: float | None,
) -> tuple[np.ndarray, np.ndarray]:
    """The inner loop: (tau (2,) [N m], the new integral (2,) [rad]).

    tau = d_nom omega_ref + k_omega err + k_i integral, err = omega_ref - omega, clipped to
    +-limit; the integral grows by err dt except on a wheel whose clip acts in the
    direction of its error (conditional integration)."""
    err = omega_ref - omega
    grown = integral + err * dt
    tau = p.damping * omega_ref + p.k_omega * err + p.k_i * grown
    if limit is None:
        return tau, grown
    windup = (np.abs(tau) > limit) & (tau * err > 0.0)
    if windup.any():
        grown = np.where(windup, integral, grown)
        tau = p.damping * omega_ref + p.k_omega * err + p.k_i * grown
    return np.minimum(np.maximum(tau, -limit), limit), grown


class Consensus(Controller, VelocityCommand):
    """The consensus baseline (module docstring; equations in docs/controllers.md)."""

    kind = "consensus"

    def __init__(self, robot: RobotInfo, params: dict[str, Any]) -> None:
        super().__init__(robot, params)
        self.p: ConsensusParams = parse_params(ConsensusParams, params)
        self._offset = np.asarray(robot.offset, dtype=float)
        self._integral = np.zeros(2)
        self._t_last: float | None = None
        self._last = {"v_cmd": 0.0, "w_cmd": 0.0, "formation_error": 0.0, "heard": 0.0}

    def step(self, obs: Observation, messages: Messages | None = None) -> np.ndarray:
        """Wheel torques (2,) [N m] from the robot's own state, the reference and the poses
        and offsets of the robots it heard: the inner loop on the velocity command."""
        return self.track(obs, self.velocity_command(obs, messages))

    def velocity_command(self, obs: Observation, messages: Messages | None = None) -> np.ndarray:
        """[v, w] (2,) [m/s, rad/s]: the consensus law on the point ahead, clipped to
        ``v_max``, ``w_max`` (the velocity face, :class:`VelocityCommand`)."""
        p, heard = self.p, obs.neighbours
        e_i = formation_error(obs.pose, self._offset, obs.ref, p.ell)
        e_heard = formation_error(heard.pose, heard.offset, obs.ref, p.ell)
        h_cmd = point_velocity_command(
            e_i, e_heard, desired_point_velocity(obs.ref, p.ell), p.k_p, p.k_c
        )
        v, w = unicycle_from_point(h_cmd, float(obs.pose[2]), p.ell)
        v, w = min(max(v, -p.v_max), p.v_max), min(max(w, -p.w_max), p.w_max)
        self._last = {
            "v_cmd": v,
            "w_cmd": w,
            "formation_error": float(np.hypot(e_i[0], e_i[1])),
            "heard": float(len(heard)),
        }
        return np.array([v, w])

    def track(self, obs: Observation, vel_cmd: np.ndarray) -> np.ndarray:
        """Wheel torques (2,) [N m]: the inner wheel-speed loop (:func:`wheel_torque`) on
        the wheel speeds of eq. (4) at ``vel_cmd`` [v, w]."""
        robot = self.robot
        dt = 0.0 if self._t_last is None else obs.t - self._t_last
        self._t_last = obs.t
        omega = wheel_speeds(float(obs.vel[0]), float(obs.vel[1]), robot.r, robot.b)
        v, w = float(vel_cmd[0]), float(vel_cmd[1])
        tau, self._integral = wheel_torque(
            wheel_speeds(v, w, robot.r, robot.b),
            omega,
            self._integral,
            dt,
            self.p,
            robot.torque_limit,
        )
        return tau

    def series(self) -> dict[str, float | np.ndarray]:
        """``v_cmd`` [m/s], ``w_cmd`` [rad/s] the velocity command after clipping (before
        a safety filter: docs/safety.md records the filtered one), ``formation_error``
        |e_i| [m] (the point ahead's), ``heard`` the number of robots heard, at the last
        step."""
        return dict(self._last)
