"""The closed loop of [Do2008] on the ideal plant as one compiled right-hand side: what
the do2008 team's continuous-time face offers the continuous-time runner
(:meth:`.controller.Do2008Team.compiled_closed_loop`), integrated by the compiled DOP853
(:mod:`formation_ctrl.plants.dop853`) a whole segment per call.

:func:`rhs` is ``y_dot`` of ``y = [state.ravel(), theta_hat.ravel()]`` (N robots, state
``[x, y, phi, v, w]``): the reference at t (:func:`.curves.sample_row`,
:func:`.curves.write_ref`), who hears whom
(Assumption 1, ``hypot(q_i - q_j) < R_hi_i`` as :func:`formation_ctrl.sensing.who_hears`,
senders ascending), Stage I (:func:`~formation_ctrl.control.compiled.stages.stage_one_rows`),
exchange 2 (the senders' ``[alpha_v, alpha_v_dot, c]``, zeros on padding, as
:func:`formation_ctrl.controllers.exchange.route`), Stage II (:func:`~formation_ctrl.control.
compiled.stages.stage_two_rows`: tau and eq. 46) and eq. (5)
(:func:`formation_ctrl.plants.compiled.team_vector_field`) — the Python path of
``runner/continuous.py`` step for step. The neighbour slots are N - 1 for every robot
(padding never changes a sum, docs/derivation.md §6). A non-finite state or law output
gives a non-finite ``y_dot``, so that the integrator rejects the step, as
:func:`formation_ctrl.plants.ideal.integrate_closed_loop` does.

Offered only in the paper's own setting: the compiled backend, no deviation (no torque
limit, eq. 46 as it is) and a reference curve with a compiled sampler; otherwise None and
the runner keeps the Python path (scipy's DOP853), the reference this one is tested
against (tests/controllers/test_closed_loop.py).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from formation_ctrl.control.compiled.curves import (
    SAMPLE_SIZE,
    compiled_form,
    sample_row,
    write_ref,
)
from formation_ctrl.control.compiled.records import (
    REF_SIZE,
    StageTwoConstants,
    TickInputs,
    stage_one_constants,
)
from formation_ctrl.control.compiled.stages import stage_one_rows, stage_two_rows
from formation_ctrl.control.compiled.workspace import empty_stage_one, empty_stage_two
from formation_ctrl.control.stage_two import StageOneHeard
from formation_ctrl.controllers.base import RobotInfo
from formation_ctrl.controllers.do2008.law import LawRows
from formation_ctrl.jit import jit
from formation_ctrl.plants.compiled import team_vector_field
from formation_ctrl.plants.dop853 import (
    CompiledSystem,
    give,
    outcome,
    request_point,
    request_time,
    start,
    wants,
)
from formation_ctrl.plants.ideal import STATE_DIM, TeamDynamics
from formation_ctrl.sensing.pairs import dense_pairs, heard_rows


@jit
def hear(y: np.ndarray, R_hi: np.ndarray, a: np.ndarray, b: np.ndarray, tick, index) -> None:
    """Exchange 1 of the exact states in ``y``: robot i hears j (j != i) iff
    ``hypot(q_i - q_j) < R_hi_i`` (Assumption 1), senders ascending in ``index`` (N, N-1),
    -1 and zeros on padding (as :func:`formation_ctrl.sensing.gather` fills it); the
    robots' own pose and vel; ``a_ij, b_ij`` from the (N, N) pair constants ``a, b``."""
    n = R_hi.shape[0]
    q = np.empty((n, 2))
    for i in range(n):
        q[i, 0], q[i, 1] = y[STATE_DIM * i], y[STATE_DIM * i + 1]
    pair_a, pair_b, _ = dense_pairs(q, R_hi.reshape(1, n), 1)  # the one pair search
    heard, count = heard_rows(q, R_hi, pair_a, pair_b)
    for i in range(n):
        for d in range(3):
            tick.pose[i, d] = y[STATE_DIM * i + d]
        tick.vel[i, 0], tick.vel[i, 1] = y[STATE_DIM * i + 3], y[STATE_DIM * i + 4]
        k = count[i]
        for s in range(k):
            j = heard[i, s]
            o = STATE_DIM * j
            tick.mask[i, s] = True
            index[i, s] = j
            tick.q_j[i, s, 0], tick.q_j[i, s, 1] = y[o], y[o + 1]
            tick.phi_j[i, s], tick.v_j[i, s], tick.w_j[i, s] = y[o + 2], y[o + 3], y[o + 4]
            tick.a_ij[i, s], tick.b_ij[i, s] = a[i, j], b[i, j]
        for m in range(k, n - 1):
            tick.mask[i, m] = False
            index[i, m] = -1
            tick.q_j[i, m, 0], tick.q_j[i, m, 1] = 0.0, 0.0
            tick.phi_j[i, m], tick.v_j[i, m], tick.w_j[i, m] = 0.0, 0.0, 0.0
            tick.a_ij[i, m], tick.b_ij[i, m] = a[i, i], b[i, i]


@jit
def route_stage_one(index: np.ndarray, s1, heard) -> None:
    """Exchange 2: slot (i, k) gets sender ``index[i, k]``'s ``[alpha_v, alpha_v_dot, c]``
    of Stage I, zeros on padding."""
    for i in range(index.shape[0]):
        for k in range(index.shape[1]):
            j = index[i, k]
            if j < 0:
                heard.alpha_v[i, k], heard.alpha_v_dot[i, k] = 0.0, 0.0
                heard.c[i, k, 0], heard.c[i, k, 1] = 0.0, 0.0
            else:
                heard.alpha_v[i, k], heard.alpha_v_dot[i, k] = s1.alpha_v[j], s1.alpha_v_dot[j]
                heard.c[i, k, 0], heard.c[i, k, 1] = s1.c[j, 0], s1.c[j, 1]


@jit
def _all_finite(x: np.ndarray) -> bool:
    for v in x.ravel():
        if not math.isfinite(v):
            return False
    return True


@jit
def rhs(t: float, y: np.ndarray, args) -> np.ndarray:
    """``y_dot`` of the closed loop at ``(t, y)`` (see the module docstring); ``args`` as
    :func:`closed_loop_args` builds them."""
    (curve, prm, row, R_hi, a, b, dyn, one, two, tick, s1, heard, theta, s2, index) = args
    n, n_theta = R_hi.shape[0], theta.shape[1]
    n_state = STATE_DIM * n
    out = np.empty(y.shape[0])
    if not _all_finite(y):
        out[:] = np.nan
        return out
    sample_row(curve, prm, t, row)
    write_ref(row, tick.ref)
    hear(y, R_hi, a, b, tick, index)
    stage_one_rows(one, tick, s1)
    route_stage_one(index, s1, heard)
    for i in range(n):
        for m in range(n_theta):
            theta[i, m] = y[n_state + n_theta * i + m]
    stage_two_rows(two, tick, heard, theta, s1, s2)
    if not (_all_finite(s2.tau) and _all_finite(s2.theta_hat_dot)):
        out[:] = np.nan
        return out
    r, bw, c, m11bar, m22bar, D_bar = dyn
    state = y[:n_state].reshape(n, STATE_DIM)
    f = team_vector_field(state, s2.tau, r, bw, c, m11bar, m22bar, D_bar)
    out[:n_state] = f.ravel()
    out[n_state:] = s2.theta_hat_dot.ravel()
    return out


@jit
def integrate_segment(t0, t1, y0, rtol, atol, max_step, t_dense, args):
    """The compiled DOP853 of :mod:`formation_ctrl.plants.dop853` around :func:`rhs`."""
    run = start(t0, t1, y0, rtol, atol, max_step, t_dense)
    while wants(run):
        run = give(run, rhs(request_time(run), request_point(run), args))
    return outcome(run)


@jit
def law_outputs(times: np.ndarray, ys: np.ndarray, args):
    """The law's outputs at the points ``(times[m], ys[m])`` (T of them): ``tau`` (T, N, 2)
    [N m], ``alpha`` (T, N, 3) alpha_phi, alpha_v (eq. 30), alpha_w (eq. 38), ``phi_ie``
    (T, N) (eq. 15): what the team face's ``step`` and ``series`` give there (NaN torques
    at a non-finite point)."""
    s1, s2 = args[10], args[13]
    T, n = times.shape[0], args[3].shape[0]
    tau, alpha, phi_ie = np.empty((T, n, 2)), np.empty((T, n, 3)), np.empty((T, n))
    for m in range(T):
        y = ys[m].copy()
        if not _all_finite(y):
            tau[m], alpha[m], phi_ie[m] = np.nan, np.nan, np.nan
            continue
        rhs(times[m], y, args)
        tau[m] = s2.tau
        for i in range(n):
            alpha[m, i, 0], alpha[m, i, 1] = s1.alpha_phi[i], s1.alpha_v[i]
            alpha[m, i, 2] = s2.alpha_w[i]
            phi_ie[m, i] = s1.phi_ie[i]
    return tau, alpha, phi_ie


def closed_loop_args(
    law: LawRows, robots: Sequence[RobotInfo], curve: tuple[int, np.ndarray], dyn: TeamDynamics
) -> tuple:
    """The arguments of :func:`rhs` for the team ``law`` of ``robots`` (their sensing radii
    ``R_hi``), the reference ``curve`` (:func:`.curves.compiled_form`) and the plant's
    ``dyn``: the constants and the records the evaluations write into, allocated once."""
    n = len(robots)
    K = max(n - 1, 1)
    e = np.empty
    tick = TickInputs(
        pose=e((n, 3)),
        vel=e((n, 2)),
        offset=np.array(law.offsets, dtype=float),
        mask=np.zeros((n, K), np.bool_),
        q_j=e((n, K, 2)),
        phi_j=e((n, K)),
        v_j=e((n, K)),
        w_j=e((n, K)),
        a_ij=e((n, K)),
        b_ij=e((n, K)),
        ref=e(REF_SIZE),
    )
    g = law.gains
    every = np.arange(n)
    a, b = g.pair_ab(every[:, None], every[None, :])
    one = stage_one_constants(law.k0, g.psi_fn, g.bump_fn)
    two = StageTwoConstants(
        k0=law.k0,
        k=law.k.copy(),
        L=law.L.copy(),
        Gamma=law.Gamma.copy(),
        r=law.r.copy(),
        b=law.b.copy(),
    )
    n_theta = law.theta_hat.shape[1]
    s2 = empty_stage_two(n, n_theta)
    R_hi = np.array([rb.R_hi for rb in robots], dtype=float)
    dynamics = (dyn.r, dyn.b, dyn.c, dyn.m11bar, dyn.m22bar, dyn.D_bar)
    return (
        curve[0],
        curve[1],
        np.empty(SAMPLE_SIZE),
        R_hi,
        np.ascontiguousarray(a, float),
        np.ascontiguousarray(b, float),
        dynamics,
        one,
        two,
        tick,
        empty_stage_one(n, K),
        StageOneHeard(alpha_v=e((n, K)), alpha_v_dot=e((n, K)), c=e((n, K, 2))),
        np.empty((n, n_theta)),
        s2,
        np.full((n, K), -1, np.int64),
    )


def compiled_system(
    law: LawRows, robots: Sequence[RobotInfo], reference: object, dyn: TeamDynamics
) -> CompiledSystem | None:
    """The compiled closed loop of ``law`` (see the module docstring), or None where it does
    not apply: the numpy backend, a deviation (torque limit, adaptation options), a curve
    without a compiled sampler, a team of fewer than 2."""
    curve = compiled_form(reference)
    if law.backend != "compiled" or law.deviations.parts or curve is None or len(robots) < 2:
        return None
    args = closed_loop_args(law, robots, curve, dyn)
    n_state = STATE_DIM * len(robots)

    def observe(times: np.ndarray, ys: np.ndarray) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """The torques (T, N, 2) and the series (name -> (T, N, w)) of
        :meth:`.law.LawRows.series` at the points ``ys`` (T, n_y)."""
        tau, alpha, phi_ie = law_outputs(times, np.ascontiguousarray(ys), args)
        theta_hat = ys[:, n_state:].reshape(times.shape[0], len(robots), -1)
        return tau, {"theta_hat": theta_hat, "alpha": alpha, "phi_ie": phi_ie[..., None]}

    return CompiledSystem(integrate_segment, args, observe)
