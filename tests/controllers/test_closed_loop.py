"""The do2008 closed loop compiled (formation_ctrl/controllers/do2008/closed_loop.py)
against the continuous runner's Python path (runner/continuous.py: the team face through
the exchange, numpy's eq. (5), scipy's DOP853): the same right-hand side, the same
controls at the integrated points, the same accepted steps; and offered only where it
applies."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import FIG4_IDEAL, fig4_ideal_variant, gentle_fig4_ideal

from formation_ctrl.controllers.do2008.closed_loop import rhs
from formation_ctrl.plants.ideal import team_dynamics, team_params, varpi_from_omega, vector_field
from formation_ctrl.runner.continuous import segment_integrator, team_control, team_feedback
from formation_ctrl.runner.controllers import ControlledTeam
from formation_ctrl.runner.start import with_initial_state
from formation_ctrl.scenario import load_scenario


def _loop(sc):
    """The run's team face, its Python feedback and control, as run_continuous builds them."""
    face = sc.controller.ref.load().team(sc.controller.robots, sc.controller.params)
    control = team_control(sc, face, ControlledTeam(sc.controller, face))
    return face, control, lambda t, s, a: team_feedback(control, face, t, s, a)


def _y0(sc, pose0, face):
    r, b = sc.dims.team(sc.n)
    state = np.concatenate([pose0, varpi_from_omega(sc.omega0, r, b)], axis=1)
    return np.concatenate([state.ravel(), np.asarray(face.state(), float).ravel()])


@pytest.fixture(scope="module")
def fig4():
    sc, pose0 = with_initial_state(load_scenario(FIG4_IDEAL).resolve(horizon=0.05))
    face, control, feedback = _loop(sc)
    return sc, _y0(sc, pose0, face), face, control, feedback


def test_the_right_hand_side_is_the_python_paths(fig4) -> None:
    """At states around Fig. 4's start (every robot hearing some others) and times along
    the reference: eq. (5) under the team's tick, and eq. (46), to rounding (the two
    differ only where numpy's and the C library's cos, sin, arctan do, in the last bit)."""
    sc, y0, face, _, feedback = fig4
    n, dyn = sc.n, team_dynamics(team_params(sc), sc.n)
    system = face.compiled_closed_loop(sc.reference, dyn)
    rng = np.random.default_rng(3)
    for t in (0.0, 0.4, 7.3, 31.0):
        y = y0 + rng.normal(scale=0.02, size=y0.size)
        state = y[: 5 * n].reshape(n, 5)
        tau, rate = feedback(t, state, y[5 * n :])
        want = np.concatenate([vector_field(state, tau, dyn).ravel(), rate])
        assert np.isfinite(want).all()
        got = rhs(t, y, system.args)
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12 * np.abs(want).max())


def test_a_non_finite_state_gives_a_non_finite_rate(fig4) -> None:
    sc, y0, face, _, _ = fig4
    system = face.compiled_closed_loop(sc.reference, team_dynamics(team_params(sc), sc.n))
    y = y0.copy()
    y[7] = np.nan
    assert np.isnan(rhs(0.0, y, system.args)).all()


def test_the_observed_controls_are_the_team_tick(fig4) -> None:
    """What the compiled segment reports at its points (accepted steps and record times)
    is the runner's tick there: torques, saturation, every series of the law."""
    sc, y0, face, control, feedback = fig4
    n = sc.n
    seg = segment_integrator(sc, face, feedback)(0.0, 0.01, y0, np.array([0.005, 0.01]))
    assert seg.status == 0 and seg.ticks is not None and seg.times.size > 100
    for m in range(0, seg.times.size, 11):
        y = seg.ys[m]
        got = seg.ticks(m)
        want = control(float(seg.times[m]), y[: 5 * n].reshape(n, 5), y[5 * n :].reshape(n, -1))
        np.testing.assert_allclose(got.tau, want.tau, rtol=1e-11, atol=0)
        np.testing.assert_array_equal(got.saturated, want.saturated)
        assert list(got.series) == list(want.series)
        for name, value in want.series.items():
            assert got.series[name].shape == value.shape, name
            np.testing.assert_allclose(got.series[name], value, rtol=1e-11, atol=1e-14)


def test_the_accepted_steps_are_the_python_paths() -> None:
    """A 2 s run (Section V's team started near its slots, both paths from the same
    state, recorded at 200 Hz): as many accepted steps, and the same solution to 1e-9
    relative at every record time and at the end (measured: 2.5e-14). The steps' own
    times agree to 1e-6 only (measured: 4e-8): the step-size control turns the last-bit
    differences of numpy's and the C library's cos, sin and arctan into relative
    differences of the error estimate many orders larger, which move each step a little
    along the same solution."""
    sc, pose0 = with_initial_state(gentle_fig4_ideal(True))
    grid = np.arange(1, 401) / 200.0
    segs = []
    for compiled in (True, False):
        face, _, feedback = _loop(sc)
        y0 = _y0(sc, pose0, face)
        segs.append(segment_integrator(sc, face, feedback, compiled)(0.0, 2.0, y0, grid))
    fast, slow = segs
    assert fast.status == slow.status == 0 and fast.times.size > 400
    assert fast.times.shape == slow.times.shape and fast.nfev <= slow.nfev
    np.testing.assert_allclose(fast.times, slow.times, rtol=1e-6, atol=0)
    on_grid = [np.isin(seg.times, grid) for seg in segs]
    assert on_grid[0].sum() == on_grid[1].sum() == grid.size
    a, b = fast.ys[on_grid[0]], slow.ys[on_grid[1]]
    assert np.max(np.abs(a - b) / np.maximum(np.abs(b), 1.0)) < 1e-9
    end = np.abs(fast.y_end - slow.y_end) / np.maximum(np.abs(slow.y_end), 1.0)
    assert fast.t_end == slow.t_end == 2.0 and end.max() < 1e-9


@pytest.mark.parametrize(
    "changes",
    [
        {"torque_limit": 50.0},
        {"adaptation": {"enabled": False}},
        {"controller": {"kind": "do2008", "params": {"backend": "numpy"}}},
        {
            "reference": {
                "kind": "waypoints",
                "waypoints": [[0, 0], [20, 5], [40, 0], [60, 5]],
                "speed": 2.0,
            }
        },
        {"plant": {"kind": "ideal", "ideal": {"mode": "continuous", "method": "RK45"}}},
    ],
    ids=["torque_limit", "adaptation_off", "numpy_backend", "waypoints", "rk45"],
)
def test_offered_only_in_the_papers_setting(changes) -> None:
    """A deviation, the numpy backend, a curve without a compiled sampler or another
    method than DOP853: no compiled loop, the runner keeps the Python path."""
    sc = fig4_ideal_variant(0.1, **changes)
    face, _, feedback = _loop(sc)
    if "plant" not in changes:
        dyn = team_dynamics(team_params(sc), sc.n)
        assert face.compiled_closed_loop(sc.reference, dyn) is None
    assert segment_integrator(sc, face, feedback).__name__ == "python"
