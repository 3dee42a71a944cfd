"""The MuJoCo robot against eq. (5) of [Do2008], open loop (benchmarks/agreement.py)."""

from __future__ import annotations

import math

import pytest

from benchmarks.agreement import PROFILES, Agreement, compare

WITHIN = [p for p in PROFILES if p.within_traction]
BEYOND = [p for p in PROFILES if not p.within_traction]


def _backward_euler_step_error(h: float, tau: float) -> float:
    """Largest gap between backward Euler and the exact unit-step response of x' = (1 - x)/tau."""
    return max((1.0 + h / tau) ** -k - math.exp(-k * h / tau) for k in range(1, 5000))


@pytest.fixture(scope="module")
def default() -> dict[str, Agreement]:
    return {p.name: compare(p) for p in PROFILES}


@pytest.fixture(scope="module")
def fine() -> dict[str, Agreement]:
    return {p.name: compare(p, timestep=0.0005) for p in WITHIN}


@pytest.mark.parametrize("profile", WITHIN, ids=lambda p: p.name)
def test_within_traction_pose_stays_within_2cm_and_10mrad(profile, default, fine) -> None:
    for res in (default[profile.name], fine[profile.name]):
        assert res.traction_ratio < 1.0
        assert res.max_err_pos < 0.02, res
        assert res.max_err_phi < 0.01, res
        assert res.max_err_pos < 2e-3 and res.max_err_phi < 2e-3  # measured: below 0.5 mm, 0.4 mrad


@pytest.mark.parametrize("profile", WITHIN, ids=lambda p: p.name)
def test_velocities_within_1_percent_of_peak_at_half_millisecond(profile, fine) -> None:
    res = fine[profile.name]
    assert res.rel_err_v < 0.01, res
    assert res.rel_err_w < 0.01, res


def test_velocity_error_at_the_default_step_is_the_integrators_backward_euler(default) -> None:
    """At 2 ms the wheel damping is integrated implicitly (first order): after a torque step
    from rest v lags eq. (5) by at most e_BE(h, Mbar11/d) of its step, w by e_BE(h, Mbar22/d)."""
    res = default[PROFILES[0].name]  # constant torque from rest: the step is the peak
    e_v = _backward_euler_step_error(0.002, 0.365 / 10.0)
    e_w = _backward_euler_step_error(0.002, 0.85235 / 10.0)
    assert e_v == pytest.approx(0.00985, abs=5e-5) and e_w == pytest.approx(0.00427, abs=5e-5)
    assert res.rel_err_v == pytest.approx(e_v, rel=0.05)
    assert res.rel_err_w == pytest.approx(e_w, rel=0.1)


def test_default_step_velocity_errors_stay_within_the_first_order_bound(default) -> None:
    for p in WITHIN:
        res = default[p.name]
        # a reversal steps v by twice its peak: bound 2 e_BE = 2.0 %
        assert res.rel_err_v < 0.021 and res.rel_err_w < 0.021, res


@pytest.mark.parametrize("profile", WITHIN, ids=lambda p: p.name)
def test_lateral_slip_is_below_a_millimetre_per_second(profile, default) -> None:
    res = default[profile.name]
    assert res.max_lateral_slip < 1e-3, res
    assert res.max_longitudinal_slip < 1e-3, res


@pytest.mark.parametrize("profile", BEYOND, ids=lambda p: p.name)
def test_beyond_traction_the_wheels_slip(profile, default) -> None:
    res = default[profile.name]
    assert res.traction_ratio > 2.0
    within = max(default[p.name].max_longitudinal_slip for p in WITHIN)
    assert res.max_longitudinal_slip > 0.2 and res.max_longitudinal_slip > 100 * within, res
    assert res.rel_err_v > 0.2 and res.max_err_pos > 0.02, res
