"""The ideal plant: eq. (4)-(6) of [Do2008], its RK4 plant and its closed-loop integrator."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import brentq

from formation_ctrl.errors import ConfigError
from formation_ctrl.params import PAPER_ROBOT, DiffDriveParams
from formation_ctrl.plants import mujoco as mjp
from formation_ctrl.plants.base import Plant
from formation_ctrl.plants.ideal import (
    STATUS_NONFINITE,
    IdealPlant,
    TeamDynamics,
    initial_state,
    integrate_closed_loop,
    omega_from_varpi,
    team_dynamics,
    varpi_from_omega,
    vector_field,
)

P = PAPER_ROBOT


def kinetic_energy(state: np.ndarray, params: DiffDriveParams) -> np.ndarray:
    """Eq. (1)-(3) of [Do2008]: T = omega^T M omega / 2 per robot [J], omega by eq. (4).

    ``M = [[m11, m12], [m12, m11]]``, so with ``omega = B varpi``:
    ``T = (m11 + m12)(omega_1 + omega_2)^2/4 + (m11 - m12)(omega_1 - omega_2)^2/4``.
    """
    dyn = team_dynamics(params, state.shape[0])
    omega = omega_from_varpi(state[:, 3:5], dyn.r, dyn.b)
    s, d = omega[:, 0] + omega[:, 1], omega[:, 0] - omega[:, 1]
    return 0.25 * (dyn.m11bar * s * s + dyn.m22bar * d * d)


finite = st.floats(-50.0, 50.0, allow_nan=False)


def _piecewise_torques(n: int, periods: int, seed: int) -> np.ndarray:
    return np.random.default_rng(seed).uniform(-40.0, 60.0, size=(periods, n, 2))


def test_rk4_plant_matches_adaptive_solver_under_zero_order_hold() -> None:
    n, dt, periods = 3, 0.05, 40
    taus = _piecewise_torques(n, periods, seed=1)
    pose0 = np.array([[0.0, 0.0, 0.3], [2.0, -1.0, -2.0], [-3.0, 4.0, 7.0]])
    vel0 = np.array([[0.5, 0.1], [-0.2, 1.0], [0.0, 0.0]])
    plant = IdealPlant(P, pose0, vel0=vel0, substep=1e-3)
    state = initial_state(P, pose0, vel0=vel0)
    worst = 0.0
    for k in range(periods):
        plant.apply(taus[k])
        plant.advance(dt)
        res = integrate_closed_loop(
            P,
            state,
            lambda t, s, a, tau=taus[k]: (tau, None),
            (k * dt, (k + 1) * dt),
            rtol=1e-12,
            atol=1e-12,
        )
        assert res.status == 0
        state = res.state[-1]
        worst = max(worst, float(np.max(np.abs(plant.state - state))))
    assert plant.t == pytest.approx(periods * dt)
    assert worst < 1e-8


def test_straight_line_steady_state_speed() -> None:
    """Eq. (5) with tau_1 = tau_2: w = 0 and v -> r (tau_1 + tau_2) / (2 d)."""
    plant = IdealPlant(P, np.zeros((1, 3)))
    plant.apply(np.array([[20.0, 20.0]]))
    plant.advance(2.0)  # 55 time constants m11bar / d = 36.5 ms
    s = plant.read()
    assert s.vel[0, 0] == pytest.approx(P.r * 40.0 / (2.0 * P.d11), rel=1e-12)
    assert s.vel[0, 1] == 0.0
    assert s.pose[0, 1] == 0.0


def test_turning_steady_state_solves_the_paper_dynamics() -> None:
    """Steady state of eq. (5).

    b c w^2 - d v + r (t1 + t2)/2 = 0 and -(c/b) v w - d w + r (t1 - t2)/(2b) = 0.
    """
    tau = np.array([30.0, 10.0])
    d, b, c, r = P.d11, P.b, P.c, P.r

    def v_of(w: float) -> float:
        return (b * c * w * w + 0.5 * r * tau.sum()) / d

    w_ss = brentq(lambda w: -(c / b) * v_of(w) * w - d * w + 0.5 * r * (tau[0] - tau[1]) / b, 0, 5)
    plant = IdealPlant(P, np.zeros((1, 3)))
    plant.apply(tau[None])
    plant.advance(4.0)
    v, w = plant.read().vel[0]
    assert w == pytest.approx(w_ss, rel=1e-9)
    assert v == pytest.approx(v_of(w_ss), rel=1e-9)
    assert w_ss == pytest.approx(0.15 * 20.0 / (2 * 0.5 * 10.0), rel=0.02)  # c is small here


@settings(max_examples=60, deadline=None)
@given(
    st.lists(finite, min_size=5, max_size=5),
    st.lists(st.floats(-300.0, 300.0, allow_nan=False), min_size=2, max_size=2),
)
def test_power_balance(state_l: list[float], tau_l: list[float]) -> None:
    """Along eq. (5), dT/dt = tau . omega - omega^T D omega (Cbar does no work).

    dT/dt from a central finite difference of T along the vector field.
    """
    state = np.array([state_l])
    tau = np.array([tau_l])
    f = vector_field(state, tau, P)
    h = 1e-6
    dT_num = (kinetic_energy(state + h * f, P) - kinetic_energy(state - h * f, P)) / (2 * h)
    omega = omega_from_varpi(state[:, 3:5], P.r, P.b)
    power = float(omega[0] @ tau[0] - P.d11 * omega[0, 0] ** 2 - P.d22 * omega[0, 1] ** 2)
    assert dT_num[0] == pytest.approx(power, rel=1e-6, abs=1e-6 * (1 + abs(power)))


def test_unforced_motion_loses_energy_monotonically() -> None:
    plant = IdealPlant(P, np.zeros((2, 3)), vel0=np.array([[2.0, 1.5], [-1.0, -3.0]]))
    T = [kinetic_energy(plant.state, P)]
    for _ in range(100):
        plant.advance(0.01)
        T.append(kinetic_energy(plant.state, P))
    T = np.array(T)
    assert np.all(np.diff(T, axis=0) < 0.0)
    assert np.all(T[-1] < 1e-8 * T[0])


@settings(max_examples=100, deadline=None)
@given(finite, finite, st.floats(0.05, 1.0), st.floats(0.1, 2.0))
def test_eq4_conversion_both_ways(v: float, w: float, r: float, b: float) -> None:
    omega = omega_from_varpi(np.array([[v, w]]), r, b)
    assert omega[0, 0] == pytest.approx((v + b * w) / r, rel=1e-12, abs=1e-9)
    assert omega[0, 1] == pytest.approx((v - b * w) / r, rel=1e-12, abs=1e-9)
    np.testing.assert_allclose(varpi_from_omega(omega, r, b), [[v, w]], rtol=1e-12, atol=1e-9)
    Bw = DiffDriveParams(r=r, b=b).B_w
    np.testing.assert_allclose(omega[0], Bw @ [v, w], rtol=1e-12, atol=1e-9)


def test_read_gives_wheel_speeds_and_body_velocity() -> None:
    plant = IdealPlant(P, np.array([[1.0, 2.0, 3.0]]), omega0=np.array([[4.0, 2.0]]))
    s = plant.read()
    assert isinstance(plant, Plant)
    assert s.n == 1 and s.t == 0.0
    np.testing.assert_allclose(s.vel, [[0.45, 0.3]])  # v = .15*6/2, w = .15*2/(2*.5)
    np.testing.assert_allclose(s.omega, [[4.0, 2.0]])
    np.testing.assert_allclose(s.body_vel, [[0.45, 0.0, 0.3]])
    assert s.pose.shape == (1, 3) and s.vel.shape == (1, 2) and s.body_vel.shape == (1, 3)


def test_heading_is_continuous_not_wrapped() -> None:
    plant = IdealPlant(P, np.zeros((1, 3)), substep=5e-3)
    plant.apply(np.array([[40.0, -40.0]]))
    plant.advance(10.0)
    phi = plant.read().pose[0, 2]
    assert phi > 3 * np.pi


def test_per_robot_parameters_equal_separate_runs() -> None:
    other = DiffDriveParams(m_c=20.0, I_c=9.0, d11=6.0, d22=14.0)
    pose0 = np.array([[0.0, 0.0, 0.0], [1.0, 1.0, 1.0]])
    tau = np.array([[15.0, 5.0], [-3.0, 12.0]])
    team = IdealPlant([P, other], pose0)
    singles = [IdealPlant(p, pose0[i : i + 1]) for i, p in enumerate([P, other])]
    team.apply(tau)
    team.advance(1.3)
    for i, s in enumerate(singles):
        s.apply(tau[i : i + 1])
        s.advance(1.3)
        np.testing.assert_array_equal(team.state[i], s.state[0])
    dyn = TeamDynamics.from_params([P, other], 2)
    assert dyn.D_bar[1, 0, 1] == pytest.approx(0.5 * 0.5 * (6.0 - 14.0))
    assert not np.allclose(team.state[0], team.state[1])


def test_closed_loop_carries_feedback_states() -> None:
    """aux_dot = v, phi = 0: aux is the distance travelled, equal to x - x0."""

    def feedback(t, state, aux):
        tau = np.array([[10.0 * np.cos(t), 10.0 * np.cos(t)]]) + 5.0
        return tau, state[:, 3]

    res = integrate_closed_loop(
        P,
        initial_state(P, np.zeros((1, 3))),
        feedback,
        (0.0, 3.0),
        aux0=np.zeros(1),
        t_eval=np.linspace(0.0, 3.0, 31),
    )
    assert res.status == 0 and res.success
    assert res.state.shape == (31, 1, 5) and res.aux.shape == (31, 1)
    np.testing.assert_allclose(res.aux[:, 0], res.state[:, 0, 0], atol=1e-9)
    assert res.state[-1, 0, 0] > 0.2


def test_nonfinite_feedback_stops_with_a_status() -> None:
    def feedback(t, state, aux):
        tau = np.full((1, 2), 10.0 if t < 0.5 else np.inf)
        return tau, np.zeros(1)

    res = integrate_closed_loop(
        P,
        initial_state(P, np.zeros((1, 3))),
        feedback,
        (0.0, 2.0),
        aux0=np.zeros(1),
        t_eval=np.linspace(0.0, 2.0, 201),
    )
    assert res.status == STATUS_NONFINITE and not res.success
    assert "non-finite" in res.message
    assert 0.49 <= res.t[-1] <= 0.5 <= res.t_nonfinite
    assert np.all(np.isfinite(res.state))


def test_terminal_event_stops_the_run() -> None:
    def far(t, y):
        return y[0] - 0.5

    far.terminal = True
    res = integrate_closed_loop(
        P,
        initial_state(P, np.zeros((1, 3))),
        lambda t, s, a: (np.full((1, 2), 20.0), None),
        (0.0, 10.0),
        events=far,
    )
    assert res.status == 1
    assert res.t_events[0][0] == pytest.approx(res.t[-1])
    assert res.state[-1, 0, 0] == pytest.approx(0.5, abs=1e-9)


def test_bad_shapes_are_config_errors() -> None:
    with pytest.raises(ConfigError, match="pose0"):
        IdealPlant(P, np.zeros((2, 2)))
    with pytest.raises(ConfigError, match="either"):
        IdealPlant(P, np.zeros((1, 3)), vel0=np.zeros((1, 2)), omega0=np.zeros((1, 2)))
    plant = IdealPlant(P, np.zeros((2, 3)))
    with pytest.raises(ConfigError, match="tau"):
        plant.apply(np.zeros((3, 2)))
    with pytest.raises(ConfigError, match="expected 2"):
        IdealPlant([P], np.zeros((2, 3)))


# --- the MuJoCo plant -------------------------------------------------------------------


def test_mujoco_plant_starts_rolling_at_the_given_speeds() -> None:
    pose0 = np.array([[1.0, -2.0, 7.0], [-4.0, 3.0, -0.5]])
    omega0 = np.array([[4.0, 2.0], [-1.0, 3.0]])
    plant = mjp.MujocoPlant(pose0, omega0=omega0)
    assert isinstance(plant, Plant) and plant.n == 2 and plant.t == 0.0
    s = plant.read()
    np.testing.assert_allclose(s.pose, pose0, atol=1e-12)
    np.testing.assert_allclose(s.omega, omega0)
    np.testing.assert_allclose(s.vel, varpi_from_omega(omega0, P.r, P.b))
    np.testing.assert_allclose(s.body_vel[:, [0, 2]], s.vel, atol=1e-12)
    assert np.all(np.abs(s.body_vel[:, 1]) < 1e-12)
    same = mjp.MujocoPlant(pose0, vel0=s.vel)
    np.testing.assert_allclose(same.read().omega, omega0, atol=1e-12)


def test_mujoco_heading_is_unwrapped_and_follows_the_ideal_plant() -> None:
    """Spinning at 3 rad/s for 3 s (the torques hold w; only damping is fought)."""
    vel0 = np.array([[0.0, 3.0]])
    tau = np.array([[100.0, -100.0]])
    plant, ideal = (
        mjp.MujocoPlant(np.zeros((1, 3)), vel0=vel0),
        IdealPlant(P, np.zeros((1, 3)), vel0),
    )
    for p in (plant, ideal):
        p.apply(tau)
        for _ in range(300):
            p.advance(0.01)
    a, b = plant.read(), ideal.read()
    assert a.pose[0, 2] > 2.5 * np.pi
    assert abs(a.pose[0, 2] - b.pose[0, 2]) < 5e-3
    assert np.hypot(*(a.pose[0, :2] - b.pose[0, :2])) < 5e-3
    np.testing.assert_allclose(a.vel, b.vel, atol=2e-3)  # v = b c w^2 / d = 0.091 m/s


def test_mujoco_advance_needs_whole_timesteps() -> None:
    plant = mjp.MujocoPlant(np.zeros((1, 3)), timestep=0.001)
    assert plant.timestep == 0.001
    plant.advance(0.003)
    assert plant.t == pytest.approx(0.003)
    with pytest.raises(ConfigError, match=r"whole multiple of the timestep 0\.001"):
        plant.advance(0.0025)
    with pytest.raises(ConfigError, match="whole multiple"):
        plant.advance(0.0)
    plant.advance(0.003)  # the steps of a period are kept, and follow a new timestep
    assert plant.t == pytest.approx(0.006)
    plant.model.opt.timestep = 0.0005
    plant.advance(0.003)
    assert plant.t == pytest.approx(0.009)
    with pytest.raises(ConfigError, match=r"timestep 0\.0005"):
        plant.advance(0.00075)


def test_mujoco_torque_limit_and_integrator_options() -> None:
    tau = np.array([[1000.0, -1000.0]])
    for limit, expect in ((None, 300.0), (50.0, 50.0), (math.inf, 1000.0)):
        plant = mjp.MujocoPlant(np.zeros((1, 3)), torque_limit=limit)
        plant.apply(tau)
        plant.advance(0.002)
        np.testing.assert_allclose(plant.data.actuator_force, [expect, -expect])
    plant = mjp.MujocoPlant(np.zeros((1, 3)), integrator="implicitfast")
    assert plant.model.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    with pytest.raises(ConfigError, match=r"valid: .*discrete"):
        mjp.MujocoPlant(np.zeros((1, 3)), integrator="verlet")
    with pytest.raises(ConfigError, match="torque_limit"):
        mjp.MujocoPlant(np.zeros((1, 3)), torque_limit=-1.0)


def test_mujoco_warnings_are_reported_by_name() -> None:
    plant = mjp.MujocoPlant(np.zeros((1, 3)), torque_limit=math.inf)
    plant.apply(np.array([[1e30, 0.0]]))
    assert "mjWARN_BADCTRL" in plant.advance(0.01).warnings
    plant.apply(np.zeros((1, 2)))
    assert plant.advance(0.01).warnings == ()
    plant.apply(np.array([[1e30, 0.0]]))  # raised again: reported again, by the same watch
    assert plant.advance(0.01).warnings == ("mjWARN_BADCTRL",)
    plant.data = plant.initial_data()  # a new MjData: its own counters
    plant.apply(np.array([[1e30, 0.0]]))
    assert plant.advance(0.01).warnings == ("mjWARN_BADCTRL",)


def test_warnings_raised_reports_only_the_block() -> None:
    plant = mjp.MujocoPlant(np.zeros((1, 3)), torque_limit=math.inf)
    watch = mjp.WarningsRaised(plant.data)
    plant.apply(np.array([[np.nan, 0.0]]))
    mujoco.mj_step(plant.model, plant.data)  # outside: not reported (MuJoCo prints it)
    with watch as raised:
        pass
    assert raised == []
    with watch as raised:
        mujoco.mj_step(plant.model, plant.data)
    assert raised == ["mjWARN_BADCTRL"]


def test_mujoco_replay_on_fresh_data_is_identical() -> None:
    plant = mjp.MujocoPlant(np.array([[0.0, 0.0, 0.2], [4.0, 0.0, 1.0]]))
    taus = np.random.default_rng(5).uniform(-10, 10, size=(50, 2, 2))
    d = plant.initial_data()
    for tau in taus:
        plant.apply(tau)
        plant.advance(0.01)
        d.ctrl[plant.index.ctrl] = tau
        mujoco.mj_step(plant.model, d, 5)
    np.testing.assert_array_equal(d.qpos, plant.data.qpos)
    np.testing.assert_array_equal(d.qvel, plant.data.qvel)
