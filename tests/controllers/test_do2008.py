"""The do2008 controller: its per-robot face equals its team face and the team law, for
both backends; its update of theta_hat; its refusals; locality; Gains validation."""

from __future__ import annotations

import numpy as np
import pytest
from control_snapshots import LAW_OUTPUTS, random_snapshot

from formation_ctrl.control import Gains, RobotDims
from formation_ctrl.controllers import Messages, NeighbourStates, Observation, RobotInfo
from formation_ctrl.controllers.base import TeamNeighbours, TeamObservation
from formation_ctrl.controllers.do2008 import Do2008, Do2008Team, team_control
from formation_ctrl.controllers.exchange import exchange
from formation_ctrl.errors import ConfigError, FormationCtrlError


def _robots(snap, control_dt=None):
    n = snap.pose.shape[0]
    r, b = snap.dims.team(n)
    return [
        RobotInfo(i, f"r{i}", snap.offsets[i], float(r[i]), float(b[i]), 1.0, 5.0, None, control_dt)
        for i in range(n)
    ]


def _params(snap, backend=None):
    return {"gains": snap.gains, "theta_hat0": snap.theta_hat, "backend": backend}


def _observation(snap, neighbours, i):
    j = np.flatnonzero(neighbours[i])
    heard = NeighbourStates(index=j, pose=snap.pose[j], vel=snap.vel[j], offset=snap.offsets[j])
    return Observation(t=0.0, pose=snap.pose[i], vel=snap.vel[i], ref=snap.ref, neighbours=heard)


def _robot_outputs(snap, neighbours, backend=None, control_dt=None):
    """Every robot's Do2008 through its two exchanges, robot i hearing ``neighbours[i]``."""
    ctrls = [Do2008(robot, _params(snap, backend)) for robot in _robots(snap, control_dt)]
    obs = [_observation(snap, neighbours, i) for i in range(len(ctrls))]
    sent = np.array([c.broadcast(o) for c, o in zip(ctrls, obs, strict=True)])
    taus = []
    for c, o in zip(ctrls, obs, strict=True):
        j = o.neighbours.index
        taus.append(c.step(o, Messages(index=j, data=sent[j])))
    return ctrls, sent, taus


def _law_output(ctrl, name):
    s1, s2 = ctrl.law.s1, ctrl.law.s2
    if name == "phi_ie":
        return s1.phi_ie[0]
    if name in ("v_ie", "w_ie"):
        return s2.varpi_ie[0, 0 if name == "v_ie" else 1]
    return getattr(s1 if hasattr(s1, name) else s2, name)[0]


@pytest.mark.parametrize("backend", ["numpy", "compiled"])
@pytest.mark.parametrize("seed", range(12))
def test_per_robot_equals_team(seed, backend):
    snap = random_snapshot(1000 + seed)
    team = team_control(*snap.args(), backend=backend)
    ctrls, sent, taus = _robot_outputs(snap, team.neighbours, backend)
    for i, c in enumerate(ctrls):
        np.testing.assert_array_equal(taus[i], c.law.s2.tau[0])
        for name in (*LAW_OUTPUTS, "v_ie", "w_ie"):
            want = getattr(team, name)[i]
            np.testing.assert_allclose(
                _law_output(c, name),
                want,
                rtol=1e-12,
                atol=1e-12 * max(1.0, np.abs(want).max()),
                err_msg=name,
            )
        assert sent[i, 0] == team.alpha_v[i]


@pytest.mark.parametrize("backend", ["numpy", "compiled"])
def test_team_face_equals_per_robot_face_bit_for_bit(backend):
    """Do2008Team through the runner's exchange gives each robot's Do2008 numbers, series
    included, over two sampled ticks (theta_hat moved on by the first)."""
    snap = random_snapshot(7, n=6)
    nbr = team_control(*snap.args()).neighbours
    robots = _robots(snap, control_dt=0.01)
    team = Do2008Team(robots, _params(snap, backend))
    k = int(nbr.sum(axis=1).max())
    index = np.full((6, k), -1)
    for i in range(6):
        j = np.flatnonzero(nbr[i])
        index[i, : j.size] = j
    idx = np.where(index >= 0, index, 0)
    obs = TeamObservation(
        0.0,
        snap.pose,
        snap.vel,
        snap.ref,
        TeamNeighbours(
            index=index, pose=snap.pose[idx], vel=snap.vel[idx], offset=snap.offsets[idx]
        ),
    )
    ctrls, _, _ = _robot_outputs(snap, nbr, backend, control_dt=0.01)
    for tick in range(2):
        tau = exchange(team, obs)
        series = team.series()
        # phi_ie of eq. (15): the heading less alpha_phi, never wrapped
        np.testing.assert_array_equal(
            series["phi_ie"][:, 0], snap.pose[:, 2] - series["alpha"][:, 0]
        )
        if tick:
            sent = np.array([c.broadcast(_observation(snap, nbr, i)) for i, c in enumerate(ctrls)])
            for i, c in enumerate(ctrls):
                o = _observation(snap, nbr, i)
                np.testing.assert_array_equal(
                    c.step(o, Messages(o.neighbours.index, sent[o.neighbours.index])), tau[i]
                )
        for i, c in enumerate(ctrls):
            for name, value in c.series().items():
                np.testing.assert_array_equal(value, series[name][i], err_msg=name)
    assert set(series) == {"theta_hat", "alpha", "phi_ie"}


def test_robot_hearing_more_robots_than_its_band_changes_nothing():
    """Messages from robots heard but beyond b_ij contribute exactly zero (property 3)."""
    snap = random_snapshot(77)
    team = team_control(*snap.args())
    everyone = ~np.eye(snap.pose.shape[0], dtype=bool)
    _, _, taus = _robot_outputs(snap, everyone)
    for i, tau in enumerate(taus):
        np.testing.assert_allclose(tau, team.tau[i], rtol=1e-12, atol=1e-9)


def test_sampled_control_moves_theta_hat_continuous_does_not():
    """With a control period the step moves theta_hat by control_dt x rate (forward Euler of
    eq. 46) and records the estimate it used; without one (continuous time) the integrator
    owns theta_hat."""
    snap = random_snapshot(3)
    team = team_control(*snap.args())
    ctrls, _, _ = _robot_outputs(snap, team.neighbours, control_dt=1e-3)
    np.testing.assert_array_equal(ctrls[0].series()["theta_hat"], snap.theta_hat[0])
    np.testing.assert_array_equal(
        ctrls[0].theta_hat, snap.theta_hat[0] + 1e-3 * team.theta_hat_dot[0]
    )
    ctrls, _, _ = _robot_outputs(snap, team.neighbours, control_dt=None)
    np.testing.assert_array_equal(ctrls[0].theta_hat, snap.theta_hat[0])


def test_controller_refuses_missing_messages_and_bad_params():
    snap = random_snapshot(4)
    team = team_control(*snap.args())
    i = int(np.flatnonzero(team.neighbours.any(axis=1))[0])
    ctrl = Do2008(_robots(snap)[i], _params(snap))
    obs = _observation(snap, team.neighbours, i)
    with pytest.raises(FormationCtrlError, match="before broadcast"):
        ctrl.step(obs, Messages(np.zeros(0, int), np.zeros((0, 4))))
    ctrl.broadcast(obs)
    with pytest.raises(FormationCtrlError, match="no stage-one message"):
        ctrl.step(obs, Messages(np.array([99]), np.zeros((1, 4))))
    with pytest.raises(ConfigError, match="unknown params"):
        Do2008(_robots(snap)[0], {**_params(snap), "gain": 1.0})
    with pytest.raises(ConfigError, match="valid backends"):
        Do2008(_robots(snap)[0], _params(snap, "fortran"))


def test_locality_far_robot_does_not_change_tau_i():
    """Moving robot m outside i's disc and its neighbours' discs leaves tau_i bit-identical."""
    rng = np.random.default_rng(11)
    checked = 0
    for trial in range(20):
        snap = random_snapshot(2000 + trial, n=6)
        base = team_control(*snap.args())
        n = snap.pose.shape[0]
        q = snap.pose[:, :2]
        bmax = float(np.max(snap.gains.b_ij))
        m = n - 1
        moved = snap.pose.copy()
        # m far from everybody but allowed to sit near a far-away buddy so that m has neighbours
        moved[m, :2] = q.mean(axis=0) + rng.uniform(30, 60) * np.array([1.0, rng.uniform(-1, 1)])
        after = team_control(moved, *snap.args()[1:])
        for i in range(n - 1):
            nbrs = np.flatnonzero(base.neighbours[i])
            if m in nbrs or any(base.neighbours[j, m] for j in nbrs):
                continue
            assert np.linalg.norm(moved[m, :2] - q[i]) > bmax
            np.testing.assert_array_equal(after.tau[i], base.tau[i])
            np.testing.assert_array_equal(after.theta_hat_dot[i], base.theta_hat_dot[i])
            checked += int(base.neighbours[i].any())
    assert checked > 20, "too few robots with neighbours were checked"


def test_locality_with_changing_padding():
    """Far robot m gains neighbours of its own (K changes): tau of the others is unchanged."""
    snap = random_snapshot(31, n=7)
    base = team_control(*snap.args())
    moved = snap.pose.copy()
    far = snap.pose[:, :2].mean(axis=0) + np.array([200.0, 0.0])
    moved[5, :2] = far
    moved[6, :2] = far + np.array([0.5 * (snap.gains.a_ij[5, 6] + snap.gains.b_ij[5, 6]), 0.0])
    after = team_control(moved, *snap.args()[1:])
    assert after.neighbours[5, 6]
    checked = 0
    for i in range(5):
        nbrs = np.flatnonzero(base.neighbours[i])
        if {5, 6} & set(nbrs) or any(base.neighbours[j, 5] or base.neighbours[j, 6] for j in nbrs):
            continue
        np.testing.assert_array_equal(after.tau[i], base.tau[i])
        checked += 1
    assert checked >= 1


GOOD = dict(k0=0.1, k=2.0, L=4 * np.eye(2), Gamma=0.2 * np.eye(8), a_ij=3.6, b_ij=5.0)


@pytest.mark.parametrize(
    ("change", "match"),
    [
        (dict(k0=-0.1), "k0"),
        (dict(k0=np.ones(3)), "k0"),
        (dict(k=0.0), "Gains.k"),
        (dict(k=np.ones((2, 2))), "Gains.k"),
        (dict(L=np.eye(3)), "Gains.L"),
        (dict(L=np.array([[1.0, 2.0], [0.0, 1.0]])), "symmetric"),
        (dict(L=-np.eye(2)), "positive definite"),
        (dict(Gamma=np.eye(6)), "Gains.Gamma"),
        (dict(Gamma=np.diag([1, 1, 1, 1, 1, 1, 1, 0.0])), "positive definite"),
        (dict(psi="sigmoid"), "arctan"),
        (dict(bump="boxcar"), "Gains"),
        (dict(p=2), "Gains.p"),
        (dict(p=4.5), "Gains.p"),
        (dict(a_ij=5.0, b_ij=3.6), "a_ij < b_ij"),
        (dict(a_ij=0.0), "a_ij < b_ij"),
        (dict(a_ij=np.array([[0, 3.0], [3.5, 0]]), b_ij=5.0), "symmetric"),
        (dict(a_ij=np.ones((2, 3))), "a_ij"),
        (dict(k=np.ones(3), L=np.tile(np.eye(2), (4, 1, 1))), "team size"),
        (dict(k0=float("nan")), "finite"),
        (dict(b_ij=None), "required"),
    ],
)
def test_gains_validation(change, match):
    with pytest.raises(ConfigError, match=match):
        Gains(**{**GOOD, **change})


def test_gains_positional_order_is_the_documented_one():
    g = Gains(0.1, 2.0, 4 * np.eye(2), 0.2 * np.eye(8), "tanh", "polynomial", 5, 3.6, 5.0)
    assert (g.psi, g.bump, g.p, float(g.a_ij), float(g.b_ij)) == ("tanh", "polynomial", 5, 3.6, 5.0)


def test_gains_are_frozen_and_team_size_is_checked():
    g = Gains(**{**GOOD, "k": np.full(3, 2.0)})
    with pytest.raises(AttributeError):
        g.k0 = 1.0
    assert g.n == 3
    snap = random_snapshot(1, n=4)
    with pytest.raises(ConfigError, match="3 robots"):
        team_control(*snap.args()[:5], g, snap.dims)
    with pytest.raises(ConfigError, match=r"RobotDims\.r"):
        RobotDims(r=-1.0, b=0.5)
    with pytest.raises(ConfigError, match="theta_hat"):
        team_control(snap.pose, snap.vel, snap.theta_hat[:, :6], *snap.args()[3:])
