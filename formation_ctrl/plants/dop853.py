"""scipy's DOP853 (``solve_ivp(method="DOP853")``) compiled with numba, around a compiled
right-hand side: the whole integration of a segment is one call, no Python per evaluation.

A port, not a new method: the tableau is scipy's own (the class attributes of
:class:`scipy.integrate.DOP853`), and so are the error norm (the 5th/3rd-order blend of
Hairer's DOP853), the step-size control (safety 0.9, factors in [0.2, 10], no growth
right after a rejection, the minimum step ``10 ulp(t)``), the initial step selection
(Hairer, Norsett & Wanner, Sec. II.4) and the 7th-degree dense output. The accepted steps
equal scipy's to rounding — bit for bit on the machine it was written on: the same
operations in the same order, the dot products through BLAS as numpy's are (numba's
``np.dot``). ``tests/test_dop853.py`` checks it step by step and on the dense output;
scipy's ``solve_ivp`` stays the reference and the path for Python right-hand sides.

The right-hand side is a compiled function ``rhs(t, y, args) -> y_dot`` (a new (n,) array;
``args`` any tuple numba can pass), given to :func:`integrate` as an argument. A
non-finite ``y_dot`` makes the step's error norm NaN, so the step is rejected and shrunk,
as in scipy; the first time it happened is reported. Dense output is computed only for
the steps that hold a requested time (``t_dense``), so a step without one costs 12
evaluations, not 15. Scalar ``rtol``, ``atol``; forward in time.

Compilation: numba compiles :func:`integrate` once per ``rhs`` and process and cannot keep
it in its on-disk cache (a compiled function passed as a value is lowered as a dynamic
address, which numba refuses to cache; a closure over it hashes the function's per-process
identity). Measured under load on the 2-core machine: 12-20 s per process for a 2-state
test system, which docs/performance.md records with the way out.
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
"""scipy raises a smaller ``rtol`` to this (with a warning); so does :func:`dop853`."""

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


@jit
def integrate(rhs, args, t0, t_bound, y0, rtol, atol, max_step, t_dense):
    """:func:`dop853` compiled: the loop of ``solve_ivp`` around ``RungeKutta.step``."""
    n = y0.shape[0]
    ts, ys = np.empty((64, 1)), np.empty((64, n))
    dense, dense_index = (
        np.empty((max(t_dense.shape[0], 1), n)),
        np.empty(t_dense.shape[0], np.int64),
    )
    ts[0, 0], ys[0] = t0, y0
    steps, g, n_dense, nfev = 0, 0, 0, 1
    while g < t_dense.shape[0] and t_dense[g] <= t0:
        g += 1
    t_nonfinite = np.nan
    y = y0.copy()
    f = rhs(t0, y, args)
    if not _finite(f):
        t_nonfinite = t0
    K = np.empty((N_STAGES + 4, n))
    Kr = K[: N_STAGES + 1]
    t, status, h_abs = t0, 1, 0.0
    if t == t_bound:
        status = STATUS_FINISHED
    else:
        h0, d1, scale = _first_guess(t0, y, f, t_bound, rtol, atol)
        f1 = rhs(t0 + h0, y + h0 * f, args)
        nfev += 1
        if not _finite(f1) and np.isnan(t_nonfinite):
            t_nonfinite = t0 + h0
        h_abs = _initial_step(h0, d1, scale, f, f1, t_bound - t0, max_step)
    while status == 1:
        min_step = 10 * abs(np.nextafter(t, np.inf) - t)
        h_abs = max_step if h_abs > max_step else min_step if h_abs < min_step else h_abs
        rejected = False
        while True:
            if h_abs < min_step:
                status = STATUS_FAILED
                break
            t_new = t + h_abs
            if t_new - t_bound > 0:
                t_new = t_bound
            h = t_new - t
            h_abs = abs(h)
            K[0] = f
            for s in range(1, N_STAGES):
                K[s] = rhs(t + C[s] * h, _combine(y, K, A[s], s, h), args)
            y_new = y + h * np.dot(K[:N_STAGES].T, B)
            f_new = rhs(t + h, y_new, args)
            nfev += N_STAGES
            K[N_STAGES] = f_new
            for s in range(N_STAGES + 1):
                if not _finite(K[s]) and np.isnan(t_nonfinite):
                    t_nonfinite = t + (C[s] * h if s < N_STAGES else h)
            scale = atol + np.maximum(np.abs(y), np.abs(y_new)) * rtol
            err = _error_norm(Kr, h, scale)
            if err < 1:
                factor = MAX_FACTOR if err == 0 else _min(MAX_FACTOR, SAFETY * err**ERROR_EXPONENT)
                if rejected:
                    factor = _min(1.0, factor)
                h_abs *= factor
                break
            h_abs *= _max(MIN_FACTOR, SAFETY * err**ERROR_EXPONENT)
            rejected = True
        if status == STATUS_FAILED:
            break
        first = g
        while g < t_dense.shape[0] and t_dense[g] <= t_new:
            g += 1
        inner = first
        while inner < g and t_dense[inner] < t_new:
            inner += 1
        if inner > first:
            for e in range(A_EXTRA.shape[0]):
                s = N_STAGES + 1 + e
                K[s] = rhs(t + C_EXTRA[e] * h, _combine(y, K, A_EXTRA[e], s, h), args)
            nfev += A_EXTRA.shape[0]
            F = _dense_coefficients(K, y, y_new, f_new, h)
            for m in range(first, inner):
                dense[n_dense] = _dense_value(F, y, (t_dense[m] - t) / h)
                dense_index[n_dense] = m
                n_dense += 1
        t, y, f = t_new, y_new, f_new
        steps += 1
        ts, ys = _grown(ts, steps), _grown(ys, steps)
        ts[steps, 0], ys[steps] = t, y
        if t - t_bound >= 0:
            status = STATUS_FINISHED
    return (ts[: steps + 1, 0].copy(), ys[: steps + 1].copy(), dense[:n_dense].copy(),
            dense_index[:n_dense].copy(), status, nfev, t_nonfinite)  # fmt: skip


def dop853(
    rhs: Callable,
    t_span: tuple[float, float],
    y0: np.ndarray,
    args: tuple = (),
    rtol: float = 1e-10,
    atol: float = 1e-10,
    max_step: float = np.inf,
    t_dense: np.ndarray | None = None,
) -> Dop853Result:
    """Integrate ``y' = rhs(t, y, args)`` over ``t_span`` as ``solve_ivp(method="DOP853")``.

    ``rhs`` a numba-compiled function returning a new (n,) array; ``y0`` (n,); ``t_dense``
    sorted times whose dense-output values are wanted (see :class:`Dop853Result`).
    ConfigError for a backward span, a non-positive ``max_step`` or a negative ``atol``.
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
    t, y, y_dense, index, status, nfev, t_bad = integrate(
        rhs, args, t0, t1, y0, max(float(rtol), RTOL_MIN), float(atol), float(max_step), grid
    )
    return Dop853Result(
        t=t, y=y, y_dense=y_dense, dense_index=index, status=int(status), nfev=int(nfev),
        t_nonfinite=None if math.isnan(t_bad) else float(t_bad),
    )  # fmt: skip
