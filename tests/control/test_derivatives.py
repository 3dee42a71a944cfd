"""Every analytic rate of the law against numerical differentiation.

alpha_v_dot, alpha_phi_dot and alpha_w_dot are total time derivatives along the true motion
of the ideal plant (eq. 5); D_nu alpha_phi (the last term of (38)) is the rate of
alpha_phi along the velocity field nu_k = [cos phi_k, sin phi_k] alpha_v_k. Each is
compared with a 4-point central difference (error O(h^4)) of the quantity itself.
"""

from __future__ import annotations

import numpy as np
import pytest
from control_snapshots import random_snapshot
from scipy.integrate import solve_ivp

from formation_ctrl.control.trig import heading_trig, heading_trig_closed, heading_trig_series
from formation_ctrl.controllers.do2008 import team_control
from formation_ctrl.params import PAPER_ROBOT
from formation_ctrl.plants.ideal import vector_field

H = 5e-5  # [s]; the O(h^4) truncation and the eps/h rounding both stay below 1e-6 relative


def _torque(t: float, n: int) -> np.ndarray:
    i = np.arange(n)
    return np.column_stack([60 * np.sin(3 * t + i), 45 * np.cos(2 * t - i)])


def _trajectory(snap, offsets_in_time):
    """Ideal-plant states at t0 + dt for each dt, under a smooth open-loop torque."""
    n = snap.pose.shape[0]
    y0 = np.concatenate([snap.pose, snap.vel], axis=1).ravel()

    def rhs(t, y):
        return vector_field(y.reshape(n, 5), _torque(t, n), PAPER_ROBOT).ravel()

    states = {}
    for sign in (1.0, -1.0):
        dts = sorted((d for d in offsets_in_time if d * sign > 0), key=abs)
        sol = solve_ivp(
            rhs,
            (snap.t, snap.t + sign * max(abs(d) for d in dts)),
            y0,
            method="DOP853",
            rtol=1e-13,
            atol=1e-13,
            t_eval=[snap.t + d for d in dts],
        )
        for d, y in zip(dts, sol.y.T, strict=True):
            states[d] = y.reshape(n, 5)
    return states


def _eval(snap, state, t):
    return team_control(
        state[:, :3],
        state[:, 3:5],
        snap.theta_hat,
        snap.offsets,
        snap.reference.sample(t),
        snap.gains,
        snap.dims,
    )


def _central(f):
    """4-point central difference from f(-2h), f(-h), f(h), f(2h)."""
    return (8.0 * (f[H] - f[-H]) - (f[2 * H] - f[-2 * H])) / (12.0 * H)


def _assert_rate(numeric, analytic, name, rtol=1e-5):
    scale = max(1.0, float(np.max(np.abs(analytic))))
    err = np.abs(numeric - analytic)
    bad = err > rtol * np.maximum(np.abs(analytic), 1e-3 * scale)
    assert not bad.any(), f"{name}: analytic {analytic[bad]} numeric {numeric[bad]}"


@pytest.mark.parametrize("seed", range(12))
def test_rates_along_ideal_plant_trajectories(seed):
    snap = random_snapshot(500 + seed, n=5, margin=0.1)
    out0 = _eval(snap, np.concatenate([snap.pose, snap.vel], axis=1), snap.t)
    assert out0.neighbours.any()
    assert np.min(np.abs(out0.phi_ie)) < 1e-8 and np.max(np.abs(out0.phi_ie)) > 6.0
    states = _trajectory(snap, (-2 * H, -H, H, 2 * H))
    outs = {d: _eval(snap, s, snap.t + d) for d, s in states.items()}
    for name in ("alpha_v", "alpha_phi", "alpha_w"):
        numeric = _central({d: getattr(o, name) for d, o in outs.items()})
        _assert_rate(numeric, getattr(out0, name + "_dot"), name + "_dot")


@pytest.mark.parametrize("seed", range(12))
def test_D_nu_alpha_phi_is_the_rate_along_nu(seed):
    snap = random_snapshot(700 + seed, n=5, margin=0.1)
    out0 = team_control(*snap.args())
    heading = np.column_stack([np.cos(snap.pose[:, 2]), np.sin(snap.pose[:, 2])])
    nu = heading * out0.alpha_v[:, None]
    f = {}
    for d in (-2 * H, -H, H, 2 * H):
        pose = snap.pose.copy()
        pose[:, :2] += d * nu
        f[d] = team_control(
            pose,
            snap.vel,
            snap.theta_hat,
            snap.offsets,
            snap.reference.sample(snap.t + d),
            snap.gains,
            snap.dims,
        ).alpha_phi
    _assert_rate(_central(f), out0.D_nu_alpha_phi, "D_nu alpha_phi")


def test_rate_check_sees_a_dropped_beta_triple_prime(monkeypatch):
    """The rate test is sharp: with beta''' dropped from alpha_w_dot it fails on a snapshot."""
    import formation_ctrl.control.stage_one as stage_one_mod

    snap = random_snapshot(503, n=5, margin=0.1)
    states = _trajectory(snap, (-2 * H, -H, H, 2 * H))
    numeric = _central({d: _eval(snap, s, snap.t + d).alpha_w for d, s in states.items()})
    exact = stage_one_mod.pair_terms

    def without_beta3(q, nb, bump):
        pt = exact(q, nb, bump)
        return stage_one_mod.PairTerms(pt.q_ij, pt.beta1, pt.beta2, np.zeros_like(pt.beta3))

    monkeypatch.setattr(stage_one_mod, "pair_terms", without_beta3)
    wrong = team_control(*snap.args(), backend="numpy").alpha_w_dot  # patched numpy stage
    with pytest.raises(AssertionError, match="alpha_w_dot"):
        _assert_rate(numeric, wrong, "alpha_w_dot")


def test_heading_trig_against_definitions_and_its_own_derivatives():
    x = np.concatenate([np.linspace(-12, 12, 2001), [0.4999999, 0.5, 0.5000001, -0.5]])
    s, c, s1, c1 = heading_trig(x)
    nz = np.abs(x) > 0.3
    np.testing.assert_allclose(s[nz] * x[nz], np.sin(x[nz]), rtol=0, atol=1e-14)
    np.testing.assert_allclose(c[nz] * x[nz], np.cos(x[nz]) - 1, rtol=0, atol=1e-14)
    h = 1e-5
    sp, cp, _, _ = heading_trig(x + h)
    sm, cm, _, _ = heading_trig(x - h)
    np.testing.assert_allclose((sp - sm) / (2 * h), s1, rtol=0, atol=1e-9)
    np.testing.assert_allclose((cp - cm) / (2 * h), c1, rtol=0, atol=1e-9)
    s0, c0, s10, c10 = heading_trig(np.array([0.0, 1e-300, -1e-12]))
    np.testing.assert_array_equal(s0, [1.0, 1.0, 1.0])
    np.testing.assert_array_equal(c10, [-0.5, -0.5, -0.5])
    assert c0[0] == 0.0 and s10[0] == 0.0 and c0[2] == pytest.approx(5e-13, rel=1e-12)
    # the series and closed forms agree where they meet
    at = np.array([-0.5, -0.3, 0.3, 0.5])
    for a, b in zip(heading_trig_series(at), heading_trig_closed(at), strict=True):
        np.testing.assert_allclose(a, b, rtol=1e-14, atol=1e-16)
