"""Common reference trajectories q_od(t) of [Do2008], eq. (8)-(9), with exact derivatives.

The law needs ``q_od`` and its time derivatives up to the third, and ``phi_od``, ``u_od``
with their first two time derivatives (derivation.md §0):
``q_od_dot = u_od e_par``, ``q_od_ddot = u_od_dot e_par + u_od phi_od_dot e_perp``,
``e_par = [cos phi_od, sin phi_od]``, ``e_perp = [-sin phi_od, cos phi_od]``.
Every curve here gives them exactly: closed form, or the exact derivatives of a
polynomial spline; no finite differences. ``phi_od`` is continuous in time (never wrapped)
and ``u_od > 0`` is enforced (condition 9).

Curves: :class:`Sinusoid` (Section V), :class:`StraightLine`, :class:`Circle`,
:class:`WaypointSpline`; :func:`make_reference` builds one by name.
"""

from __future__ import annotations

import inspect
from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING, Protocol, runtime_checkable

import numpy as np

from formation_ctrl.errors import ConfigError

if TYPE_CHECKING:
    from scipy.interpolate import BSpline


@dataclass(frozen=True)
class ReferenceSample:
    """The common reference at one time t (eq. 8-9 of [Do2008]).

    ``q_od, q_od_dot, q_od_ddot`` are (2,) arrays [m, m/s, m/s^2]; ``phi_od`` [rad],
    ``phi_od_dot`` [rad/s], ``phi_od_ddot`` [rad/s^2], ``u_od`` [m/s], ``u_od_dot``
    [m/s^2], ``u_od_ddot`` [m/s^3] are floats. The derived vectors (``e_par``, ``e_perp``,
    ``q_od_dddot``) are computed once per sample, on first use (the law asks for them at
    each of its stages).
    """

    q_od: np.ndarray
    q_od_dot: np.ndarray
    q_od_ddot: np.ndarray
    phi_od: float
    phi_od_dot: float
    phi_od_ddot: float
    u_od: float
    u_od_dot: float
    u_od_ddot: float

    @cached_property
    def e_par(self) -> np.ndarray:
        """``[cos phi_od, sin phi_od]``: the unit tangent of the reference."""
        return np.array([np.cos(self.phi_od), np.sin(self.phi_od)])

    @cached_property
    def e_perp(self) -> np.ndarray:
        """``[-sin phi_od, cos phi_od]``: the unit normal, tangent turned by +pi/2."""
        return np.array([-np.sin(self.phi_od), np.cos(self.phi_od)])

    @cached_property
    def q_od_dddot(self) -> np.ndarray:
        """Third time derivative of eq. (8)'s q_od [m/s^3] (derivation.md §0).

        ``(u_od_ddot - u_od phi_od_dot^2) e_par
        + (2 u_od_dot phi_od_dot + u_od phi_od_ddot) e_perp``.
        """
        e_par = self.e_par
        return q_od_dddot_of(
            e_par[0],
            e_par[1],
            self.phi_od_dot,
            self.phi_od_ddot,
            self.u_od,
            self.u_od_dot,
            self.u_od_ddot,
        )


def q_od_dddot_of(
    cos_phi: float,
    sin_phi: float,
    phi_od_dot: float,
    phi_od_ddot: float,
    u_od: float,
    u_od_dot: float,
    u_od_ddot: float,
) -> np.ndarray:
    """Third time derivative of eq. (8)'s q_od [m/s^3] (derivation.md §0) from the heading's
    cosine and sine and the reference's scalar rates:
    ``(u_od_ddot - u_od phi_od_dot^2) e_par + (2 u_od_dot phi_od_dot + u_od phi_od_ddot)
    e_perp``, ``e_par = [cos, sin]``, ``e_perp = [-sin, cos]``."""
    along = u_od_ddot - u_od * phi_od_dot**2
    across = 2.0 * u_od_dot * phi_od_dot + u_od * phi_od_ddot
    return np.array([along * cos_phi + across * -sin_phi, along * sin_phi + across * cos_phi])


@runtime_checkable
class Reference(Protocol):
    """A common reference q_od(t) of eq. (8)-(9)."""

    def sample(self, t: float) -> ReferenceSample:
        """The reference and its time derivatives at time t [s]."""
        ...

    def u_od_bounds(self, t0: float, t1: float) -> tuple[float, float]:
        """``(min, max)`` of u_od over ``[t0, t1]`` [m/s]: checks (9) ``u_od > 0`` and (26)."""
        ...


def _cross(a: np.ndarray, b: np.ndarray) -> float:
    return float(a[0] * b[1] - a[1] * b[0])


def _from_derivatives(
    q: np.ndarray, q1: np.ndarray, q2: np.ndarray, q3: np.ndarray, phi: float
) -> ReferenceSample:
    """Eq. (9) of [Do2008]: u_od, phi_od and their rates from the exact ``q_od^(k)(t)``.

    ``u = |q1|``, ``u_dot = q1.q2/u``, ``u_ddot = (|q2|^2 + q1.q3 - u_dot^2)/u``,
    ``phi_dot = (q1 x q2)/u^2``, ``phi_ddot = (q1 x q3)/u^2 - 2 phi_dot u_dot/u``; ``phi`` is
    the continuous ``atan2(q1_y, q1_x)`` the caller tracks.
    """
    u = float(np.hypot(q1[0], q1[1]))
    u_dot = float(q1 @ q2) / u
    u_ddot = (float(q2 @ q2) + float(q1 @ q3) - u_dot**2) / u
    phi_dot = _cross(q1, q2) / u**2
    phi_ddot = _cross(q1, q3) / u**2 - 2.0 * phi_dot * u_dot / u
    return ReferenceSample(q, q1, q2, float(phi), phi_dot, phi_ddot, u, u_dot, u_ddot)


def _check_interval(t0: float, t1: float) -> None:
    if not (np.isfinite(t0) and np.isfinite(t1) and t0 <= t1):
        raise ValueError(f"u_od_bounds needs finite t0 <= t1, got [{t0!r}, {t1!r}]")


def _positive(name: str, value: float) -> float:
    value = float(value)
    if not (np.isfinite(value) and value > 0.0):
        raise ConfigError(
            f"{name}: must be a finite number > 0 (condition 9: u_od > 0), got {value!r}"
        )
    return value


def _finite(name: str, value: float) -> float:
    value = float(value)
    if not np.isfinite(value):
        raise ConfigError(f"{name}: must be finite, got {value!r}")
    return value


def _point(name: str, value) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.shape != (2,) or not np.all(np.isfinite(arr)):
        raise ConfigError(f"{name}: expected 2 finite numbers, got {value!r}")
    return arr


class Sinusoid:
    """Section V of [Do2008]: ``q_od = [s, amplitude sin(wavenumber s)]``, ``s = s0 + s_dot t``.

    With ``k = wavenumber``, ``A = amplitude``, ``theta = k s``:
    ``q_od_dot = s_dot [1, A k cos theta]``,
    ``phi_od = arctan(A k cos theta)`` (continuous: ``x_od_dot = s_dot > 0``),
    ``u_od = s_dot sqrt(1 + (A k cos theta)^2)`` [m/s]. ``s_dot > 0`` (condition 9).
    """

    def __init__(
        self, amplitude: float = 10.0, wavenumber: float = 0.1, s_dot: float = 2.0, s0: float = 0.0
    ):
        self.amplitude = _finite("sinusoid.amplitude", amplitude)
        self.wavenumber = _finite("sinusoid.wavenumber", wavenumber)
        self.s_dot = _positive("sinusoid.s_dot", s_dot)
        self.s0 = _finite("sinusoid.s0", s0)

    def __repr__(self) -> str:
        return (
            f"Sinusoid(amplitude={self.amplitude}, wavenumber={self.wavenumber}, "
            f"s_dot={self.s_dot}, s0={self.s0})"
        )

    def sample(self, t: float) -> ReferenceSample:
        """Eq. (8)-(9) for the sinusoid at time t [s]."""
        A, k, sd = self.amplitude, self.wavenumber, self.s_dot
        s = self.s0 + sd * t
        c, sn = np.cos(k * s), np.sin(k * s)
        q = np.array([s, A * sn])
        q1 = np.array([sd, A * k * sd * c])
        q2 = np.array([0.0, -A * k**2 * sd**2 * sn])
        q3 = np.array([0.0, -A * k**3 * sd**3 * c])
        return _from_derivatives(q, q1, q2, q3, float(np.arctan(A * k * c)))

    def u_od_bounds(self, t0: float, t1: float) -> tuple[float, float]:
        """Exact ``(min, max)`` of ``u_od = s_dot sqrt(1 + (A k cos theta)^2)`` over [t0, t1].

        u_od grows with ``cos^2 theta``, whose extremes over an interval of theta are at its
        ends or at the multiples of pi/2 inside it.
        """
        _check_interval(t0, t1)
        k = self.wavenumber
        th0 = k * (self.s0 + self.s_dot * t0)
        th1 = k * (self.s0 + self.s_dot * t1)
        lo, hi = min(th0, th1), max(th0, th1)
        cos2 = [np.cos(lo) ** 2, np.cos(hi) ** 2]
        if np.ceil(lo / np.pi) * np.pi <= hi:  # some n pi inside: cos^2 = 1
            cos2.append(1.0)
        if np.ceil((lo - np.pi / 2) / np.pi) * np.pi + np.pi / 2 <= hi:  # pi/2 + n pi
            cos2.append(0.0)
        Ak2 = (self.amplitude * k) ** 2
        return (
            float(self.s_dot * np.sqrt(1.0 + Ak2 * min(cos2))),
            float(self.s_dot * np.sqrt(1.0 + Ak2 * max(cos2))),
        )


class StraightLine:
    """``q_od = start + speed t [cos heading, sin heading]``: phi_od = heading, u_od = speed."""

    def __init__(self, start=(0.0, 0.0), heading: float = 0.0, *, speed: float):
        self.start = _point("line.start", start)
        self.heading = _finite("line.heading", heading)
        self.speed = _positive("line.speed", speed)
        self._e = np.array([np.cos(self.heading), np.sin(self.heading)])

    def __repr__(self) -> str:
        return (
            f"StraightLine(start={self.start.tolist()}, heading={self.heading}, speed={self.speed})"
        )

    def sample(self, t: float) -> ReferenceSample:
        """Eq. (8)-(9) for the straight line at time t [s]."""
        zero = np.zeros(2)
        q = self.start + self.speed * t * self._e
        return _from_derivatives(q, self.speed * self._e, zero, zero.copy(), self.heading)

    def u_od_bounds(self, t0: float, t1: float) -> tuple[float, float]:
        """Exact: ``(speed, speed)``."""
        _check_interval(t0, t1)
        return self.speed, self.speed


class Circle:
    """``q_od = center + radius [cos theta, sin theta]``, ``theta = phase0 +- (speed/radius) t``.

    Counter-clockwise (``+``) if ``ccw``; ``phi_od = theta +- pi/2`` grows (or falls) without
    bound, one 2 pi per turn; ``u_od = speed``, ``phi_od_dot = +- speed/radius``.
    """

    def __init__(self, center, radius: float, speed: float, phase0: float = 0.0, ccw: bool = True):
        self.center = _point("circle.center", center)
        self.radius = float(radius)
        if not (np.isfinite(self.radius) and self.radius > 0.0):
            raise ConfigError(f"circle.radius: must be a finite number > 0, got {radius!r}")
        self.speed = _positive("circle.speed", speed)
        self.phase0 = _finite("circle.phase0", phase0)
        if not isinstance(ccw, (bool, np.bool_)):
            raise ConfigError(f"circle.ccw: expected true or false, got {ccw!r}")
        self.ccw = bool(ccw)

    def __repr__(self) -> str:
        return (
            f"Circle(center={self.center.tolist()}, radius={self.radius}, speed={self.speed}, "
            f"phase0={self.phase0}, ccw={self.ccw})"
        )

    def sample(self, t: float) -> ReferenceSample:
        """Eq. (8)-(9) for the circle at time t [s]."""
        sigma = 1.0 if self.ccw else -1.0
        w = self.speed / self.radius
        theta = self.phase0 + sigma * w * t
        radial = np.array([np.cos(theta), np.sin(theta)])
        tangential = np.array([-np.sin(theta), np.cos(theta)])
        q = self.center + self.radius * radial
        q1 = sigma * self.speed * tangential
        q2 = -self.speed * w * radial
        q3 = -sigma * self.speed * w**2 * tangential
        return _from_derivatives(q, q1, q2, q3, theta + sigma * np.pi / 2.0)

    def u_od_bounds(self, t0: float, t1: float) -> tuple[float, float]:
        """Exact: ``(speed, speed)``."""
        _check_interval(t0, t1)
        return self.speed, self.speed


# A waypoint curve "stalls" if u_od dips below this fraction of its mean speed somewhere:
# condition (9) asks u_od > 0, and near 0 phi_od turns arbitrarily fast.
_STALL_FRACTION = 0.01
# Grid spacing of the phi_od continuity table: at most this change of phi_od per step.
_PHI_STEP = np.pi / 4.0


def _wrap(x: np.ndarray | float) -> np.ndarray | float:
    """Angle to [-pi, pi)."""
    return (x + np.pi) % (2.0 * np.pi) - np.pi


class WaypointSpline:
    """A C^4 quintic spline in time through ``waypoints`` (M, 2) [m], eq. (8)-(9).

    Waypoint k is reached at ``t_k`` proportional to the chord length travelled so far,
    so the *mean* speed over the curve is ``speed`` [m/s] (or the whole curve takes
    ``duration`` [s]; give exactly one). u_od varies along the curve; it is not an
    arc-length parametrisation. Open curves have the quintic natural end conditions
    ``q''' = q'''' = 0`` and are defined on ``[0, duration]``; ``closed=True`` makes a
    periodic spline (the first waypoint is appended if the last differs) defined for all
    t, with phi_od gaining its turning angle every lap.

    Derivatives are the spline's exact derivatives. ``phi_od`` is made continuous with a
    table of unwrapped headings on a grid fine enough, by a rigorous bound
    ``|phi_od_dot| <= |q_od_ddot|_max / u_od_min`` per spline piece, that phi_od changes by
    at most pi/4 between grid points. ``u_od_bounds`` is exact: the extremes of
    ``|q_od_dot|^2`` are among the real roots of its derivative on each piece.
    Raises :class:`ConfigError` if u_od falls below 1% of the mean speed (a stall).
    """

    def __init__(
        self,
        waypoints,
        speed: float | None = None,
        duration: float | None = None,
        closed: bool = False,
    ):
        P = np.asarray(waypoints, dtype=float)
        if P.ndim != 2 or P.shape[1] != 2 or not np.all(np.isfinite(P)):
            raise ConfigError(
                f"waypoints: expected an (M, 2) array of finite numbers, got shape {P.shape}"
            )
        if not isinstance(closed, (bool, np.bool_)):
            raise ConfigError(f"waypoints.closed: expected true or false, got {closed!r}")
        self.closed = bool(closed)
        if self.closed and not np.array_equal(P[0], P[-1]):
            P = np.vstack([P, P[:1]])
        # open: with 2 points the natural end conditions leave the quintic undetermined
        if P.shape[0] < (4 if self.closed else 3):
            raise ConfigError(
                f"waypoints: need at least 3 distinct points, got {len(waypoints)} "
                "(for a straight segment use the 'line' reference)"
            )
        chords = np.hypot(*np.diff(P, axis=0).T)
        if np.any(chords <= 0.0):
            k = int(np.argmin(chords))
            raise ConfigError(
                f"waypoints: points {k} and {k + 1} coincide; consecutive waypoints must differ"
            )
        length = float(chords.sum())
        if (speed is None) == (duration is None):
            raise ConfigError("waypoints: give exactly one of speed [m/s] or duration [s]")
        if speed is not None:
            self.duration = length / _positive("waypoints.speed", speed)
        else:
            self.duration = _positive("waypoints.duration", duration)
        self.waypoints = P
        self.mean_speed = length / self.duration
        self.knot_times = np.concatenate([[0.0], np.cumsum(chords)]) * (self.duration / length)
        self.knot_times[-1] = self.duration
        if self.closed:
            bc = "periodic"
        else:
            natural = [(3, [0.0, 0.0]), (4, [0.0, 0.0])]
            bc = (natural, natural)
        from scipy.interpolate import make_interp_spline  # not for argument parsing (--help)

        self.spline: BSpline = make_interp_spline(self.knot_times, P, k=5, bc_type=bc)
        """The quintic B-spline q_od(t) through the waypoints (eq. 8), C^4."""
        self._dq = [self.spline.derivative(n) for n in (1, 2, 3)]
        self._build_tables()

    def __repr__(self) -> str:
        return (
            f"WaypointSpline({self.waypoints.shape[0]} waypoints, duration={self.duration:.6g}, "
            f"closed={self.closed})"
        )

    def _pieces(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Breakpoints and local power-basis coefficients of ``q_od_dot`` (x and y)."""
        from scipy.interpolate import BSpline, PPoly

        spl = self.spline
        pp = [PPoly.from_spline(BSpline(spl.t, spl.c[:, i], spl.k)).derivative() for i in range(2)]
        x = pp[0].x
        return x, pp[0].c, pp[1].c

    def _build_tables(self) -> None:
        """Critical times of u_od (exact bounds) and the phi_od continuity table."""
        x, cx, cy = self._pieces()
        crit = [np.clip(x, 0.0, self.duration)]
        grid = []
        u_min_total = np.inf
        t_min = 0.0
        for i in range(len(x) - 1):
            # the piece [x_i, x_i+1] restricted to the domain [0, duration]; local time
            # tau = t - x_i runs over [tau0, tau1]
            lo, hi = max(x[i], 0.0), min(x[i + 1], self.duration)
            if hi <= lo:
                continue
            tau0, tau1 = lo - x[i], hi - x[i]
            px, py = cx[:, i], cy[:, i]
            u2 = np.polyadd(np.polymul(px, px), np.polymul(py, py))
            roots = np.roots(np.polyder(u2)) if np.any(np.polyder(u2)) else np.array([])
            tau = roots.real[(roots.real > tau0) & (roots.real < tau1)]
            cand = np.concatenate([[tau0, tau1], tau])
            u_cand = np.sqrt(np.maximum(np.polyval(u2, cand), 0.0))
            j = int(np.argmin(u_cand))
            if u_cand[j] < u_min_total:
                u_min_total, t_min = float(u_cand[j]), float(x[i] + cand[j])
            crit.append(x[i] + tau)
            if u_cand[j] <= 0.0:
                continue
            # rigorous |phi_dot| <= |q_ddot|/|q_dot| bound on this piece
            hp = tau1 ** np.arange(len(px) - 1)[::-1]
            acc = np.sum(np.abs(np.polyder(px)) * hp) + np.sum(np.abs(np.polyder(py)) * hp)
            n = int(np.ceil(acc / u_cand[j] * (hi - lo) / _PHI_STEP)) + 1
            grid.append(np.linspace(lo, hi, n + 1)[:-1])
        if u_min_total < _STALL_FRACTION * self.mean_speed:
            raise ConfigError(
                f"waypoints: the spline stalls, u_od = {u_min_total:.3g} m/s at t = {t_min:.4g} s "
                f"(mean speed {self.mean_speed:.3g} m/s; condition 9 needs u_od > 0): "
                "add or move waypoints, or space them more evenly"
            )
        self._crit_times = np.unique(np.concatenate(crit))
        grid_t = np.concatenate([*grid, [self.duration]])
        v = self._dq[0](grid_t)
        self._grid_t = grid_t
        self._grid_phi = np.unwrap(np.arctan2(v[:, 1], v[:, 0]))
        turn = self._grid_phi[-1] - self._grid_phi[0]
        self.lap_turn = float(2.0 * np.pi * np.round(turn / (2.0 * np.pi))) if self.closed else 0.0

    def _local_time(self, t: float) -> tuple[float, int]:
        if self.closed:
            laps = int(np.floor(t / self.duration))
            return float(t - laps * self.duration), laps
        if not (0.0 <= t <= self.duration):
            raise ConfigError(
                f"waypoints reference is defined on [0, {self.duration:.6g}] s; t = {t:.6g} s "
                "is outside (use closed: true for a loop, or a shorter horizon)"
            )
        return float(t), 0

    def sample(self, t: float) -> ReferenceSample:
        """Eq. (8)-(9) from the spline's exact derivatives at time t [s]."""
        tl, laps = self._local_time(t)
        q = self.spline(tl)
        q1, q2, q3 = (d(tl) for d in self._dq)
        k = max(int(np.searchsorted(self._grid_t, tl, side="right")) - 1, 0)
        phi_k = self._grid_phi[k]
        phi = phi_k + _wrap(np.arctan2(q1[1], q1[0]) - phi_k) + laps * self.lap_turn
        return _from_derivatives(q, q1, q2, q3, float(phi))

    def _bounds_local(self, t0: float, t1: float) -> tuple[float, float]:
        ts = self._crit_times
        cand = np.concatenate([[t0, t1], ts[(ts > t0) & (ts < t1)]])
        u = np.hypot(*self._dq[0](cand).T)
        return float(u.min()), float(u.max())

    def u_od_bounds(self, t0: float, t1: float) -> tuple[float, float]:
        """Exact ``(min, max)`` of u_od over [t0, t1] (critical points of ``|q_od_dot|^2``)."""
        _check_interval(t0, t1)
        if not self.closed:
            self._local_time(t0)
            self._local_time(t1)
            return self._bounds_local(t0, t1)
        T = self.duration
        if t1 - t0 >= T:
            return self._bounds_local(0.0, T)
        a, _ = self._local_time(t0)
        b = a + (t1 - t0)
        if b <= T:
            return self._bounds_local(a, b)
        lo1, hi1 = self._bounds_local(a, T)
        lo2, hi2 = self._bounds_local(0.0, b - T)
        return min(lo1, lo2), max(hi1, hi2)


_KINDS: dict[str, type] = {
    "sinusoid": Sinusoid,
    "line": StraightLine,
    "circle": Circle,
    "waypoints": WaypointSpline,
}


def make_reference(kind: str, **params) -> Sinusoid | StraightLine | Circle | WaypointSpline:
    """The common reference q_od of eq. (8) named ``kind`` with keyword ``params``.

    Kinds: ``sinusoid`` (amplitude, wavenumber, s_dot, s0), ``line`` (start, heading,
    speed), ``circle`` (center, radius, speed, phase0, ccw), ``waypoints`` (waypoints,
    speed | duration, closed). Unknown kinds or parameters raise :class:`ConfigError`.
    """
    cls = _KINDS.get(kind)
    if cls is None:
        raise ConfigError(f"unknown reference kind {kind!r}; valid kinds: {', '.join(_KINDS)}")
    sig = inspect.signature(cls)
    valid = list(sig.parameters)
    unknown = [name for name in params if name not in sig.parameters]
    if unknown:
        raise ConfigError(
            f"reference {kind!r}: unknown parameter(s) {', '.join(unknown)}; "
            f"valid: {', '.join(valid)}"
        )
    try:
        sig.bind(**params)
    except TypeError as exc:
        raise ConfigError(
            f"reference {kind!r}: {exc}; valid parameters: {', '.join(valid)}"
        ) from exc
    return cls(**params)
