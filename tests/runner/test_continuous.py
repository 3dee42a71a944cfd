"""The continuous-time law on the ideal plant: Lyapunov (44)/(48) and Theorem 1 of [Do2008].

The closed-loop runs are the runner's (``formation-ctrl run``) on
scenarios/paper_fig4_ideal.yaml, read back from their recordings."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from conftest import ROOT, gentle_fig4_ideal
from control_snapshots import random_snapshot

from formation_ctrl.control import RobotDims, phi_II, phi_II_rate
from formation_ctrl.controllers.do2008 import TeamLaw, team_control
from formation_ctrl.params import PAPER_ROBOT
from formation_ctrl.plants.ideal import (
    integrate_closed_loop,
    team_params,
    varpi_from_omega,
    vector_field,
)
from formation_ctrl.recording.reader import read_recording
from formation_ctrl.runner.run import run_scenario
from formation_ctrl.runner.start import with_initial_state
from formation_ctrl.scenario import load_scenario

SCENARIO = ROOT / "scenarios" / "paper_fig4_ideal.yaml"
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


def _lyapunov(data) -> np.ndarray:
    return data.team["lyapunov"][:, 0]


@pytest.mark.parametrize("adapt", [True, False])
def test_runner_lyapunov_falls_on_a_gentle_start(tmp_path: Path, adapt: bool) -> None:
    """On a gentle start the recorded phi_II (44) falls at every sample; with adaptation
    frozen theta_hat never moves, with it on it does."""
    out = run_scenario(gentle_fig4_ideal(adapt), tmp_path / "gentle.rrd")
    assert out.status == "completed", out.reason
    data = read_recording(out.path)
    V = _lyapunov(data)
    assert data.time[-1] == pytest.approx(2.0)
    assert np.isfinite(V).all() and np.all(np.diff(V) < 0.0)
    moved = np.abs(data.theta_hat - data.theta_hat[0]).max()
    assert (moved > 1e-3) if adapt else (moved == 0.0)


@pytest.mark.parametrize("adapt", [True, False])
def test_phi_II_falls_by_the_integral_of_eq_48(adapt: bool) -> None:
    """The gentle start's closed loop, the law inside the ideal plant's integrator
    (plants.ideal.integrate_closed_loop, as the runner drives it) with (48) integrated
    alongside: phi_II(t) - phi_II(0) equals that integral to 1e-9 and falls."""
    sc, pose0 = with_initial_state(gentle_fig4_ideal(adapt))
    params, n, g = team_params(sc), sc.n, sc.gains
    law = TeamLaw(g, sc.dims, n)

    def feedback(t, state, aux):
        ref = sc.reference.sample(t)
        out = law(state[:, :3], state[:, 3:5], aux[:-1].reshape(n, 8), sc.offsets, ref)
        rate = out.theta_hat_dot.ravel() if adapt else np.zeros(n * 8)
        return out.tau, np.append(rate, phi_II_rate(out, ref, g, params.D_bar))

    vel0 = varpi_from_omega(np.broadcast_to(sc.omega0, (n, 2)), params.r, params.b)
    run = integrate_closed_loop(
        params,
        np.concatenate([pose0, vel0], axis=1),
        feedback,
        (0.0, 2.0),
        aux0=np.append(sc.theta_hat0.ravel(), 0.0),
        t_eval=np.linspace(0.0, 2.0, 41),
    )
    assert run.status == 0, run.message
    V = []
    for t, y, aux in zip(run.t, run.state, run.aux, strict=True):
        ref, theta_hat = sc.reference.sample(t), aux[:-1].reshape(n, 8)
        out = law(y[:, :3], y[:, 3:5], theta_hat, sc.offsets, ref)
        V.append(
            phi_II(
                y[:, :3], y[:, 3:5], theta_hat, sc.offsets, ref, out, g, params.Theta, params.M_bar
            )
        )
    V = np.array(V)
    np.testing.assert_allclose(V - V[0], run.aux[:, -1], rtol=0, atol=1e-9)
    assert np.all(np.diff(V) < 0.0)


@pytest.fixture(scope="module")
def paper_run(tmp_path_factory):
    """Section V on the ideal plant, continuous-time, 60 s (seed 0), by the runner on
    scenarios/paper_fig4_ideal.yaml: run once per session, read back from its recording."""
    out = run_scenario(
        load_scenario(SCENARIO).resolve(), tmp_path_factory.mktemp("fig4_ideal") / "ideal.rrd"
    )
    return out, read_recording(out.path)


def test_paper_run_reaches_the_end(paper_run):
    out, data = paper_run
    assert out.status == "completed", out.reason
    assert data.status == "completed" and data.time[-1] == pytest.approx(60.0)


def test_theorem_1_no_collision(paper_run):
    """Eq. (11): no pair closer than R_lo_i + R_lo_j = 3.6 m at any accepted step (the
    recorded min gap is the window minimum over every step); Gap_all > 0 (Fig. 4e)."""
    _, data = paper_run
    n = data.n
    apart = data.distances[:, ~np.eye(n, dtype=bool)]  # every pair i != j, every sample
    assert np.isfinite(apart).all() and apart.min() > 3.6
    assert data.team["min_gap"].min() > 0.0


def test_theorem_1_convergence(paper_run):
    """Every position error below 0.1 m from some time before 45 s on; headings converge."""
    _, data = paper_run
    worst = np.linalg.norm(data.position_error, axis=2).max(axis=1)  # (T, N, 2) -> (T,)
    above = np.flatnonzero(worst >= 0.1)
    settle = data.time[above[-1] + 1] if above.size else 0.0
    assert settle < 45.0
    heading = np.angle(np.exp(1j * data.heading_error[-1]))
    assert np.all(np.abs(heading) < 0.02)


def test_lyapunov_never_increases_over_the_first_20_s(paper_run):
    """(48) <= 0: the recorded phi_II (44) never rises over the first 20 s."""
    _, data = paper_run
    first = data.time <= 20.0
    V = _lyapunov(data)[first]
    assert np.isfinite(V).all()
    assert np.all(np.diff(V) <= 1e-6 * V[0])
    # it falls, but stays high: the estimate-error term Theta_tilde^T Gamma^-1 Theta_tilde / 2
    # keeps most of it once theta_hat has been thrown off Theta (derivation.md §8)
    assert V[-1] < 0.9 * V[0]


def test_transient_is_reported_not_hidden(paper_run):
    """derivation.md §8: torque peaks ~1e8 N m in the first ms (the recorded window peak
    of the first sample period), theta_hat thrown off Theta."""
    _, data = paper_run
    peak = data.team["peak_tau"][:, 0]
    period = 1.0 / data.rate_hz
    assert peak.max() > 1e7 and data.time[np.argmax(peak)] <= period + 1e-9
    assert peak[data.time > 45.0].max() < 1e3
    d22_hat = data.theta_hat[-1, :, 6]
    assert np.max(np.abs(d22_hat - PAPER_ROBOT.Theta[6])) > 10.0


def test_the_runner_rejects_steps_through_non_finite_trial_states(tmp_path: Path) -> None:
    """The runner's continuous run of Fig. 4 (scenarios/paper_fig4_ideal.yaml) over its
    first 3 s: in the segment from t = 2 s DOP853 evaluates trial stages after a
    non-finite one; their feedback is non-finite, so the step is rejected and shrunk, and
    the run goes on (it stopped as failed there when the observation's sensing refused the
    non-finite positions)."""
    out = run_scenario(load_scenario(SCENARIO).resolve(horizon=3.0), tmp_path / "ideal.rrd")
    assert out.status == "completed", out.reason
    data = read_recording(out.path)
    assert data.status == "completed" and data.time[-1] == pytest.approx(3.0)
    assert np.isfinite(data.tau).all()
