"""kind: consensus (formation_ctrl/controllers/consensus.py): its parameters, its math
against finite differences, the per-robot face against an independent plain
implementation (tests/controllers/consensus_plain.py) to 1e-12, locality, anti-windup."""

from __future__ import annotations

import numpy as np
import pytest
from consensus_plain import PlainConsensusTeam

from formation_ctrl.controllers import NeighbourStates, Observation
from formation_ctrl.controllers.consensus import (
    Consensus,
    ConsensusParams,
    desired_point_velocity,
    formation_error,
    point_ahead,
    unicycle_from_point,
    wheel_torque,
)
from formation_ctrl.controllers.testing import (
    Tick,
    check_locality,
    check_team_face,
    robot_infos,
)
from formation_ctrl.errors import ConfigError
from formation_ctrl.reference import Sinusoid
from formation_ctrl.sensing import who_hears

DEFAULTS = ConsensusParams().model_dump()
REF = Sinusoid()


def random_ticks(seed: int, n: int = 6, count: int = 40, dt: float = 0.01) -> list[Tick]:
    """A team scattered over 16 m x 16 m (so that some hear each other and some do not),
    states jittering from tick to tick, on the paper's sinusoid."""
    rng = np.random.default_rng(seed)
    pose = np.column_stack([rng.uniform(-8, 8, (n, 2)), rng.uniform(-4, 4, n)])
    vel = rng.uniform([-1.0, -1.0], [3.0, 1.0], (n, 2))
    ticks = []
    for k in range(count):
        t = 3.0 + k * dt
        pose = pose + rng.normal(0.0, 0.02, pose.shape)
        vel = vel + rng.normal(0.0, 0.2, vel.shape)
        ticks.append(Tick(t, pose.copy(), vel.copy(), REF.sample(t)))
    return ticks


def offsets_of(n: int, seed: int) -> np.ndarray:
    return np.random.default_rng(seed + 1000).uniform(-10, 10, (n, 2))


@pytest.mark.parametrize("limit", [None, 150.0, 300.0])
@pytest.mark.parametrize("seed", range(6))
def test_per_robot_face_equals_the_plain_implementation(seed, limit):
    ticks = random_ticks(seed)
    offsets = offsets_of(6, seed)
    infos = robot_infos(offsets, torque_limit=limit)
    params = {"k_c": 0.7, "k_p": 1.3, "ell": 0.4, "w_max": 2.5}
    gains = {**DEFAULTS, **params}
    plain = PlainConsensusTeam(offsets, infos[0].r, infos[0].b, limit, gains)
    worst = check_team_face(plain, Consensus, infos, params, ticks, atol=1e-12)
    assert worst < 1e-12


def test_the_plain_comparison_sees_neighbours_and_saturation():
    """The comparison above is not vacuous: robots hear each other, the clip acts, the
    consensus term changes torques."""
    ticks = random_ticks(0)
    offsets = offsets_of(6, 0)
    assert all(who_hears(tk.pose[:, :2], 5.0).n_links > 0 for tk in ticks)
    alone = PlainConsensusTeam(offsets, 0.15, 0.5, None, {**DEFAULTS, "k_c": 0.0})
    with pytest.raises(AssertionError, match="robot"):
        check_team_face(alone, Consensus, robot_infos(offsets), {}, ticks)
    team = PlainConsensusTeam(offsets, 0.15, 0.5, 150.0, DEFAULTS)
    out = np.abs(
        [team(tk.t, tk.pose, tk.vel, tk.ref, who_hears(tk.pose[:, :2], 5.0)) for tk in ticks]
    )
    assert np.any(out == 150.0) and np.any(out < 150.0)


@pytest.mark.parametrize("seed", range(4))
def test_a_robot_outside_the_disc_changes_nothing(seed):
    ticks = random_ticks(seed)
    infos = robot_infos(offsets_of(6, seed), torque_limit=300.0)
    far = np.array([100.0, -40.0 * seed])
    assert check_locality(Consensus, infos, {}, ticks, moved=5, to=far) >= len(ticks)


def test_the_consensus_term_uses_exactly_the_robots_heard():
    """Two robots heard with formation errors e_1, e_2: the command is the plain sum."""
    info = robot_infos(np.zeros((3, 2)), torque_limit=None)[0]
    ctrl = Consensus(info, {"k_p": 0.0, "k_c": 1.0, "v_max": 100.0, "w_max": 100.0})
    ref = REF.sample(0.0)
    pose = np.array([0.0, 0.0, 0.0])
    heard_pose = np.array([[1.0, 0.0, 0.0], [0.0, 2.0, 0.0]])
    states = NeighbourStates(np.array([1, 2]), heard_pose, np.zeros((2, 2)), np.zeros((2, 2)))
    ctrl.step(Observation(0.0, pose, np.zeros(2), ref, states))
    e_i = formation_error(pose, np.zeros(2), ref, 0.5)
    e_sum = sum(formation_error(p, np.zeros(2), ref, 0.5) - e_i for p in heard_pose)
    h_cmd = desired_point_velocity(ref, 0.5) + e_sum
    v, w = unicycle_from_point(h_cmd, 0.0, 0.5)
    s = ctrl.series()
    assert s["heard"] == 2.0
    np.testing.assert_allclose([s["v_cmd"], s["w_cmd"]], [v, w], rtol=0, atol=1e-15)
    assert s["v_cmd"] == pytest.approx(ref.q_od_dot[0] + 1.0 - 0.0)


@pytest.mark.parametrize("seed", range(5))
def test_the_inverse_map_moves_the_point_ahead_at_the_command(seed):
    """[Lawton2003]: d/dt h(q + dt [v cos, v sin, w]) = h_dot_cmd (finite differences)."""
    rng = np.random.default_rng(seed)
    pose, h_dot, ell = rng.uniform(-3, 3, 3), rng.uniform(-2, 2, 2), rng.uniform(0.1, 1.0)
    v, w = unicycle_from_point(h_dot, pose[2], ell)
    eps = 1e-6

    def at(s):
        # exact unicycle flow over s (arc of radius v/w)
        phi = pose[2] + w * s
        x = pose[0] + v / w * (np.sin(phi) - np.sin(pose[2]))
        y = pose[1] - v / w * (np.cos(phi) - np.cos(pose[2]))
        return point_ahead(np.array([x, y, phi]), ell)

    fd = (at(eps) - at(-eps)) / (2 * eps)
    np.testing.assert_allclose(fd, h_dot, rtol=0, atol=1e-7)


@pytest.mark.parametrize("t", [0.0, 3.3, 17.0, 41.5])
def test_desired_point_velocity_is_the_derivative_of_the_desired_point(t):
    ell, offset, eps = 0.5, np.array([2.0, -1.0]), 1e-5
    pose = np.zeros(3)

    def desired(s):  # h^d = h(pose) - e
        return point_ahead(pose, ell) - formation_error(pose, offset, REF.sample(s), ell)

    fd = (desired(t + eps) - desired(t - eps)) / (2 * eps)
    np.testing.assert_allclose(desired_point_velocity(REF.sample(t), ell), fd, atol=1e-8)


def test_anti_windup_holds_the_integral_while_the_clip_acts():
    p = ConsensusParams()
    integral = np.zeros(2)
    omega_ref, omega = np.array([20.0, -20.0]), np.zeros(2)
    for _ in range(100):
        tau, integral = wheel_torque(omega_ref, omega, integral, 0.01, p, 100.0)
        np.testing.assert_array_equal(tau, [100.0, -100.0])
    np.testing.assert_array_equal(integral, [0.0, 0.0])
    # unclipped, the integral grows by err dt each tick
    tau, integral = wheel_torque(omega_ref, omega, np.zeros(2), 0.01, p, None)
    np.testing.assert_allclose(integral, [0.2, -0.2])
    np.testing.assert_allclose(
        tau, p.damping * omega_ref + p.k_omega * omega_ref + p.k_i * 0.2 * np.sign(omega_ref)
    )


def test_at_rest_on_its_place_the_robot_asks_the_feed_forward_only():
    """e_i = 0, heading phi_od, wheel speeds at the reference's: tau = d_nom omega_ref."""
    ref = REF.sample(0.0)
    offset = np.array([3.0, 4.0])
    info = robot_infos(offset[None], torque_limit=300.0)[0]
    ctrl = Consensus(info, {})
    pose = np.array([*(ref.q_od + offset), ref.phi_od])
    vel = np.array([ref.u_od, 0.5 * ref.phi_od_dot])  # v at u_od, w off: the PI acts
    tau = ctrl.step(Observation(0.0, pose, vel, ref))
    s = ctrl.series()
    assert s["formation_error"] == pytest.approx(0.0, abs=1e-14)
    v, w = unicycle_from_point(desired_point_velocity(ref, 0.5), ref.phi_od, 0.5)
    assert (s["v_cmd"], s["w_cmd"]) == (pytest.approx(v), pytest.approx(w))
    want = np.array([(v + 0.5 * w) / 0.15, (v - 0.5 * w) / 0.15])
    have = np.array([(vel[0] + 0.5 * vel[1]) / 0.15, (vel[0] - 0.5 * vel[1]) / 0.15])
    np.testing.assert_allclose(tau, 10.0 * want + 5.0 * (want - have), rtol=1e-13)


def test_series_has_the_same_names_every_step():
    ticks = random_ticks(3, count=3)
    info = robot_infos(offsets_of(6, 3))[0]
    ctrl = Consensus(info, {})
    names = set(ctrl.series())
    for tick in ticks:
        ctrl.step(Observation(tick.t, tick.pose[0], tick.vel[0], tick.ref))
        s = ctrl.series()
        assert set(s) == names == {"v_cmd", "w_cmd", "formation_error", "heard"}
        assert all(isinstance(v, float) for v in s.values())


@pytest.mark.parametrize(
    ("params", "match"),
    [
        (
            {"kp": 1.0},
            r"^controller\.params\.kp: unknown parameter; did you mean 'k_p'\? allowed: ell, k_p",
        ),
        ({"zzz": 1.0}, r"^controller\.params\.zzz: unknown parameter; allowed: ell, k_p, k_c"),
        ({"ell": 0.0}, r"^controller\.params\.ell: found 0\.0; .*greater than 0"),
        ({"k_c": -1.0}, r"^controller\.params\.k_c: found -1\.0; .*greater than or equal to 0"),
        ({"v_max": "fast"}, r"^controller\.params\.v_max: found 'fast'; .*number"),
        ({"k_p": float("inf")}, r"^controller\.params\.k_p: found inf; .*finite number"),
        ({"ell": True}, r"^controller\.params\.ell: found True; .*valid number"),
    ],
)
def test_bad_params_are_one_line_errors_naming_the_parameter(params, match):
    info = robot_infos(np.zeros((1, 2)))[0]
    with pytest.raises(ConfigError, match=match) as err:
        Consensus(info, params)
    assert "\n" not in str(err.value)


def test_defaults_are_the_documented_ones():
    assert DEFAULTS == {
        "ell": 0.5,
        "k_p": 1.0,
        "k_c": 0.5,
        "v_max": 4.0,
        "w_max": 3.0,
        "damping": 10.0,
        "k_omega": 5.0,
        "k_i": 20.0,
    }


@pytest.mark.parametrize("seed", range(3))
def test_the_velocity_face_is_step_split_in_two(seed):
    """step == track(velocity_command) bit for bit over a run of ticks (what a level-1
    safety filter relies on: unfiltered, the two halves are the law), and the command
    is the recorded v_cmd, w_cmd."""
    ticks = random_ticks(seed)
    info = robot_infos(offsets_of(6, seed), torque_limit=150.0)[0]
    whole, halves = Consensus(info, {}), Consensus(info, {})
    for tk in ticks:
        heard = who_hears(tk.pose[:, :2], 5.0).of(0)
        states = NeighbourStates(heard, tk.pose[heard], tk.vel[heard], np.zeros((len(heard), 2)))
        obs = Observation(tk.t, tk.pose[0], tk.vel[0], tk.ref, states)
        cmd = halves.velocity_command(obs)
        np.testing.assert_array_equal(halves.track(obs, cmd), whole.step(obs))
        s = halves.series()
        np.testing.assert_array_equal(cmd, [s["v_cmd"], s["w_cmd"]])
