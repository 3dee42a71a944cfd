"""A potential-field formation controller, written only against formation_ctrl.controllers
(docs/controllers.md): attraction to the robot's place q_od + l_i (eq. 8 of [Do2008]),
repulsion from the robots it heard, (v, w) from the field's direction, torques by a
wheel-speed P loop with a nominal damping feed-forward."""

import numpy as np

from formation_ctrl.controllers import Controller, Observation, RobotInfo

DEFAULTS = {"k_att": 1.0, "k_rep": 4.0, "k_phi": 3.0, "damping": 10.0, "k_omega": 5.0}


class PotentialField(Controller):
    def __init__(self, robot: RobotInfo, params: dict) -> None:
        super().__init__(robot, params)
        for name in set(params) - set(DEFAULTS):
            raise ValueError(f"unknown parameter {name!r}; allowed: {', '.join(DEFAULTS)}")
        self.k = {**DEFAULTS, **{name: float(value) for name, value in params.items()}}

    def step(self, obs: Observation, messages=None) -> np.ndarray:
        k, r, b, R_hi = self.k, self.robot.r, self.robot.b, self.robot.R_hi
        q, phi = obs.pose[:2], obs.pose[2]
        u = obs.ref.q_od_dot + k["k_att"] * (obs.ref.q_od + self.robot.offset - q)
        for q_j in obs.neighbours.pose[:, :2]:  # only the robots this one heard
            d = q - q_j
            dist = np.hypot(d[0], d[1])
            u = u + k["k_rep"] * (1.0 / dist - 1.0 / R_hi) * d / dist**2
        v = u[0] * np.cos(phi) + u[1] * np.sin(phi)
        w = k["k_phi"] * np.angle(np.exp(1j * (np.arctan2(u[1], u[0]) - phi)))
        omega_ref = np.array([v + b * w, v - b * w]) / r  # eq. (4), wheel 1 = right
        omega = np.array([obs.vel[0] + b * obs.vel[1], obs.vel[0] - b * obs.vel[1]]) / r
        tau = k["damping"] * omega_ref + k["k_omega"] * (omega_ref - omega)
        limit = self.robot.torque_limit
        return tau if limit is None else np.clip(tau, -limit, limit)
