"""scipy's DOP853 (``solve_ivp(method="DOP853")``) compiled with numba, around a compiled
right-hand side: the whole integration of a segment is one call, no Python per evaluation.

A port, not a new method: the tableau is scipy's own (the class attributes of
:class:`scipy.integrate.DOP853`), and so are the error norm (the 5th/3rd-order blend of
Hairer's DOP853), the step-size control (safety 0.9, factors in [0.2, 10], no growth
right after a rejection, the minimum step ``10 ulp(t)``), the initial step selection
(Hairer, Norsett & Wanner, Sec. II.4) and the 7th-degree dense output. The accepted steps
equal scipy's to rounding — bit for bit on the machine it was written on: the same
operations in the same order, the dot products through BLAS as numpy's are (numba's
``np.dot``). ``tests/plants/test_dop853.py`` checks it step by step and on the dense output;
scipy's ``solve_ivp`` stays the reference and the path for Python right-hand sides.

The right-hand side is a compiled function ``rhs(t, y, args) -> y_dot`` (a new (n,) array;
``args`` any tuple numba can pass). The integrator never calls it: a run (:func:`start`)
asks for one evaluation at a time and a few-line compiled driver beside ``rhs`` answers
(:func:`give`), so that the driver names ``rhs`` as a global and numba caches it on disk. A
non-finite ``y_dot`` makes the step's error norm NaN, so the step is rejected and shrunk,
as in scipy; the first time it happened is reported. Dense output is computed only for
the steps that hold a requested time (``t_dense``), so a step without one costs 12
evaluations, not 15. Scalar ``rtol``, ``atol``; forward in time.

Why not ``integrate(rhs, ...)``: numba lowers a compiled function passed as a value to a
dynamic address and then refuses to cache the caller (and a closure over it hashes the
function's per-process identity), so every process would recompile the integrator —
12-20 s measured on the loaded 2-core machine, more than the run it serves
(docs/performance.md, the ideal run of Fig. 4).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.integrate import DOP853

from formation_ctrl.errors import ConfigError
from formation_ctrl.jit import jit

A, B, C, E3, E5, D, A_EXTRA, C_EXTRA = (
    np.array(getattr(DOP853, name), order="C") for name in "A B C E3 E5 D A_EXTRA C_EXTRA".split()
)  # own C-ordered copies (scipy's are views), so that numba bakes them into cached code
N_STAGES = DOP853.n_stages
ERROR_EXPONENT = -1.0 / (DOP853.error_estimator_order + 1)
SAFETY, MIN_FACTOR, MAX_FACTOR = 0.9, 0.2, 10.0
"""The step-size control constants of ``scipy.integrate._ivp.rk``."""
RTOL_MIN = 100 * np.finfo(float).eps
"""scipy raises a smaller ``rtol`` to this (with a warning); :func:`dop853` too (silently)."""

STATUS_FINISHED, STATUS_FAILED = 0, -1
"""``Dop853Result.status``: reached ``t_span[1]``; the step fell below ``10 ulp(t)``."""


@dataclass(frozen=True)
class Dop853Result:
    """One integration: ``t`` (S+1,) the start and every accepted step, ``y`` (S+1, n)
    there; ``y_dense`` (G, n) the dense output at the requested times ``t_dense`` that lie
    strictly inside an accepted step (``dense_index`` (G,) their positions in
    ``t_dense``; a requested time equal to a step's end is that step's ``y``).
    ``status``: :data:`STATUS_FINISHED` or :data:`STATUS_FAILED`; ``nfev`` evaluations of
    ``rhs``; ``t_nonfinite`` the first time ``rhs`` returned a non-finite value, else None.
    """

    t: np.ndarray
    y: np.ndarray
    y_dense: np.ndarray
    dense_index: np.ndarray
    status: int
    nfev: int
    t_nonfinite: float | None

    @property
    def message(self) -> str:
        if self.status == STATUS_FINISHED:
            return "The solver successfully reached the end of the integration interval."
        return "Required step size is less than spacing between numbers."


@jit
def _max(a: float, b: float) -> float:
    """Python's ``max(a, b)``: ``a`` unless ``b > a`` (so a NaN ``b`` gives ``a``)."""
    return b if b > a else a


@jit
def _min(a: float, b: float) -> float:
    """Python's ``min(a, b)``: ``a`` unless ``b < a``."""
    return b if b < a else a


@jit
def _rms(x: np.ndarray, scale: np.ndarray) -> float:
    """``norm(x / scale)`` of ``scipy.integrate._ivp.common``: ``|x / scale|_2 / sqrt(n)``."""
    q = x / scale
    return math.sqrt(np.dot(q, q)) / q.shape[0] ** 0.5


@jit
def _combine(y: np.ndarray, K: np.ndarray, a: np.ndarray, s: int, h: float) -> np.ndarray:
    """``y + np.dot(K[:s].T, a[:s]) * h`` as scipy's ``rk_step`` writes it (BLAS's dot)."""
    return y + np.dot(K[:s].T, a[:s]) * h


@jit
def _finite(f: np.ndarray) -> bool:
    for i in range(f.shape[0]):
        if not math.isfinite(f[i]):
            return False
    return True


@jit
def _first_guess(t0, y0, f0, t_bound, rtol, atol):
    """The first half of scipy's ``select_initial_step``: ``(h0, d1, scale)``."""
    scale = atol + np.abs(y0) * rtol
    d0, d1 = _rms(y0, scale), _rms(f0, scale)
    h0 = 1e-6 if d0 < 1e-5 or d1 < 1e-5 else 0.01 * d0 / d1
    return _min(h0, abs(t_bound - t0)), d1, scale


@jit
def _initial_step(h0, d1, scale, f0, f1, interval, max_step):
    """The second half of ``select_initial_step`` (error estimator order 7), given
    ``f1 = rhs(t0 + h0, y0 + h0 f0)``."""
    d2 = _rms(f1 - f0, scale) / h0
    if d1 <= 1e-15 and d2 <= 1e-15:
        h1 = _max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / _max(d1, d2)) ** (1.0 / 8.0)
    return _min(_min(_min(100 * h0, h1), interval), max_step)


@jit
def _error_norm(K: np.ndarray, h: float, scale: np.ndarray) -> float:
    """``DOP853._estimate_error_norm``: the 5th-order error blended with the 3rd's, with
    scipy's operations (``np.linalg.norm(x)**2`` is ``sqrt(x . x)**2``)."""
    err5 = np.dot(K.T, E5) / scale
    err3 = np.dot(K.T, E3) / scale
    e5 = math.sqrt(np.dot(err5, err5)) ** 2
    e3 = math.sqrt(np.dot(err3, err3)) ** 2
    if e5 == 0.0 and e3 == 0.0:
        return 0.0
    return abs(h) * e5 / math.sqrt((e5 + 0.01 * e3) * scale.shape[0])


@jit
def _dense_coefficients(K, y_old, y, f, h):
    """``DOP853._dense_output_impl`` after the extra stages 13-15 are in ``K``: the (7, n)
    coefficients ``F`` of the interpolant over the step ``[t_old, t_old + h]``."""
    n = y.shape[0]
    F = np.empty((7, n))
    dy = y - y_old
    F[0] = dy
    F[1] = h * K[0] - dy
    F[2] = 2 * dy - h * (f + K[0])
    F[3:] = h * np.dot(D, K)
    return F


@jit
def _dense_value(F: np.ndarray, y_old: np.ndarray, x: float) -> np.ndarray:
    """``Dop853DenseOutput._call_impl`` at the fraction ``x`` of the step."""
    n = y_old.shape[0]
    out = np.zeros(n)
    for k in range(7):
        for i in range(n):
            out[i] += F[6 - k, i]
            out[i] *= x if k % 2 == 0 else 1.0 - x
    for i in range(n):
        out[i] += y_old[i]
    return out


@jit
def _grown(a: np.ndarray, rows: int) -> np.ndarray:
    """``a`` (M, n), or a copy with 2 M rows if row ``rows`` would not fit."""
    if rows < a.shape[0]:
        return a
    out = np.empty((2 * a.shape[0], a.shape[1]))
    out[: a.shape[0]] = a
    return out


# The run of an integration, a tuple of arrays (numba passes it between compiled calls):
# (fs, iz, y, f, y_new, K, y_req, scale, ts, ys, dense, dense_index, t_dense) with the
# scalars in fs (float) and iz (int) at these indices.
_T, _T_BOUND, _RTOL, _ATOL, _MAX_STEP, _H_ABS, _H, _T_NEW, _T_REQ, _MIN_STEP = range(10)
_H0, _D1, _T_BAD = 10, 11, 12
_PHASE, _STAGE, _REJECTED, _STEPS, _G, _N_DENSE, _NFEV, _STATUS, _FIRST, _INNER = range(10)
_F0, _F1, _STAGES, _F_NEW, _EXTRA, _DONE = range(6)
"""Phases: what the requested evaluation is for (initial slope, the initial step's trial
slope, stages 1-11, the slope at the step's end, the dense output's stages 13-15)."""


@jit
def start(t0, t_bound, y0, rtol, atol, max_step, t_dense):
    """A run of DOP853 from ``(t0, y0)`` to ``t_bound``; it first asks for ``rhs(t0, y0)``.

    The driver of a compiled right-hand side ``rhs`` (a module-level compiled function, so
    that numba caches the driver on disk)::

        run = start(t0, t_bound, y0, rtol, atol, max_step, t_dense)
        while wants(run):
            run = give(run, rhs(request_time(run), request_point(run), args))
        return outcome(run)
    """
    n = y0.shape[0]
    fs = np.zeros(13)
    fs[_T], fs[_T_BOUND], fs[_RTOL], fs[_ATOL], fs[_MAX_STEP] = t0, t_bound, rtol, atol, max_step
    fs[_T_REQ], fs[_T_BAD] = t0, np.nan
    iz = np.zeros(10, np.int64)
    iz[_PHASE], iz[_STATUS] = _F0, 1
    g = 0
    while g < t_dense.shape[0] and t_dense[g] <= t0:
        g += 1
    iz[_G] = g
    ts, ys = np.empty((64, 1)), np.empty((64, n))
    ts[0, 0], ys[0] = t0, y0
    dense = np.empty((max(t_dense.shape[0], 1), n))
    return (
        fs,
        iz,
        y0.copy(),
        np.empty(n),
        np.empty(n),
        np.empty((N_STAGES + 4, n)),
        y0.copy(),
        np.empty(n),
        ts,
        ys,
        dense,
        np.empty(t_dense.shape[0], np.int64),
        t_dense,
    )


@jit
def wants(run) -> bool:
    """Whether the run asks for an evaluation (False: finished or failed)."""
    return run[1][_PHASE] != _DONE


@jit
def request_time(run) -> float:
    """The time of the evaluation asked for."""
    return run[0][_T_REQ]


@jit
def request_point(run) -> np.ndarray:
    """The state of the evaluation asked for (n,): read it before the next :func:`give`."""
    return run[6]


@jit
def _ask(run, t, y) -> None:
    run[0][_T_REQ] = t
    run[6][:] = y


@jit
def _new_step(run) -> None:
    """``_step_impl``'s start: the minimum step and the clamped trial step."""
    fs, iz = run[0], run[1]
    t = fs[_T]
    min_step = 10 * abs(np.nextafter(t, np.inf) - t)
    h_abs, max_step = fs[_H_ABS], fs[_MAX_STEP]
    fs[_H_ABS] = max_step if h_abs > max_step else min_step if h_abs < min_step else h_abs
    fs[_MIN_STEP] = min_step
    iz[_REJECTED] = 0


@jit
def _attempt(run) -> None:
    """One trial of ``_step_impl``'s loop: fail below the minimum step, else ask for stage 1."""
    fs, iz, y, f, K = run[0], run[1], run[2], run[3], run[5]
    if fs[_H_ABS] < fs[_MIN_STEP]:
        iz[_STATUS], iz[_PHASE] = STATUS_FAILED, _DONE
        return
    t = fs[_T]
    t_new = t + fs[_H_ABS]
    if t_new - fs[_T_BOUND] > 0:
        t_new = fs[_T_BOUND]
    h = t_new - t
    fs[_T_NEW], fs[_H], fs[_H_ABS] = t_new, h, abs(h)
    K[0] = f
    iz[_STAGE], iz[_PHASE] = 1, _STAGES
    _ask(run, t + C[1] * h, _combine(y, K, A[1], 1, h))


@jit
def _finish(run):
    """The accepted step becomes the current point; the next step starts (or the run ends)."""
    fs, iz, y, f, y_new, K = run[0], run[1], run[2], run[3], run[4], run[5]
    fs[_T] = fs[_T_NEW]
    y[:] = y_new
    f[:] = K[N_STAGES]
    steps = iz[_STEPS] + 1
    iz[_STEPS] = steps
    ts, ys = _grown(run[8], steps), _grown(run[9], steps)
    ts[steps, 0], ys[steps] = fs[_T], y
    run = (
        run[0],
        run[1],
        run[2],
        run[3],
        run[4],
        run[5],
        run[6],
        run[7],
        ts,
        ys,
        run[10],
        run[11],
        run[12],
    )
    if fs[_T] - fs[_T_BOUND] >= 0:
        iz[_STATUS], iz[_PHASE] = STATUS_FINISHED, _DONE
    else:
        _new_step(run)
        _attempt(run)
    return run


@jit
def _judge(run):
    """``_step_impl`` after the step's end slope: accept (then the dense stages if a
    requested time lies inside the step) or reject and shrink."""
    fs, iz, y, y_new, K, t_dense = run[0], run[1], run[2], run[4], run[5], run[12]
    h = fs[_H]
    scale = fs[_ATOL] + np.maximum(np.abs(y), np.abs(y_new)) * fs[_RTOL]
    err = _error_norm(K[: N_STAGES + 1], h, scale)
    if not err < 1:  # so that a NaN error rejects the step, as in scipy
        fs[_H_ABS] *= _max(MIN_FACTOR, SAFETY * err**ERROR_EXPONENT)
        iz[_REJECTED] = 1
        _attempt(run)
        return run
    factor = MAX_FACTOR if err == 0 else _min(MAX_FACTOR, SAFETY * err**ERROR_EXPONENT)
    if iz[_REJECTED]:
        factor = _min(1.0, factor)
    fs[_H_ABS] *= factor
    g, first = iz[_G], iz[_G]
    while g < t_dense.shape[0] and t_dense[g] <= fs[_T_NEW]:
        g += 1
    inner = first
    while inner < g and t_dense[inner] < fs[_T_NEW]:
        inner += 1
    iz[_G], iz[_FIRST], iz[_INNER] = g, first, inner
    if inner == first:
        return _finish(run)
    s = N_STAGES + 1
    iz[_STAGE], iz[_PHASE] = s, _EXTRA
    _ask(run, fs[_T] + C_EXTRA[0] * h, _combine(y, K, A_EXTRA[0], s, h))
    return run


@jit
def _interpolate(run) -> None:
    """The dense output at the requested times strictly inside the accepted step."""
    fs, iz, y, y_new, K = run[0], run[1], run[2], run[4], run[5]
    dense, dense_index, t_dense = run[10], run[11], run[12]
    t, h = fs[_T], fs[_H]
    F = _dense_coefficients(K, y, y_new, K[N_STAGES], h)
    k = iz[_N_DENSE]
    for m in range(iz[_FIRST], iz[_INNER]):
        dense[k] = _dense_value(F, y, (t_dense[m] - t) / h)
        dense_index[k] = m
        k += 1
    iz[_N_DENSE] = k


@jit
def give(run, f: np.ndarray):
    """Hand the run ``rhs(request_time(run), request_point(run))``; returns the run, which
    then asks for its next evaluation or has ended."""
    fs, iz, y, fcur, y_new, K = run[0], run[1], run[2], run[3], run[4], run[5]
    iz[_NFEV] += 1
    if not _finite(f) and np.isnan(fs[_T_BAD]):
        fs[_T_BAD] = fs[_T_REQ]
    phase, t, h = iz[_PHASE], fs[_T], fs[_H]
    if phase == _F0:
        fcur[:] = f
        if t == fs[_T_BOUND]:
            iz[_STATUS], iz[_PHASE] = STATUS_FINISHED, _DONE
            return run
        h0, d1, scale = _first_guess(t, y, fcur, fs[_T_BOUND], fs[_RTOL], fs[_ATOL])
        fs[_H0], fs[_D1] = h0, d1
        run[7][:] = scale
        iz[_PHASE] = _F1
        _ask(run, t + h0, y + h0 * fcur)
    elif phase == _F1:
        fs[_H_ABS] = _initial_step(
            fs[_H0], fs[_D1], run[7], fcur, f, fs[_T_BOUND] - t, fs[_MAX_STEP]
        )
        _new_step(run)
        _attempt(run)
    elif phase == _STAGES:
        s = iz[_STAGE]
        K[s] = f
        s += 1
        iz[_STAGE] = s
        if s < N_STAGES:
            _ask(run, t + C[s] * h, _combine(y, K, A[s], s, h))
        else:
            y_new[:] = y + h * np.dot(K[:N_STAGES].T, B)
            iz[_PHASE] = _F_NEW
            _ask(run, t + h, y_new)
    elif phase == _F_NEW:
        K[N_STAGES] = f
        return _judge(run)
    elif phase == _EXTRA:
        s = iz[_STAGE]
        K[s] = f
        s += 1
        iz[_STAGE] = s
        e = s - N_STAGES - 1
        if e < A_EXTRA.shape[0]:
            _ask(run, t + C_EXTRA[e] * h, _combine(y, K, A_EXTRA[e], s, h))
        else:
            _interpolate(run)
            return _finish(run)
    return run


@jit
def outcome(run):
    """``(t, y, y_dense, dense_index, status, nfev, t_nonfinite)`` of an ended run (the
    fields of :class:`Dop853Result`; ``t_nonfinite`` NaN for none)."""
    fs, iz = run[0], run[1]
    steps, k = iz[_STEPS], iz[_N_DENSE]
    return (
        run[8][: steps + 1, 0].copy(),
        run[9][: steps + 1].copy(),
        run[10][:k].copy(),
        run[11][:k].copy(),
        iz[_STATUS],
        iz[_NFEV],
        fs[_T_BAD],
    )


def result(raw: tuple) -> Dop853Result:
    """:class:`Dop853Result` of a compiled driver's ``outcome(run)``."""
    t, y, y_dense, index, status, nfev, t_bad = raw
    return Dop853Result(
        t=t,
        y=y,
        y_dense=y_dense,
        dense_index=index,
        status=int(status),
        nfev=int(nfev),
        t_nonfinite=None if math.isnan(t_bad) else float(t_bad),
    )


@dataclass(frozen=True)
class CompiledSystem:
    """A compiled right-hand side ready to integrate: its ``driver`` (the compiled loop of
    :func:`start` around it, see :func:`dop853`) and the ``args`` it is evaluated with;
    ``observe(times (T,), ys (T, n))``, if given, what the system's owner reports at
    integrated points (for a closed loop: the controls and the controller's series)."""

    driver: Callable
    args: tuple
    observe: Callable | None = None

    def integrate(
        self,
        t_span: tuple[float, float],
        y0: np.ndarray,
        rtol: float,
        atol: float,
        max_step: float,
        t_dense: np.ndarray | None = None,
    ) -> Dop853Result:
        """:func:`dop853` of this system."""
        return dop853(self.driver, t_span, y0, self.args, rtol, atol, max_step, t_dense)


def dop853(
    driver: Callable,
    t_span: tuple[float, float],
    y0: np.ndarray,
    args: tuple = (),
    rtol: float = 1e-10,
    atol: float = 1e-10,
    max_step: float = np.inf,
    t_dense: np.ndarray | None = None,
) -> Dop853Result:
    """Integrate ``y' = rhs(t, y, args)`` over ``t_span`` as ``solve_ivp(method="DOP853")``.

    ``driver(t0, t1, y0, rtol, atol, max_step, t_dense, args)``: the compiled loop of
    :func:`start` around one ``rhs`` (returning ``outcome(run)``); ``y0`` (n,); ``t_dense``
    sorted times whose dense-output values are wanted (see :class:`Dop853Result`).
    ``rtol`` below scipy's floor is raised to it. ConfigError for a backward or
    non-finite span, a non-positive ``max_step`` or a negative tolerance.
    """
    t0, t1 = float(t_span[0]), float(t_span[1])
    if not (math.isfinite(t0) and math.isfinite(t1) and t1 >= t0):
        raise ConfigError(f"dop853: t_span must be finite with t0 <= t1, got {t_span!r}")
    if not max_step > 0 or not atol >= 0 or not rtol >= 0:
        raise ConfigError(
            f"dop853: need max_step > 0, atol >= 0, rtol >= 0; got {max_step}, {atol}, {rtol}"
        )
    y0 = np.array(y0, dtype=float).ravel()
    grid = np.empty(0) if t_dense is None else np.ascontiguousarray(t_dense, dtype=float)
    rtol = max(float(rtol), RTOL_MIN)
    return result(driver(t0, t1, y0, rtol, float(atol), float(max_step), grid, args))
