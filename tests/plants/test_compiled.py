"""The compiled per-tick arithmetic (formation_ctrl.plants.compiled, the loops of
formation_ctrl.deviations) gives bit for bit what the numpy formulas it replaced give: the same
operations in the same order, NaN, infinities and signed zeros included."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from formation_ctrl.deviations import AdaptationOptions, compose, limit_torque
from formation_ctrl.params import PAPER_ROBOT, DiffDriveParams
from formation_ctrl.plants.compiled import (
    contact_state,
    planar_rates,
    team_vector_field,
    touching_pairs,
    unwrapped,
    write_heading_coefficients,
    yaw_arguments,
)
from formation_ctrl.plants.ideal import TeamDynamics, vector_field

R, B = 0.1, 0.26  # wheel radius, half axle [m]; any positive values
FINITE = st.floats(-1e3, 1e3, allow_nan=False, allow_infinity=False)
ANY = st.floats(allow_nan=True, allow_infinity=True, width=64)
SPECIAL = st.sampled_from([0.0, -0.0, np.nan, np.inf, -np.inf, 300.0, -300.0])


def same(a: np.ndarray, b: np.ndarray) -> bool:
    """Equal bit for bit: values (NaN equal to NaN), signs of zeros, dtype and shape."""
    a, b = np.asarray(a), np.asarray(b)
    return (
        a.shape == b.shape
        and a.dtype == b.dtype
        and np.array_equal(a, b, equal_nan=True)
        and np.array_equal(np.signbit(a), np.signbit(b))
    )


def team(n: int, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Flat qpos, qvel of ``n`` free-joint robots with two wheels (the contact model's
    layout, 9 qpos / 8 dofs each) and the (N, 4) rows [qpos, qvel, right, left wheel]."""
    rng = np.random.default_rng(seed)
    qpos, qvel = rng.normal(size=9 * n), rng.normal(size=8 * n) * 3.0
    for i in range(n):  # unit quaternions
        qpos[9 * i + 3 : 9 * i + 7] /= np.linalg.norm(qpos[9 * i + 3 : 9 * i + 7])
    rows = np.column_stack(
        (9 * np.arange(n), 8 * np.arange(n), 8 * np.arange(n) + 6, 8 * np.arange(n) + 7)
    )
    return qpos, qvel, rows


@settings(max_examples=40, deadline=None)
@given(st.integers(1, 30), st.integers(0, 2**32 - 1))
def test_contact_state_is_the_numpy_formulas(n: int, seed: int) -> None:
    qpos, qvel, rows = team(n, seed)
    phi = np.random.default_rng(seed + 1).uniform(-20.0, 20.0, n)
    c, s = np.cos(phi), np.sin(phi)
    pose, vel, omega, body_vel = contact_state(qpos, qvel, rows, phi, c, s, R, B)
    q = qpos[rows[:, :1] + np.arange(7)]
    qd = qvel[rows[:, 1:2] + np.arange(6)]
    w, x, y, z = q[:, 3:7].T
    wx, wy, wz = qd[:, 3:6].T
    yaw_rate = (
        (2.0 * (x * z - w * y)) * wx
        + (2.0 * (y * z + w * x)) * wy
        + (1.0 - 2.0 * (x * x + y * y)) * wz
    )
    vx, vy = qd[:, 0], qd[:, 1]
    o = qvel[rows[:, 2:]]
    assert same(pose, np.column_stack((q[:, :2], phi)))
    assert same(omega, o)
    assert same(
        vel, np.stack([0.5 * R * (o[:, 0] + o[:, 1]), 0.5 * R * (o[:, 0] - o[:, 1]) / B], axis=-1)
    )
    assert same(body_vel, np.column_stack((c * vx + s * vy, c * vy - s * vx, yaw_rate)))
    assert all(a.flags.c_contiguous for a in (pose, vel, omega, body_vel))


@settings(max_examples=40, deadline=None)
@given(st.integers(1, 30), st.integers(0, 2**32 - 1))
def test_yaw_is_the_numpy_heading_of_the_quaternion(n: int, seed: int) -> None:
    qpos, _, rows = team(n, seed)
    w, x, y, z = qpos[rows[:, :1] + np.arange(3, 7)].T
    expect = np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    assert same(np.arctan2(*yaw_arguments(qpos, rows[:, 0].copy())), expect)
    # a quarter turn about z: the heading is pi/2
    qpos[3:7] = [np.cos(np.pi / 4), 0.0, 0.0, np.sin(np.pi / 4)]
    assert abs(np.arctan2(*yaw_arguments(qpos, rows[:1, 0].copy()))[0] - np.pi / 2) < 1e-15


@settings(deadline=None)  # the first example compiles the loop (cold numba cache)
@given(arrays(float, 12, elements=ANY), arrays(float, 12, elements=ANY))
def test_unwrap_is_the_numpy_floored_remainder(phi: np.ndarray, yaw: np.ndarray) -> None:
    with np.errstate(all="ignore"):
        expect = phi + ((yaw - phi + np.pi) % (2.0 * np.pi) - np.pi)
    assert same(unwrapped(phi, yaw), expect)


def test_unwrap_continues_the_heading_across_pi() -> None:
    phi = np.array([3.1, -3.1, 2.0 * np.pi + 3.1, 0.5])
    yaw = np.array([-3.1, 3.1, -3.1, 0.7])
    turn = 2.0 * np.pi - 6.2
    np.testing.assert_allclose(
        unwrapped(phi, yaw), [3.1 + turn, -3.1 - turn, 2.0 * np.pi + 3.1 + turn, 0.7], rtol=1e-14
    )


@settings(max_examples=40, deadline=None)
@given(st.integers(1, 30), st.integers(0, 2**32 - 1))
def test_planar_rates_are_the_numpy_formulas(n: int, seed: int) -> None:
    rng = np.random.default_rng(seed)
    qvel = rng.normal(size=3 * n + 2) * 2.0
    adr = 3 * np.arange(n)[:, None] + np.arange(3) + 1  # x, y, yaw dofs
    phi = rng.uniform(-20.0, 20.0, n)
    c, s = np.cos(phi), np.sin(phi)
    vel, omega, body_vel = planar_rates(qvel, adr, c, s, R, B)
    qd = qvel[adr]
    forward = c * qd[:, 0] + s * qd[:, 1]
    v, w = forward, qd[:, 2]
    assert same(vel, np.column_stack((forward, qd[:, 2])))
    assert same(omega, np.stack([(v + B * w) / R, (v - B * w) / R], axis=-1))
    assert same(body_vel, np.column_stack((forward, c * qd[:, 1] - s * qd[:, 0], qd[:, 2])))


@settings(max_examples=30, deadline=None)
@given(st.integers(1, 20), st.integers(0, 2**32 - 1))
def test_heading_coefficients_land_where_the_index_says(n: int, seed: int) -> None:
    rng = np.random.default_rng(seed)
    wrap = rng.permutation(6 * n + 5)[: 6 * n].reshape(n, 6)
    phi = rng.uniform(-20.0, 20.0, n)
    c, s = np.cos(phi), np.sin(phi)
    prm = np.full(6 * n + 5, 7.0)
    write_heading_coefficients(prm, wrap, c, s, R)
    expect = np.full(6 * n + 5, 7.0)
    expect[wrap] = np.column_stack((c / R, s / R, c / R, s / R, -s, c))
    assert same(prm, expect)


@settings(max_examples=60, deadline=None)
@given(st.integers(2, 12), st.integers(0, 40), st.integers(0, 2**32 - 1))
def test_touching_pairs_are_the_numpy_unique_pairs(n: int, ncon: int, seed: int) -> None:
    rng = np.random.default_rng(seed)
    geom_robot = np.concatenate(([-1], np.repeat(np.arange(n), 3)))  # floor, 3 geoms each
    geom = rng.integers(0, geom_robot.shape[0], (ncon, 2)).astype(np.int32)
    robots = geom_robot[geom]
    a, b = robots[:, 0], robots[:, 1]
    keep = (a != b) & (a >= 0) & (b >= 0)
    code = np.unique(np.minimum(a[keep], b[keep]) * n + np.maximum(a[keep], b[keep]))
    expect = np.stack([code // n, code % n], axis=1).reshape(-1, 2)
    assert same(touching_pairs(geom_robot, geom, n), expect)


def test_touching_pairs_of_one_contact_between_robots_2_and_0() -> None:
    geom_robot = np.array([-1, 0, 0, 1, 2])
    geom = np.array([[4, 1], [0, 3], [2, 4], [1, 2]], dtype=np.int32)  # 2-0 twice, floor, self
    np.testing.assert_array_equal(touching_pairs(geom_robot, geom, 3), [[0, 2]])


def _limit_numpy(tau: np.ndarray, limit: float) -> tuple[np.ndarray, np.ndarray]:
    clipped = np.clip(tau, -limit, limit)
    return np.where(np.isfinite(tau), clipped, tau), np.any(np.abs(tau) > limit, axis=1)


@settings(deadline=None)  # the first example compiles the loop (cold numba cache)
@given(
    arrays(float, st.tuples(st.integers(1, 12), st.just(2)), elements=FINITE | SPECIAL),
    st.sampled_from([300.0, 1.0, np.inf]),
)
def test_limit_torque_is_numpy_clip_keeping_non_finite_requests(tau, limit) -> None:
    got, saturated = limit_torque(tau, limit)
    expect, expect_saturated = _limit_numpy(tau, limit)
    assert same(got, expect) and same(saturated, expect_saturated)


def test_limit_torque_clips_and_flags_the_robot() -> None:
    tau, saturated = limit_torque(np.array([[350.0, -10.0], [-301.0, np.inf], [5.0, 6.0]]), 300.0)
    np.testing.assert_array_equal(tau, [[300.0, -10.0], [-300.0, np.inf], [5.0, 6.0]])
    np.testing.assert_array_equal(saturated, [True, True, False])


def _rate_numpy(rate, theta_hat, saturated, options, dt):
    out = np.where(saturated[:, None], 0.0, rate) if options.freeze_while_saturated else rate
    lo, hi = options.lower, options.upper
    if dt is None:
        outward = ((theta_hat <= lo) & (out < 0.0)) | ((theta_hat >= hi) & (out > 0.0))
        return np.where(outward, 0.0, out)
    return (np.clip(theta_hat + dt * out, lo, hi) - theta_hat) / dt


@settings(deadline=None)  # the first example compiles the loop (cold numba cache)
@given(
    st.integers(1, 8),
    st.integers(0, 2**32 - 1),
    st.booleans(),
    st.sampled_from([None, 0.002, 0.01]),
    arrays(float, 6, elements=SPECIAL | st.floats(-2.0, 2.0)),
)
def test_projected_rate_is_the_numpy_projection(m, seed, freeze, dt, special) -> None:
    rng = np.random.default_rng(seed)
    rate, theta_hat = rng.normal(size=(m, 8)) * 50.0, rng.uniform(-1.0, 3.0, (m, 8))
    rate.flat[:3], theta_hat.flat[:3] = special[:3], special[3:]
    lower, upper = np.full(8, 0.0), np.full(8, 2.0)
    lower[1], upper[2] = -1.0, 0.0
    options = AdaptationOptions(True, freeze, lower, upper)
    saturated = rng.random(m) < 0.5
    with np.errstate(all="ignore"):
        expect = _rate_numpy(rate, theta_hat, saturated, options, dt)
        got = compose(None, options).rate(rate, theta_hat, saturated, dt)
    assert same(got, expect)


def test_projection_stops_the_estimate_at_the_bound() -> None:
    options = AdaptationOptions(True, True, np.zeros(8), np.ones(8))
    theta_hat = np.full((2, 8), 0.9)
    rate = compose(None, options).rate(
        np.full((2, 8), 100.0), theta_hat, np.array([False, True]), 0.01
    )
    np.testing.assert_allclose(theta_hat + 0.01 * rate, [[1.0] * 8, [0.9] * 8], rtol=1e-15)


@settings(max_examples=30, deadline=None)
@given(st.integers(1, 6), st.integers(0, 2**31 - 1))
def test_team_vector_field_is_eq5_of_the_numpy_plant(n: int, seed: int) -> None:
    """Eq. (5): the same products and sums in the same order as plants.ideal.vector_field
    (exact but for cos and sin, which libm and numpy may round differently)."""
    rng = np.random.default_rng(seed)
    other = DiffDriveParams(r=0.1, b=0.3, a=0.05, m_c=10.0, I_c=0.4, d11=8.0, d22=12.0)
    params = [PAPER_ROBOT, other][: 1 + n % 2]
    dyn = TeamDynamics.from_params([params[i % len(params)] for i in range(n)], n)
    state = rng.normal(0.0, 3.0, (n, 5))
    tau = rng.normal(0.0, 200.0, (n, 2))
    ours = team_vector_field(state, tau, dyn.r, dyn.b, dyn.c, dyn.m11bar, dyn.m22bar, dyn.D_bar)
    ref = vector_field(state, tau, dyn)
    assert same(ours[:, 2:], ref[:, 2:])
    np.testing.assert_allclose(ours[:, :2], ref[:, :2], rtol=4e-16, atol=0)
