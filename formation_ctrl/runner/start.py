"""The initial state of a run, as the scenario asks for it (derivation.md §3, §8)."""

from __future__ import annotations

import dataclasses

import numpy as np

from formation_ctrl.controllers.do2008 import team_control
from formation_ctrl.errors import ConfigError
from formation_ctrl.formations import headings_near
from formation_ctrl.plants.ideal import omega_from_varpi, varpi_from_omega
from formation_ctrl.scenario.resolve import ResolvedScenario


def _stage_one_at_t0(sc: ResolvedScenario, pose: np.ndarray):
    """The law at t0. Its virtual controls alpha_phi, alpha_v, alpha_w (eq. 30, 38) depend on
    positions, headings and the reference only, never on the robots' velocities
    (derivation.md §4), so the velocity passed here is irrelevant to them. Only the paper's
    law has them: another controller kind is a ConfigError."""
    if not sc.paper_law:
        raise ConfigError(
            f"{sc.source}: team.headings.mode near_alpha_phi and team.omega0 virtual use the "
            f"do2008 law's virtual controls; controller.kind {sc.controller.ref.kind!r} needs "
            "headings and omega0 given as numbers (or the defaults)"
        )
    r, b = sc.dims.team(sc.n)
    vel = np.zeros((sc.n, 2)) if sc.omega0 is None else varpi_from_omega(sc.omega0, r, b)
    ref = sc.reference.sample(0.0)
    return team_control(pose, vel, sc.theta_hat0, sc.offsets, ref, sc.gains, sc.dims)


def initial_pose(sc: ResolvedScenario) -> np.ndarray:
    """pose0 (N, 3), with each heading represented within pi of alpha_phi_i(t0) when the
    scenario asks for it (``headings.mode: near_alpha_phi``); otherwise as given."""
    pose = np.array(sc.pose0, dtype=float)
    if sc.headings_mode == "near_alpha_phi":
        pose[:, 2] = headings_near(pose[:, 2], _stage_one_at_t0(sc, pose).alpha_phi)
    return pose


def initial_omega(sc: ResolvedScenario, pose0: np.ndarray) -> np.ndarray:
    """Initial wheel speeds (N, 2) [rad/s]: the scenario's numbers, or for
    ``team.omega0: virtual`` the wheel speeds of eq. (4) that put each robot at its virtual
    controls, v_i = alpha_v_i(t0) (eq. 30) and w_i = alpha_w_i(t0) (eq. 38), so that
    varpi_ie(t0) = 0 (derivation.md §8: this removes the first milliseconds' torque peak)."""
    if sc.omega0 is not None:
        return np.array(sc.omega0, dtype=float)
    out = _stage_one_at_t0(sc, np.asarray(pose0, dtype=float))
    r, b = sc.dims.team(sc.n)
    return omega_from_varpi(np.column_stack([out.alpha_v, out.alpha_w]), r, b)


def with_initial_state(sc: ResolvedScenario) -> tuple[ResolvedScenario, np.ndarray]:
    """``(sc with omega0 resolved to numbers, pose0)``: the state a run starts from."""
    pose0 = initial_pose(sc)
    return dataclasses.replace(sc, omega0=initial_omega(sc, pose0)), pose0
