"""Common reference curves, eq. (8)-(9) of [Do2008] and derivation.md §0."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from conftest import fd5
from hypothesis import given, settings
from hypothesis import strategies as st

from formation_ctrl.errors import ConfigError
from formation_ctrl.reference import (
    Circle,
    Reference,
    ReferenceSample,
    Sinusoid,
    StraightLine,
    WaypointSpline,
    make_reference,
)

OPEN_WAYPOINTS = [[0, 0], [10, 0], [20, 5], [25, 15], [20, 25], [5, 22], [-3, 10]]
# three turns of a spiral: phi_od must climb through ~6 pi without a wrap
_ang = np.linspace(0.0, 6 * np.pi, 37)
SPIRAL = np.c_[(10 + 2 * _ang) * np.cos(_ang), (10 + 2 * _ang) * np.sin(_ang)]

CURVES = {
    "paper_sinusoid": Sinusoid(),
    "sinusoid": Sinusoid(amplitude=-3.0, wavenumber=0.7, s_dot=1.3, s0=-4.0),
    "line": StraightLine(start=(1.0, -2.0), heading=2.5, speed=1.7),
    "circle_ccw": Circle((1.0, 2.0), 7.0, 3.0, phase0=0.3),
    "circle_cw": Circle((-4.0, 0.5), 2.5, 1.2, phase0=-2.0, ccw=False),
    "waypoints": WaypointSpline(OPEN_WAYPOINTS, speed=2.0),
    "spiral": WaypointSpline(SPIRAL, duration=120.0),
    "loop": WaypointSpline(
        [[0, 0], [10, 0], [14, 6], [10, 12], [0, 12], [-4, 6]], speed=2.5, closed=True
    ),
}


def _domain(ref) -> tuple[float, float]:
    if isinstance(ref, WaypointSpline) and not ref.closed:
        return 0.01, ref.duration - 0.01
    return -50.0, 300.0


def _close(an, num, lower):
    tol = 1e-6 * np.abs(an) + 1e-9 * (1.0 + np.abs(lower))
    assert np.all(np.abs(np.asarray(num) - an) <= tol), (an, num)


@pytest.mark.parametrize("name", list(CURVES))
@settings(max_examples=25, deadline=None)
@given(frac=st.floats(0.0, 1.0))
def test_every_derivative_matches_finite_differences(name, frac):
    ref = CURVES[name]
    t0, t1 = _domain(ref)
    t = t0 + frac * (t1 - t0)
    t = min(max(t, t0 + 1e-3), t1 - 1e-3)
    e = 1e-4
    s = ref.sample(t)

    def field(k):
        return lambda x: getattr(ref.sample(x), k)

    _close(s.q_od_dot, fd5(field("q_od"), t, e), s.q_od)
    _close(s.q_od_ddot, fd5(field("q_od_dot"), t, e), s.q_od_dot)
    _close(s.q_od_dddot, fd5(field("q_od_ddot"), t, e), s.q_od_ddot)
    _close(s.phi_od_dot, fd5(field("phi_od"), t, e), s.phi_od)
    _close(s.phi_od_ddot, fd5(field("phi_od_dot"), t, e), s.phi_od_dot)
    _close(s.u_od_dot, fd5(field("u_od"), t, e), s.u_od)
    _close(s.u_od_ddot, fd5(field("u_od_dot"), t, e), s.u_od_dot)


@pytest.mark.parametrize("name", list(CURVES))
@settings(max_examples=25, deadline=None)
@given(frac=st.floats(0.0, 1.0))
def test_kinematic_identities(name, frac):
    """q_od_dot = u_od e_par, q_od_ddot = u_od_dot e_par + u_od phi_od_dot e_perp (eq. 9),
    and u_od > 0 (condition 9)."""
    ref = CURVES[name]
    t0, t1 = _domain(ref)
    s = ref.sample(t0 + frac * (t1 - t0))
    assert s.u_od > 0
    np.testing.assert_allclose(s.q_od_dot, s.u_od * s.e_par, rtol=1e-13, atol=1e-13)
    np.testing.assert_allclose(
        s.q_od_ddot, s.u_od_dot * s.e_par + s.u_od * s.phi_od_dot * s.e_perp, rtol=1e-12, atol=1e-12
    )
    assert s.q_od.shape == s.q_od_dot.shape == s.q_od_ddot.shape == s.q_od_dddot.shape == (2,)
    for f in ("phi_od", "phi_od_dot", "phi_od_ddot", "u_od", "u_od_dot", "u_od_ddot"):
        assert isinstance(getattr(s, f), float)


def test_third_derivative_equals_curve_third_derivative():
    """q_od_dddot from (u, phi) equals the curve's own third derivative."""
    sp = CURVES["waypoints"]
    for t in np.linspace(0.0, sp.duration, 17):
        s = sp.sample(t)
        np.testing.assert_allclose(s.q_od_dddot, sp.spline(t, 3), rtol=1e-10, atol=1e-12)
    sn = Sinusoid()
    for t in (0.0, 1.0, 7.3):
        th = 0.1 * 2.0 * t
        np.testing.assert_allclose(
            sn.sample(t).q_od_dddot, [0.0, -10 * 0.1**3 * 8 * np.cos(th)], atol=1e-15
        )
    c = Circle((0.0, 0.0), 2.0, 3.0)
    s = c.sample(0.4)
    np.testing.assert_allclose(s.q_od_dddot, -(1.5**2) * s.q_od_dot, rtol=1e-14)


def test_paper_sinusoid_values():
    """Section V: q_od = [s, 10 sin(0.1 s)], s_dot = 2."""
    ref = make_reference("sinusoid")
    s = ref.sample(0.0)
    np.testing.assert_allclose(s.q_od, [0.0, 0.0], atol=0)
    np.testing.assert_allclose(s.q_od_dot, [2.0, 2.0], rtol=1e-15)
    np.testing.assert_allclose([s.phi_od, s.u_od], [np.pi / 4, 2 * np.sqrt(2)], rtol=1e-15)
    assert s.u_od_dot == 0.0 and s.phi_od_dot == 0.0
    # theta = pi/2 at s = 5 pi, t = 2.5 pi: q_od_ddot = [0, -10 * 0.01 * 4]
    s = ref.sample(2.5 * np.pi)
    np.testing.assert_allclose(s.q_od, [5 * np.pi, 10.0], rtol=1e-15)
    np.testing.assert_allclose(s.q_od_ddot, [0.0, -0.4], atol=1e-15)
    np.testing.assert_allclose([s.phi_od, s.u_od, s.phi_od_dot], [0.0, 2.0, -0.2], atol=1e-15)
    assert ref.u_od_bounds(0.0, 60.0) == (2.0, 2.0 * np.sqrt(2.0))
    # the paper's k0 = 0.1 against (26) with this u_od_max: 1/(2 (pi/2) 2 sqrt 2) = 0.1125
    assert 0.1 < 1 / (np.pi * ref.u_od_bounds(0.0, 60.0)[1])


def test_phi_od_continuous_over_many_turns():
    """phi_od is never wrapped: 100 turns of the circle, 10 laps of the loop, the spiral."""
    for c in (CURVES["circle_ccw"], CURVES["circle_cw"]):
        w = (1 if c.ccw else -1) * c.speed / c.radius
        period = 2 * np.pi / abs(w)
        ts = np.linspace(0.0, 100 * period, 5001)
        phi = np.array([c.sample(t).phi_od for t in ts])
        np.testing.assert_allclose(np.diff(phi), w * np.diff(ts), rtol=1e-9)
        np.testing.assert_allclose(phi[-1] - phi[0], w * 100 * period, rtol=1e-12)
    loop = CURVES["loop"]
    assert loop.lap_turn == pytest.approx(2 * np.pi)
    ts = np.linspace(-2 * loop.duration, 8 * loop.duration, 4001)
    phi = np.array([loop.sample(t).phi_od for t in ts])
    rate = np.array([loop.sample(t).phi_od_dot for t in ts])
    assert np.max(np.abs(np.diff(phi))) < 1.01 * np.max(np.abs(rate)) * (ts[1] - ts[0])
    np.testing.assert_allclose(phi[-1] - phi[0], 10 * 2 * np.pi, rtol=1e-12)
    for t in (0.3, 5.0, 11.1):
        np.testing.assert_allclose(
            loop.sample(t + 3 * loop.duration).phi_od, loop.sample(t).phi_od + 6 * np.pi, rtol=1e-13
        )
    spiral = CURVES["spiral"]
    ts = np.linspace(0.0, spiral.duration, 3001)
    phi = np.array([spiral.sample(t).phi_od for t in ts])
    rate = np.array([spiral.sample(t).phi_od_dot for t in ts])
    assert np.max(np.abs(np.diff(phi))) < 1.01 * np.max(np.abs(rate)) * (ts[1] - ts[0])
    assert 5.5 * np.pi < phi[-1] - phi[0] < 6.5 * np.pi
    sn = CURVES["paper_sinusoid"]
    assert all(abs(sn.sample(t).phi_od) < np.pi / 2 for t in np.linspace(0, 1000, 501))


@pytest.mark.parametrize("name", list(CURVES))
@settings(max_examples=20, deadline=None)
@given(f0=st.floats(0.0, 1.0), f1=st.floats(0.0, 1.0))
def test_u_od_bounds(name, f0, f1):
    """(min, max) of u_od over [t0, t1]: attained values that bracket a dense sampling."""
    ref = CURVES[name]
    lo_t, hi_t = _domain(ref)
    t0, t1 = sorted((lo_t + f0 * (hi_t - lo_t), lo_t + f1 * (hi_t - lo_t)))
    lo, hi = ref.u_od_bounds(t0, t1)
    ts = np.linspace(t0, t1, 400)
    u = np.array([ref.sample(t).u_od for t in ts])
    udot = np.array([ref.sample(t).u_od_dot for t in ts])
    slack = 1e-12 * hi
    assert lo - slack <= u.min() and u.max() <= hi + slack
    # exact, not loose: the dense sampling comes as close as its spacing allows
    gap = np.max(np.abs(udot)) * (ts[1] - ts[0]) + slack
    assert u.min() - lo <= gap and hi - u.max() <= gap
    assert lo > 0


def test_u_od_bounds_closed_loop_wraps():
    loop = CURVES["loop"]
    T = loop.duration
    whole = loop.u_od_bounds(0.0, T)
    assert loop.u_od_bounds(-3 * T, 5 * T) == whole
    lo, hi = loop.u_od_bounds(0.8 * T, 1.3 * T)
    a, b = loop.u_od_bounds(0.8 * T, T)
    c, d = loop.u_od_bounds(0.0, 0.3 * T)
    assert (lo, hi) == pytest.approx((min(a, c), max(b, d)), rel=1e-12)


def test_reference_protocol_and_sample_constructor():
    for ref in CURVES.values():
        assert isinstance(ref, Reference)
    names = [f.name for f in dataclasses.fields(ReferenceSample)]
    assert names == [
        "q_od",
        "q_od_dot",
        "q_od_ddot",
        "phi_od",
        "phi_od_dot",
        "phi_od_ddot",
        "u_od",
        "u_od_dot",
        "u_od_ddot",
    ]
    z = np.zeros(2)
    s = ReferenceSample(z, np.array([2.0, 0.0]), z, 0.0, 0.5, 0.0, 2.0, 1.0, 0.0)
    # (u_ddot - u phi_dot^2) e_par + (2 u_dot phi_dot + u phi_ddot) e_perp
    np.testing.assert_allclose(s.q_od_dddot, [-0.5, 1.0], rtol=1e-15)


def test_make_reference_kinds_and_errors():
    assert isinstance(make_reference("line", speed=1.0), StraightLine)
    assert isinstance(make_reference("circle", center=(0, 0), radius=2.0, speed=1.0), Circle)
    assert isinstance(
        make_reference("waypoints", waypoints=[[0, 0], [1, 1], [3, 1]], speed=1.0), WaypointSpline
    )
    with pytest.raises(ConfigError, match="sinusoid, line, circle, waypoints"):
        make_reference("spiral")
    with pytest.raises(ConfigError, match=r"unknown parameter.*sped.*valid: center, radius, speed"):
        make_reference("circle", center=(0, 0), radius=2.0, sped=1.0)
    with pytest.raises(ConfigError, match="speed"):
        make_reference("line")
    bad = [
        ("sinusoid", {"s_dot": 0.0}),
        ("sinusoid", {"s_dot": -2.0}),
        ("sinusoid", {"amplitude": np.nan}),
        ("line", {"speed": -1.0}),
        ("line", {"speed": 1.0, "start": (0, 0, 0)}),
        ("circle", {"center": (0, 0), "radius": 0.0, "speed": 1.0}),
        ("circle", {"center": (0, 0), "radius": 1.0, "speed": 1.0, "ccw": "yes"}),
        ("waypoints", {"waypoints": [[0, 0], [1, 0], [2, 1]]}),
        ("waypoints", {"waypoints": [[0, 0], [1, 0], [2, 1]], "speed": 1.0, "duration": 2.0}),
        ("waypoints", {"waypoints": [[0, 0], [1, 0]], "speed": 1.0}),
        ("waypoints", {"waypoints": [[0, 0], [1, 0], [1, 0], [2, 0]], "speed": 1.0}),
        ("waypoints", {"waypoints": [[0, 0]], "speed": 1.0}),
        ("waypoints", {"waypoints": [[0, 0], [1, 0]], "speed": 1.0, "closed": True}),
        ("waypoints", {"waypoints": [0, 1, 2], "speed": 1.0}),
    ]
    for kind, params in bad:
        with pytest.raises(ConfigError):
            make_reference(kind, **params)


def test_waypoint_spline_stall_and_domain():
    # a straight out-and-back: the spline must stop to turn round (u_od = 0): rejected
    with pytest.raises(ConfigError, match="stalls"):
        WaypointSpline([[0, 0], [1, 0], [0, 0]], speed=1.0)
    sp = WaypointSpline([[0, 0], [1.5, 2], [3, 4]], duration=2.0)
    assert sp.mean_speed == 2.5
    s = sp.sample(1.0)  # evenly spaced collinear points, natural ends: constant speed
    np.testing.assert_allclose(s.q_od, [1.5, 2.0], rtol=1e-14)
    np.testing.assert_allclose([s.u_od, s.u_od_dot, s.phi_od_dot], [2.5, 0.0, 0.0], atol=1e-13)
    for t in (-0.1, 2.1):
        with pytest.raises(ConfigError, match="outside"):
            sp.sample(t)
    np.testing.assert_allclose(CURVES["waypoints"].sample(0.0).q_od, [0.0, 0.0], atol=1e-12)
    wp = CURVES["waypoints"]
    for k, t in enumerate(wp.knot_times):
        np.testing.assert_allclose(wp.sample(t).q_od, OPEN_WAYPOINTS[k], atol=1e-10)
