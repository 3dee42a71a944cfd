"""An independent plain implementation of the consensus baseline (docs/controllers.md):
scalar loops over the team with ``math``, sharing no code with
formation_ctrl/controllers/consensus.py, as a team face (robot on axis 0, padded
neighbours) for :func:`formation_ctrl.controllers.testing.check_team_face`."""

from __future__ import annotations

import math

import numpy as np


class PlainConsensusTeam:
    """The whole team's torques, tick after tick; ``gains`` a dict of every parameter."""

    def __init__(self, offsets, r, b, limit, gains):
        self.offsets = [(float(x), float(y)) for x, y in offsets]
        self.r, self.b, self.limit, self.g = r, b, limit, gains
        self.integral = [[0.0, 0.0] for _ in self.offsets]
        self.t_last = None

    def error(self, pose, i, ref):
        """h_i - q_od - l_i - ell [cos phi_od, sin phi_od]."""
        ell = self.g["ell"]
        x, y, phi = (float(c) for c in pose[i])
        ex = x + ell * math.cos(phi) - ref.q_od[0] - self.offsets[i][0] - ell * math.cos(ref.phi_od)
        ey = y + ell * math.sin(phi) - ref.q_od[1] - self.offsets[i][1] - ell * math.sin(ref.phi_od)
        return ex, ey

    def __call__(self, t, pose, vel, ref, heard):
        g, r, b = self.g, self.r, self.b
        dt = 0.0 if self.t_last is None else t - self.t_last
        self.t_last = t
        tau = np.zeros((len(self.offsets), 2))
        for i in range(len(self.offsets)):
            ex, ey = self.error(pose, i, ref)
            # desired point velocity: q_od_dot + ell phi_od_dot [-sin phi_od, cos phi_od]
            ux = ref.q_od_dot[0] - g["ell"] * ref.phi_od_dot * math.sin(ref.phi_od) - g["k_p"] * ex
            uy = ref.q_od_dot[1] + g["ell"] * ref.phi_od_dot * math.cos(ref.phi_od) - g["k_p"] * ey
            for slot in range(heard.index.shape[1]):
                j = int(heard.index[i, slot])
                if j < 0:
                    continue
                fx, fy = self.error(pose, j, ref)
                ux += g["k_c"] * (fx - ex)
                uy += g["k_c"] * (fy - ey)
            phi = float(pose[i, 2])
            v = math.cos(phi) * ux + math.sin(phi) * uy
            w = (math.cos(phi) * uy - math.sin(phi) * ux) / g["ell"]
            v = min(max(v, -g["v_max"]), g["v_max"])
            w = min(max(w, -g["w_max"]), g["w_max"])
            want = ((v + b * w) / r, (v - b * w) / r)
            have = ((vel[i, 0] + b * vel[i, 1]) / r, (vel[i, 0] - b * vel[i, 1]) / r)
            for k in range(2):
                err = want[k] - have[k]
                new = self.integral[i][k] + err * dt
                out = g["damping"] * want[k] + g["k_omega"] * err + g["k_i"] * new
                if self.limit is not None and abs(out) > self.limit and (out > 0) == (err > 0):
                    new = self.integral[i][k]
                    out = g["damping"] * want[k] + g["k_omega"] * err + g["k_i"] * new
                if self.limit is not None:
                    out = min(max(out, -self.limit), self.limit)
                self.integral[i][k] = new
                tau[i, k] = out
        return tau
