"""The initial state of a run, as the scenario asks for it (equations.md §3)."""

from __future__ import annotations

import numpy as np

from formation_ctrl.control import team_control
from formation_ctrl.formations import headings_near
from formation_ctrl.plants.ideal import varpi_from_omega
from formation_ctrl.scenario.resolve import ResolvedScenario


def initial_pose(sc: ResolvedScenario) -> np.ndarray:
    """pose0 (N, 3), with each heading represented within pi of alpha_phi_i(t0) when the
    scenario asks for it (``headings.mode: near_alpha_phi``); otherwise as given."""
    pose = np.array(sc.pose0, dtype=float)
    if sc.headings_mode == "near_alpha_phi":
        r, b = sc.dims.team(sc.n)
        vel = varpi_from_omega(sc.omega0, r, b)
        ref = sc.reference.sample(0.0)
        out = team_control(pose, vel, sc.theta_hat0, sc.offsets, ref, sc.gains, sc.dims)
        pose[:, 2] = headings_near(pose[:, 2], out.alpha_phi)
    return pose
