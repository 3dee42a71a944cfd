"""The barrier filter's core (formation_ctrl.safety): closed loops integrated here never
break the margin, the QP's solution meets the KKT conditions, an infeasible QP gives the
least-violating command inside the torque box and says so, and a robot's filtered command
depends only on what it heard."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import nnls

from formation_ctrl.controllers.base import SensedObstacles
from formation_ctrl.params import PAPER_ROBOT
from formation_ctrl.plants.ideal import IdealPlant
from formation_ctrl.safety import (
    BarrierParams,
    NominalDynamics,
    Situation,
    filter_torque,
    filter_velocity,
)
from formation_ctrl.safety.filter import torque_qp
from formation_ctrl.safety.qp import solve_filter_qp
from formation_ctrl.sensing import who_hears
from formation_ctrl.world import Boxes, StaticWorld
from formation_ctrl.world.sensing import obstacles_in_disc

R_LO = 1.8
MODEL = NominalDynamics.of(PAPER_ROBOT)


def _unicycle_step(pose: np.ndarray, vel: np.ndarray, dt: float) -> np.ndarray:
    """Exact integration of the unicycle kinematics over dt at constant [v, w]."""
    out = pose.copy()
    for i, (v, w) in enumerate(vel):
        phi = pose[i, 2]
        if abs(w) < 1e-12:
            out[i, :2] += v * dt * np.array([np.cos(phi), np.sin(phi)])
        else:
            out[i, 0] += v / w * (np.sin(phi + w * dt) - np.sin(phi))
            out[i, 1] += -v / w * (np.cos(phi + w * dt) - np.cos(phi))
        out[i, 2] += w * dt
    return out


def _heard(pose: np.ndarray, i: int, R_hi: float = 5.0) -> np.ndarray:
    return who_hears(pose[:, :2], np.full(len(pose), R_hi)).of(i)


def _gaps(pose: np.ndarray) -> float:
    d = np.linalg.norm(pose[:, None, :2] - pose[None, :, :2], axis=2)
    return float(np.min(d[np.triu_indices(len(pose), 1)]) - 2 * R_LO)


@settings(max_examples=8, deadline=None)
@given(st.floats(0.3, 2.0), st.floats(-0.8, 0.8), st.floats(0.2, 3.0))
def test_level1_head_on_never_breaks_the_margin(speed, lateral, gain):
    params = BarrierParams(barrier_gain=gain, margin=0.1, projection_distance=0.1)
    pose = np.array([[0.0, 0.0, 0.0], [9.0, lateral, np.pi]])
    worst, dt = np.inf, 0.005
    for _ in range(1600):
        cmd = np.zeros((2, 2))
        for i in range(2):
            js = _heard(pose, i)
            here = Situation.of(pose[i], [0, 0], R_LO, pose[js], None, np.full(len(js), R_LO))
            cmd[i], info = filter_velocity(here, [speed, 0.0], params)
            assert not info.infeasible
        pose = _unicycle_step(pose, cmd, dt)
        worst = min(worst, _gaps(pose))
    assert worst >= 0.1 - 1e-3  # margin, to the sampling of the command


@settings(max_examples=200, deadline=None)
@given(
    st.tuples(*[st.floats(-3.0, 3.0)] * 2, st.floats(-np.pi, np.pi)),
    st.floats(-np.pi, np.pi),
    st.tuples(st.floats(-2.0, 2.0), st.floats(-2.0, 2.0)),
    st.floats(0.1, 5.0),
    st.floats(0.0, 0.5),
)
def test_level1_with_one_robot_heard_projects_the_point_velocity_on_the_half_plane(
    other, phi, request, gain, margin
):
    # closed form (Wang, Ames & Egerstedt 2017): in the point's velocity u = T x the QP
    # is the projection of u_ref onto the half-plane -2 e . u <= gamma h / 2
    l, R_i, R_j = 0.1, 0.6, 0.9
    params = BarrierParams(barrier_gain=gain, margin=margin, projection_distance=l)
    pose_j = np.array([other[0] + 4.0, other[1], other[2]])
    here = Situation.of([0.0, 0.0, phi], [0.0, 0.0], R_i, pose_j[None], None, [R_j])
    x, info = filter_velocity(here, request, params)
    T = np.array([[np.cos(phi), -l * np.sin(phi)], [np.sin(phi), l * np.cos(phi)]])
    e = l * np.array([np.cos(phi), np.sin(phi)]) - (
        pose_j[:2] + l * np.array([np.cos(pose_j[2]), np.sin(pose_j[2])])
    )
    D = R_i + R_j + margin + 2.0 * l
    h = e @ e - D * D
    u_ref = T @ np.asarray(request)
    excess = -2.0 * e @ u_ref - 0.5 * gain * h
    u = u_ref + max(excess, 0.0) / (4.0 * e @ e) * 2.0 * e
    np.testing.assert_allclose(T @ x, u, rtol=1e-6, atol=1e-6)
    assert not info.infeasible
    if abs(excess) > 1e-5 * (1.0 + abs(h)):  # clearly binding or clearly slack
        assert info.active == int(excess > 0.0)
    assert info.min_barrier == pytest.approx(np.sqrt(e @ e) - D, abs=1e-12)


@pytest.mark.parametrize(("speed", "lateral"), [(1.5, 0.0), (1.0, 0.4), (2.0, -0.3)])
def test_level2_head_on_on_eq5_never_breaks_the_margin(speed, lateral):
    params = BarrierParams(barrier_gain=2.0, margin=0.1, projection_distance=0.1)
    plant = IdealPlant(
        PAPER_ROBOT,
        np.array([[0.0, 0.0, 0.0], [12.0, lateral, np.pi]]),
        vel0=np.full((2, 2), [speed, 0.0]),
        substep=1e-3,
    )
    worst, infeasible = np.inf, 0
    request = np.full(2, 10.0 * speed / PAPER_ROBOT.r)  # torques that hold the speed
    for _ in range(3000):
        s = plant.read()
        tau = np.zeros((2, 2))
        for i in range(2):
            js = _heard(s.pose, i)
            here = Situation.of(
                s.pose[i], s.vel[i], R_LO, s.pose[js], s.vel[js], np.full(len(js), R_LO)
            )
            tau[i], info = filter_torque(here, request, MODEL, 300.0, params)
            infeasible += info.infeasible
            assert np.all(np.abs(tau[i]) <= 300.0 + 1e-9)
        plant.apply(tau)
        plant.advance(0.002)
        worst = min(worst, _gaps(plant.read().pose))
    assert infeasible == 0
    assert worst >= 0.1 - 1e-3


def _wall() -> StaticWorld:
    return StaticWorld(
        names=("wall",),
        boxes=Boxes(
            center=np.array([[8.0, 0.0]]),
            half=np.array([[0.2, 5.0]]),
            yaw=np.zeros(1),
            owner=np.array([0]),
        ),
    )


def test_both_levels_stop_a_robot_driven_at_a_wall():
    world, params = _wall(), BarrierParams(barrier_gain=2.0, margin=0.1)
    pose = np.array([[0.0, 0.5, 0.2]])
    for _ in range(2000):
        sensed = obstacles_in_disc(pose[:, :2], np.array([5.0]), world)[0]
        here = Situation.of(pose[0], [0, 0], R_LO, obstacles=sensed)
        cmd, _ = filter_velocity(here, [1.5, 0.0], params)
        pose = _unicycle_step(pose, cmd[None], 0.005)
        assert world.clearance(pose[:, :2], np.array([R_LO]))[0] >= 0.1 - 1e-3
    plant = IdealPlant(PAPER_ROBOT, np.array([[0.0, 0.5, 0.2]]), vel0=np.array([[1.5, 0.0]]))
    for _ in range(2000):
        s = plant.read()
        sensed = obstacles_in_disc(s.pose[:, :2], np.array([5.0]), world)[0]
        here = Situation.of(s.pose[0], s.vel[0], R_LO, obstacles=sensed)
        tau, _ = filter_torque(here, [100.0, 100.0], MODEL, 300.0, params)
        plant.apply(tau[None])
        plant.advance(0.002)
        assert world.clearance(plant.read().pose[:, :2], np.array([R_LO]))[0] >= 0.1 - 1e-3


def _kkt_residual(P, q, G, h, lb, ub, x) -> float:
    """min over multipliers >= 0 on the active rows/bounds of ||P x + q + J^T lambda||."""
    tol = 1e-6
    rows = [G[k] for k in range(len(h)) if G[k] @ x - h[k] > -tol * (1 + abs(h[k]))]
    rows += [np.eye(2)[k] for k in range(2) if ub is not None and x[k] > ub[k] - tol]
    rows += [-np.eye(2)[k] for k in range(2) if lb is not None and x[k] < lb[k] + tol]
    grad = P @ x + q
    if not rows:
        return float(np.linalg.norm(grad))
    _, residual = nnls(np.array(rows).T, -grad)
    return float(residual)


@settings(max_examples=200, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_the_qp_solution_meets_the_kkt_conditions(seed):
    rng = np.random.default_rng(seed)
    m = int(rng.integers(1, 8))
    L = rng.normal(size=(2, 2))
    P = L @ L.T + 0.1 * np.eye(2)
    q = rng.normal(size=2) * 10
    G = rng.normal(size=(m, 2))
    h = rng.normal(size=m) + 1.0
    ub = np.full(2, 5.0)
    sol = solve_filter_qp(P, q, G, h, -ub, ub)
    x = sol.x
    assert np.all(np.abs(x) <= ub + 1e-9)
    if sol.feasible:
        assert np.all(G @ x <= h + 1e-7)
        scale = 1 + np.linalg.norm(P @ x) + np.linalg.norm(q)
        assert _kkt_residual(P, q, G, h, -ub, ub, x) <= 1e-6 * scale
        assert np.all(sol.slack == 0.0)
    else:
        assert np.any(G @ x > h + 1e-9) and np.all(sol.slack >= 0.0)


def test_an_infeasible_qp_gives_the_least_violating_command_inside_the_box():
    """Two obstacles 3.9 m apart on either side of a robot whose safety disc needs 2 x
    (1.8 + margin): no torque keeps both barriers, the filter says so and brakes within
    its motors' limit."""
    pose, vel = np.array([0.0, 0.0, 0.0]), np.array([1.0, 0.0])
    sensed = SensedObstacles(
        index=np.array([0, 1]),
        point=np.array([[1.95, 0.0], [-1.95, 0.0]]),
        distance=np.array([1.95, 1.95]),
    )
    params = BarrierParams(barrier_gain=2.0, margin=0.5)
    here = Situation.of(pose, vel, R_LO, obstacles=sensed)
    tau, info = filter_torque(here, [200.0, 200.0], MODEL, 100.0, params)
    assert info.infeasible and info.min_barrier < 0
    assert np.all(np.abs(tau) <= 100.0 + 1e-9)
    assert np.array_equal(info.requested, [200.0, 200.0]) and np.array_equal(info.filtered, tau)
    # least violating: no torque of the box (a grid) violates the rows less (weighted)
    grid = np.linspace(-100.0, 100.0, 81)
    violation = _violation(pose, vel, sensed, params)
    best = min(violation(np.array([a, b])) for a in grid for b in grid)
    assert violation(tau) <= best + 1e-6


def _violation(pose, vel, sensed, params):
    """sum of squared row violations of the level-2 obstacle barriers at tau (the rows
    are tested against their numpy form in tests/safety/test_rows.py)."""
    here = Situation.of(pose, vel, R_LO, obstacles=sensed)
    qp = torque_qp(here, np.zeros(2), MODEL, 100.0, params)

    def f(tau):
        return float(np.sum(np.maximum(qp.G @ tau - qp.h, 0.0) ** 2))

    return f


def test_a_robot_depends_only_on_what_it_heard():
    params = BarrierParams(barrier_gain=1.0, margin=0.1)
    pose = np.array([[0.0, 0.0, 0.0], [4.0, 0.5, np.pi], [20.0, 0.0, 0.0]])
    vel = np.array([[1.0, 0.0], [1.0, 0.0], [1.0, 0.0]])

    def robot0(p):
        js = _heard(p, 0)
        here = Situation.of(p[0], vel[0], R_LO, p[js], vel[js], np.full(len(js), R_LO))
        return filter_torque(here, [250.0, 250.0], MODEL, 300.0, params)

    tau, info = robot0(pose)
    assert info.active >= 1  # robot 1, heard, binds
    for far in ([30.0, -7.0, 1.0], [5.5, 4.0, 2.0], [-3.0, -4.2, 0.0]):  # outside the 5 m disc
        moved = pose.copy()
        moved[2] = far
        assert list(_heard(moved, 0)) == [1]
        assert np.array_equal(robot0(moved)[0], tau)
    moved = pose.copy()
    moved[2] = [3.0, -2.5, 1.6]  # inside: now heard, and it changes the command
    assert list(_heard(moved, 0)) == [1, 2] and not np.array_equal(robot0(moved)[0], tau)


def test_with_nothing_heard_the_request_passes_unchanged():
    params = BarrierParams()
    cmd, info = filter_velocity(Situation.of([0, 0, 0], [0, 0], R_LO), [1.0, 0.3], params)
    assert np.allclose(cmd, [1.0, 0.3]) and info.active == 0 and info.min_barrier == np.inf
    here = Situation.of([0, 0, 0], [1.0, 0.0], R_LO)
    tau, info = filter_torque(here, [20.0, -5.0], MODEL, 300.0, params)
    assert np.allclose(tau, [20.0, -5.0]) and not info.infeasible


def test_bad_parameters_are_refused():
    from formation_ctrl.errors import ConfigError

    for bad in (
        {"barrier_gain": 0.0},
        {"margin": -0.1},
        {"projection_distance": np.inf},
        {"v_max": -1.0},
    ):
        with pytest.raises(ConfigError):
            BarrierParams(**bad)


def test_a_pair_first_heard_while_closing_too_fast_is_not_certified():
    """At 5 m (first heard) closing at 4 m/s with gamma = 1: h_dot + gamma h < 0, so the
    second-order certificate no longer guarantees h >= 0, though the QP is feasible."""
    params = BarrierParams(barrier_gain=1.0, margin=0.1)
    here = Situation.of([0, 0, 0], [2.0, 0.0], R_LO, [[4.9, 0, np.pi]], [[2.0, 0.0]], [R_LO])
    _, info = filter_torque(here, [0.0, 0.0], MODEL, 300.0, params)
    assert not info.infeasible and info.min_barrier > 0 and not info.certified
    slow = Situation.of([0, 0, 0], [0.2, 0.0], R_LO, [[4.9, 0, np.pi]], [[0.2, 0.0]], [R_LO])
    assert filter_torque(slow, [0.0, 0.0], MODEL, 300.0, params)[1].certified


def test_the_traction_bound_is_a_box_about_the_wheels_damping_torque():
    from formation_ctrl.safety.filter import torque_box

    lo, hi = torque_box(np.array([0.0, 0.0]), MODEL, 300.0, 80.0)
    assert np.allclose(lo, -12.0) and np.allclose(hi, 12.0)  # r F = 0.15 x 80
    lo, hi = torque_box(np.array([1.5, 0.0]), MODEL, 300.0, 80.0)  # omega = 10 rad/s
    assert np.allclose(lo, 100.0 - 12.0) and np.allclose(hi, 100.0 + 12.0)
    lo, hi = torque_box(np.array([45.0, 0.0]), MODEL, 300.0, 80.0)  # beyond the motor
    assert np.allclose(lo, 300.0) and np.allclose(hi, 300.0)
    assert torque_box(np.zeros(2), MODEL, None, None) == (None, None)
    here = Situation.of([0, 0, 0], [1.5, 0.0], R_LO)
    params = BarrierParams(wheel_force_limit=80.0)
    tau, _ = filter_torque(here, [300.0, -300.0], MODEL, 300.0, params)
    assert np.allclose(tau, [112.0, 88.0])  # the request clipped to what traction carries
