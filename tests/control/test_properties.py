"""Algebraic properties of the law, property-tested with hypothesis."""

from __future__ import annotations

import dataclasses

import numpy as np
from control_snapshots import LAW_OUTPUTS, random_snapshot
from hypothesis import given, settings
from hypothesis import strategies as st

from formation_ctrl.control import Gains
from formation_ctrl.control.trig import heading_trig
from formation_ctrl.controllers.do2008 import team_control

FIELDS = LAW_OUTPUTS


def _close(a, b, rtol):
    for name in FIELDS:
        x, y = getattr(a, name), getattr(b, name)
        scale = max(1.0, float(np.abs(y).max()))
        np.testing.assert_allclose(x, y, rtol=rtol, atol=rtol * scale, err_msg=name)


@given(st.floats(-1e4, 1e4, allow_nan=False))
def test_heading_trig_identities(x):
    s, c, s1, c1 = (float(v[0]) for v in heading_trig(np.array([x])))
    tol = 1e-13 * max(1.0, abs(x))
    assert abs(s * x - np.sin(x)) <= tol
    assert abs(c * x - (np.cos(x) - 1.0)) <= tol
    # x s' + s = cos x and x c' + c = -sin x (product rule on x s = sin x, x c = cos x - 1)
    assert abs(x * s1 + s - np.cos(x)) <= 10 * tol
    assert abs(x * c1 + c + np.sin(x)) <= 10 * tol


def _permuted_gains(g: Gains, perm: np.ndarray) -> Gains:
    return dataclasses.replace(
        g,
        k=g.k[perm],
        L=g.L[perm],
        Gamma=g.Gamma[perm],
        a_ij=g.a_ij[np.ix_(perm, perm)],
        b_ij=g.b_ij[np.ix_(perm, perm)],
    )


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 10_000), st.randoms(use_true_random=False))
def test_relabelling_robots_permutes_the_outputs(seed, rnd):
    snap = random_snapshot(seed)
    n = snap.pose.shape[0]
    perm = np.array(rnd.sample(range(n), n))
    base = team_control(*snap.args())
    dims = dataclasses.replace(snap.dims, r=snap.dims.r[perm], b=snap.dims.b[perm])
    out = team_control(
        snap.pose[perm],
        snap.vel[perm],
        snap.theta_hat[perm],
        snap.offsets[perm],
        snap.ref,
        _permuted_gains(snap.gains, perm),
        dims,
    )
    for name in FIELDS:
        want = getattr(base, name)[perm]
        scale = max(1.0, float(np.abs(want).max()))
        np.testing.assert_allclose(
            getattr(out, name), want, rtol=1e-11, atol=1e-11 * scale, err_msg=name
        )
    np.testing.assert_array_equal(out.neighbours, base.neighbours[np.ix_(perm, perm)])


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 10_000), st.floats(-50, 50), st.floats(-50, 50))
def test_shifting_positions_and_offsets_together_changes_nothing(seed, dx, dy):
    """Omega_i depends on q_i - q_od - l_i and on q_ij only: a common shift of every q_i and
    every l_i leaves the law unchanged (to the rounding of the shifted coordinates)."""
    snap = random_snapshot(seed)
    shift = np.array([dx, dy])
    pose = snap.pose.copy()
    pose[:, :2] += shift
    out = team_control(pose, snap.vel, snap.theta_hat, snap.offsets + shift, *snap.args()[4:])
    _close(out, team_control(*snap.args()), rtol=1e-7)


@settings(max_examples=20, deadline=None)
@given(st.integers(0, 10_000))
def test_a_robot_that_hears_nobody_is_its_own_team(seed):
    """Robot 0 moved (with its offset) 1 km away: its law is the N = 1 law, bit for bit."""
    snap = random_snapshot(seed)
    pose, offsets = snap.pose.copy(), snap.offsets.copy()
    pose[0, :2] += 1000.0
    offsets[0] += 1000.0
    base = team_control(pose, snap.vel, snap.theta_hat, offsets, *snap.args()[4:])
    assert not base.neighbours[0].any() and not base.neighbours[:, 0].any()
    g = snap.gains
    alone = Gains(
        k0=float(g.k0),
        k=g.k[:1],
        L=g.L[:1],
        Gamma=g.Gamma[:1],
        psi=g.psi,
        bump=g.bump,
        p=g.p,
        a_ij=1.0,
        b_ij=2.0,
    )
    dims = dataclasses.replace(snap.dims, r=snap.dims.r[:1], b=snap.dims.b[:1])
    one = team_control(
        pose[:1], snap.vel[:1], snap.theta_hat[:1], offsets[:1], snap.ref, alone, dims
    )
    for name in FIELDS:
        np.testing.assert_array_equal(getattr(one, name)[0], getattr(base, name)[0], err_msg=name)
