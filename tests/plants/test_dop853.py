"""The compiled DOP853 port (formation_ctrl/plants/dop853.py) against scipy's
``solve_ivp(method="DOP853")``: the same accepted steps, the same dense output, the same
evaluation count, the same failure on a right-hand side that turns non-finite — on a test
oscillator and on the ideal plant (eq. 5) in closed loop under a compiled feedback."""

from __future__ import annotations

import numba
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from formation_ctrl.errors import ConfigError
from formation_ctrl.formations import paper_rings
from formation_ctrl.params import PAPER_ROBOT
from formation_ctrl.plants.compiled import team_vector_field
from formation_ctrl.plants.dop853 import (
    STATUS_FAILED,
    STATUS_FINISHED,
    dop853,
    give,
    outcome,
    request_point,
    request_time,
    start,
    wants,
)
from formation_ctrl.plants.ideal import TeamDynamics, integrate_closed_loop


@numba.njit(cache=True)
def van_der_pol(t, y, args):
    """Van der Pol's oscillator, stiff-ish for mu = 5; NaN from ``t_bad`` on."""
    mu, t_bad = args
    if t >= t_bad:
        return np.full(2, np.nan)
    return np.array([y[1], mu * (1.0 - y[0] ** 2) * y[1] - y[0]])


@numba.njit(cache=True)
def solve_van_der_pol(t0, t1, y0, rtol, atol, max_step, t_dense, args):
    """The driver of :func:`van_der_pol`, as the module's docstring writes it."""
    run = start(t0, t1, y0, rtol, atol, max_step, t_dense)
    while wants(run):
        run = give(run, van_der_pol(request_time(run), request_point(run), args))
    return outcome(run)


@numba.njit(cache=True)
def steered_team(t, y, args):
    """Eq. (5) under a feedback that steers each robot to a speed and a turn rate of its
    own: ``tau = K (varpi_d(t) - varpi)`` in wheel terms (an illustration, not the law)."""
    r, b, c, m11bar, m22bar, D_bar, gain = args
    state = y.reshape(-1, 5)
    n = state.shape[0]
    tau = np.empty((n, 2))
    for i in range(n):
        v_d, w_d = 1.0 + 0.1 * i, 0.5 * np.sin(0.7 * t + i)
        ev, ew = v_d - state[i, 3], w_d - state[i, 4]
        tau[i, 0], tau[i, 1] = gain * (ev + b[i] * ew), gain * (ev - b[i] * ew)
    return team_vector_field(state, tau, r, b, c, m11bar, m22bar, D_bar).ravel()


@numba.njit(cache=True)
def solve_steered_team(t0, t1, y0, rtol, atol, max_step, t_dense, args):
    run = start(t0, t1, y0, rtol, atol, max_step, t_dense)
    while wants(run):
        run = give(run, steered_team(request_time(run), request_point(run), args))
    return outcome(run)


@pytest.mark.slow
def test_ideal_plant_in_closed_loop_equals_integrate_closed_loop() -> None:
    """The port on eq. (5) in closed loop against the plant's scipy path
    (plants.ideal.integrate_closed_loop, numpy's vector field): the same steps, to rounding
    (libm's and numpy's cos and sin may differ in the last bit, which the step-size
    control may then carry a little further)."""
    n = 4
    dyn = TeamDynamics.from_params(PAPER_ROBOT, n)
    args = (dyn.r, dyn.b, dyn.c, dyn.m11bar, dyn.m22bar, dyn.D_bar, 50.0)
    state0 = np.column_stack([paper_rings(10)[:n], np.linspace(0.0, 3.0, n), np.zeros((n, 2))])

    def feedback(t, state, aux):
        tau = np.empty((n, 2))
        for i in range(n):
            v_d, w_d = 1.0 + 0.1 * i, 0.5 * np.sin(0.7 * t + i)
            ev, ew = v_d - state[i, 3], w_d - state[i, 4]
            tau[i] = 50.0 * (ev + dyn.b[i] * ew), 50.0 * (ev - dyn.b[i] * ew)
        return tau, None

    ref = integrate_closed_loop(dyn, state0, feedback, (0.0, 3.0))
    ours = dop853(solve_steered_team, (0.0, 3.0), state0.ravel(), args)
    assert ours.status == STATUS_FINISHED and ref.status == 0
    assert ours.t.shape == ref.t.shape and ours.nfev == ref.nfev
    np.testing.assert_allclose(ours.t, ref.t, rtol=1e-11, atol=0)
    np.testing.assert_allclose(ours.y, ref.state.reshape(ref.t.size, -1), rtol=0, atol=1e-10)


def _scipy(args, t_span, **kw):
    return solve_ivp(
        lambda t, y: van_der_pol(t, y, args),
        t_span,
        [2.0, 0.0],
        method="DOP853",
        rtol=1e-10,
        atol=1e-10,
        **kw,
    )


@pytest.mark.parametrize("max_step", [np.inf, 0.05])
def test_steps_equal_scipy(max_step: float) -> None:
    args = (5.0, np.inf)
    ours = dop853(solve_van_der_pol, (0.0, 20.0), np.array([2.0, 0.0]), args, max_step=max_step)
    ref = _scipy(args, (0.0, 20.0), max_step=max_step)
    assert ours.status == STATUS_FINISHED and ref.status == 0
    assert ours.t.shape == ref.t.shape and ours.nfev == ref.nfev
    np.testing.assert_allclose(ours.t, ref.t, rtol=1e-13, atol=0)
    np.testing.assert_allclose(ours.y, ref.y.T, rtol=1e-12, atol=1e-13)
    assert ours.t_nonfinite is None


def test_dense_output_equals_scipy() -> None:
    args = (5.0, np.inf)
    ref = _scipy(args, (0.0, 10.0), dense_output=True)
    # the grid holds two step ends exactly: those are the steps' own values, not dense ones
    grid = np.sort(np.concatenate([np.linspace(0.0, 10.0, 101), ref.t[[5, 40]]]))
    ours = dop853(solve_van_der_pol, (0.0, 10.0), np.array([2.0, 0.0]), args, t_dense=grid)
    inside = ~np.isin(grid, ours.t)
    np.testing.assert_array_equal(ours.dense_index, np.flatnonzero(inside))
    np.testing.assert_allclose(ours.y_dense, ref.sol(grid[inside]).T, rtol=1e-12, atol=1e-13)
    # three extra evaluations for each step that holds a requested time, none for the rest
    holding = np.unique(np.searchsorted(ours.t, grid[inside]))
    assert ours.nfev == _scipy(args, (0.0, 10.0)).nfev + 3 * holding.size


def test_non_finite_rhs_fails_where_scipy_fails() -> None:
    args = (5.0, 1.5)
    ours = dop853(solve_van_der_pol, (0.0, 5.0), np.array([2.0, 0.0]), args)
    with np.errstate(all="ignore"):
        ref = _scipy(args, (0.0, 5.0))
    assert ours.status == STATUS_FAILED and ref.status == -1
    np.testing.assert_allclose(ours.t, ref.t, rtol=1e-13, atol=0)
    assert ours.t[-1] < 1.5 <= ours.t_nonfinite < ours.t[-1] + 1.0
    assert "step size" in ours.message


def test_bad_span_and_options_are_config_errors() -> None:
    y0 = np.array([2.0, 0.0])
    with pytest.raises(ConfigError, match="t_span"):
        dop853(solve_van_der_pol, (1.0, 0.0), y0, (5.0, np.inf))
    with pytest.raises(ConfigError, match="max_step"):
        dop853(solve_van_der_pol, (0.0, 1.0), y0, (5.0, np.inf), max_step=0.0)
