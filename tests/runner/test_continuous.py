"""The continuous-time law on the ideal plant: Lyapunov (44)/(48) and Theorem 1 of [Do2008]."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from conftest import ROOT
from control_snapshots import random_snapshot

from formation_ctrl.continuous import paper_setup, simulate_continuous
from formation_ctrl.control import RobotDims, phi_II, phi_II_rate
from formation_ctrl.controllers.do2008 import team_control
from formation_ctrl.params import PAPER_ROBOT
from formation_ctrl.plants.ideal import vector_field
from formation_ctrl.recording.reader import read_recording
from formation_ctrl.runner.run import run_scenario
from formation_ctrl.scenario import load_scenario

SEED = 0
H = 1e-6  # [s]: along f the state moves by |f| H; |v_dot| reaches 1e4 here


def _closed_loop_states(snap, dts):
    """States (pose, vel, theta_hat) at ``x0 + dt f(x0)``, f the closed loop's vector field.

    The rate of phi_II along the closed loop at x0 is its directional derivative along
    ``(f(x0), 1)`` in (state, time): sampled here for central differences, no integration.
    """
    out = team_control(*snap.args())
    f = np.concatenate(
        [
            vector_field(np.concatenate([snap.pose, snap.vel], axis=1), out.tau, PAPER_ROBOT),
            out.theta_hat_dot,
        ],
        axis=1,
    )
    Y0 = np.concatenate([snap.pose, snap.vel, snap.theta_hat], axis=1)
    return H, {d: Y0 + d * H * f for d in dts}


def _phi_II_at(snap, Y, t):
    ref = snap.reference.sample(t)
    out = team_control(Y[:, :3], Y[:, 3:5], Y[:, 5:], snap.offsets, ref, snap.gains, snap.dims)
    return phi_II(
        Y[:, :3],
        Y[:, 3:5],
        Y[:, 5:],
        snap.offsets,
        ref,
        out,
        snap.gains,
        PAPER_ROBOT.Theta,
        PAPER_ROBOT.M_bar,
    )


def _on_paper_robot(snap, seed):
    """The snapshot with the paper robot's r, b and estimates within +-50 % of Theta."""
    rng = np.random.default_rng(seed)
    theta_hat = PAPER_ROBOT.Theta * (1.0 + 0.5 * rng.uniform(-1, 1, size=snap.theta_hat.shape))
    return dataclasses.replace(
        snap, dims=RobotDims(PAPER_ROBOT.r, PAPER_ROBOT.b), theta_hat=theta_hat
    )


@pytest.mark.parametrize("seed", range(8))
def test_phi_II_rate_is_eq_48_pointwise(seed):
    """d/dt of (44) along the closed loop equals (48), at states with pairs in the band."""
    snap = random_snapshot(900 + seed, n=5, margin=0.3)
    snap = _on_paper_robot(snap, seed)
    out0 = team_control(*snap.args())
    assert out0.neighbours.any()
    rate = phi_II_rate(out0, snap.ref, snap.gains, PAPER_ROBOT.D_bar)
    h, states = _closed_loop_states(snap, (-2, -1, 1, 2))
    f = {d: _phi_II_at(snap, Y, snap.t + d * h) for d, Y in states.items()}
    numeric = (8.0 * (f[1] - f[-1]) - (f[2] - f[-2])) / (12.0 * h)
    assert rate < 0.0
    assert numeric == pytest.approx(rate, rel=1e-5)


def test_phi_II_rate_check_is_sharp():
    """With a wrong true parameter the rate no longer matches (48): the check can fail."""
    snap = _on_paper_robot(random_snapshot(901, n=5, margin=0.3), 1)
    out0 = team_control(*snap.args())
    wrong = phi_II_rate(out0, snap.ref, snap.gains, 1.01 * PAPER_ROBOT.D_bar)
    h, states = _closed_loop_states(snap, (-2, -1, 1, 2))
    f = {d: _phi_II_at(snap, Y, snap.t + d * h) for d, Y in states.items()}
    numeric = (8.0 * (f[1] - f[-1]) - (f[2] - f[-2])) / (12.0 * h)
    assert numeric != pytest.approx(wrong, rel=1e-5)


def _gentle_setup():
    """Section V's team started 0.3 m off its formation slots, at speed, theta_hat = Theta."""
    setup = paper_setup(SEED)
    ref = setup["reference"].sample(0.0)
    n = setup["offsets"].shape[0]
    setup["pose0"] = np.column_stack(
        [ref.q_od + setup["offsets"] + 0.3, np.full(n, ref.phi_od + 0.2)]
    )
    setup["vel0"] = np.column_stack([np.full(n, ref.u_od), np.zeros(n)])
    setup["theta_hat0"] = np.tile(PAPER_ROBOT.Theta, (n, 1))
    return setup


@pytest.mark.parametrize("adapt", [True, False])
def test_runner_integrates_eq_48_alongside(adapt):
    """On a gentle start phi_II - phi_II(0) equals the integral of (48) to 1e-9; with
    adaptation frozen theta_hat never moves; with it on it does."""
    r = simulate_continuous(**_gentle_setup(), t_end=2.0, t_eval=np.linspace(0, 2, 41), adapt=adapt)
    assert r.status == 0
    np.testing.assert_allclose(r.phi_II - r.phi_II[0], r.phi_II_rate_integral, rtol=0, atol=1e-9)
    assert np.all(np.diff(r.phi_II) < 0.0)
    moved = np.abs(r.theta_hat - r.theta_hat[0]).max()
    assert (moved > 1e-3) if adapt else (moved == 0.0)


@pytest.fixture(scope="module")
def paper_run():
    """Section V on the ideal plant, continuous-time, 60 s (seed 0): run once per session."""
    t_eval = np.unique(np.concatenate([np.linspace(0.0, 0.01, 201), np.linspace(0.01, 60.0, 3000)]))
    return simulate_continuous(**paper_setup(SEED), t_end=60.0, t_eval=t_eval)


def test_paper_run_reaches_the_end(paper_run):
    assert paper_run.status == 0, paper_run.message
    assert paper_run.t[-1] == 60.0


def test_theorem_1_no_collision(paper_run):
    """Eq. (11): no pair closer than R_lo_i + R_lo_j = 3.6 m; Gap_all > 0 (Fig. 4e)."""
    assert paper_run.min_distance.min() > 3.6
    assert paper_run.gap_all.min() > 0.0


def test_theorem_1_convergence(paper_run):
    """Every position error below 0.1 m from some time before 45 s on; headings converge."""
    worst = paper_run.position_error.max(axis=1)
    above = np.flatnonzero(worst >= 0.1)
    settle = paper_run.t[above[-1] + 1] if above.size else 0.0
    assert settle < 45.0
    assert np.all(np.abs(paper_run.heading_error[-1]) < 0.02)


def test_lyapunov_never_increases_over_the_first_20_s(paper_run):
    r = paper_run
    first = r.t <= 20.0
    V = r.phi_II[first]
    assert np.all(np.diff(V) <= 1e-6 * V[0])
    # it falls, but stays high: the estimate-error term Theta_tilde^T Gamma^-1 Theta_tilde / 2
    # keeps most of it once theta_hat has been thrown off Theta (derivation.md §8)
    assert V[-1] < 0.9 * V[0]


def test_lyapunov_rate_matches_eq_48_along_the_run(paper_run):
    """phi_II(t) - phi_II(0) equals the integral of (48), integrated alongside the state."""
    r = paper_run
    first = r.t <= 20.0
    drift = r.phi_II[first] - r.phi_II[0] - r.phi_II_rate_integral[first]
    assert np.abs(drift).max() <= 1e-9 * r.phi_II[0]  # measured 1.9e-5 of 5.3e5 (seed 0)
    assert np.all(r.phi_II_rate <= 0.0)


def test_transient_is_reported_not_hidden(paper_run):
    """derivation.md §8: torque peaks ~1e8 N m in the first ms, theta_hat thrown off Theta."""
    r = paper_run
    peak = np.abs(r.tau).max(axis=(1, 2))
    assert peak.max() > 1e7 and r.t[np.argmax(peak)] < 0.005
    assert peak[r.t > 45.0].max() < 1e3
    d22_hat = r.theta_hat[-1, :, 6]
    assert np.max(np.abs(d22_hat - PAPER_ROBOT.Theta[6])) > 10.0


def test_the_runner_rejects_steps_through_non_finite_trial_states(tmp_path: Path) -> None:
    """The runner's continuous run of Fig. 4 (scenarios/paper_fig4_ideal.yaml) over its
    first 3 s: in the segment from t = 2 s DOP853 evaluates trial stages after a
    non-finite one; their feedback is non-finite, so the step is rejected and shrunk, and
    the run goes on (it stopped as failed there when the observation's sensing refused the
    non-finite positions)."""
    scenario = ROOT / "scenarios" / "paper_fig4_ideal.yaml"
    out = run_scenario(load_scenario(scenario).resolve(horizon=3.0), tmp_path / "ideal.rrd")
    assert out.status == "completed", out.reason
    data = read_recording(out.path)
    assert data.status == "completed" and data.time[-1] == pytest.approx(3.0)
    assert np.isfinite(data.tau).all()
