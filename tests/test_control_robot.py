"""The per-robot controller equals the team path; locality; Gains validation."""

from __future__ import annotations

import numpy as np
import pytest
from control_snapshots import LAW_OUTPUTS, random_snapshot

from formation_ctrl.control import (
    Gains,
    RobotController,
    RobotDims,
    StageOneMsg,
    StateMsg,
    team_control,
)
from formation_ctrl.errors import ConfigError, FormationCtrlError


def _robot_outputs(snap, neighbours, adapt=True):
    n = snap.pose.shape[0]
    ctrls = [
        RobotController(i, snap.offsets[i], snap.dims, snap.gains, snap.theta_hat[i], adapt)
        for i in range(n)
    ]
    states = [StateMsg(i, snap.pose[i], snap.vel[i], snap.offsets[i]) for i in range(n)]
    heard = [[states[j] for j in np.flatnonzero(neighbours[i])] for i in range(n)]
    ones = [c.stage_one(states[i], heard[i], snap.ref) for i, c in enumerate(ctrls)]
    outs = [
        c.stage_two([ones[j] for j in np.flatnonzero(neighbours[i])]) for i, c in enumerate(ctrls)
    ]
    return ctrls, ones, outs


@pytest.mark.parametrize("seed", range(25))
def test_per_robot_equals_team(seed):
    snap = random_snapshot(1000 + seed)
    team = team_control(*snap.args())
    _, ones, outs = _robot_outputs(snap, team.neighbours)
    for i, out in enumerate(outs):
        for name in (*LAW_OUTPUTS, "v_ie", "w_ie"):
            want = getattr(team, name)[i]
            np.testing.assert_allclose(
                getattr(out, name),
                want,
                rtol=1e-12,
                atol=1e-12 * max(1.0, np.abs(want).max()),
                err_msg=name,
            )
        assert ones[i].alpha_v == team.alpha_v[i]


def test_robot_hearing_more_robots_than_its_band_changes_nothing():
    """Messages from robots heard but beyond b_ij contribute exactly zero (property 3)."""
    snap = random_snapshot(77)
    team = team_control(*snap.args())
    everyone = ~np.eye(snap.pose.shape[0], dtype=bool)
    _, _, outs = _robot_outputs(snap, everyone)
    for i, out in enumerate(outs):
        np.testing.assert_allclose(out.tau, team.tau[i], rtol=1e-12, atol=1e-9)


def test_advance_integrates_theta_hat_only_when_adapting():
    snap = random_snapshot(3)
    team = team_control(*snap.args())
    for adapt in (True, False):
        ctrls, _, outs = _robot_outputs(snap, team.neighbours, adapt)
        ctrls[0].advance(1e-3, outs[0].theta_hat_dot)
        expected = snap.theta_hat[0] + (1e-3 * outs[0].theta_hat_dot if adapt else 0.0)
        np.testing.assert_array_equal(ctrls[0].theta_hat, expected)


def test_controller_refuses_missing_messages_and_foreign_state():
    snap = random_snapshot(4)
    team = team_control(*snap.args())
    i = int(np.flatnonzero(team.neighbours.any(axis=1))[0])
    ctrl = RobotController(i, snap.offsets[i], snap.dims, snap.gains, snap.theta_hat[i])
    states = [
        StateMsg(j, snap.pose[j], snap.vel[j], snap.offsets[j]) for j in range(len(snap.pose))
    ]
    with pytest.raises(FormationCtrlError, match="state"):
        ctrl.stage_one(states[(i + 1) % len(states)], [], snap.ref)
    with pytest.raises(FormationCtrlError, match="before stage_one"):
        ctrl.stage_two([])
    heard = [states[j] for j in np.flatnonzero(team.neighbours[i])]
    ctrl.stage_one(states[i], heard, snap.ref)
    with pytest.raises(FormationCtrlError, match="no stage-one message"):
        ctrl.stage_two([StageOneMsg(99, 1.0, 0.0, np.zeros(2))])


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
