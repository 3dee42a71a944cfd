"""The control ticks of a sampled run, recorded samples among them, compiled around
``mj_step`` (:mod:`formation_ctrl.runner.fast_loop` decides when they run and records
what they keep; docs/performance.md).

:func:`segment` runs whole control ticks of an eligible run — read the team state, the
sensing relation (Assumption 1 of [Do2008]), the paper's law (eq. 15-46) by the compiled
stage rows of :mod:`formation_ctrl.control.compiled.stages`, the update options of
:mod:`formation_ctrl.deviations`, the torque limit, and ``dt / timestep`` calls of
libmujoco's ``mj_step`` (:mod:`formation_ctrl.plants.mj_ctypes`) — with the numbers of
the Python tick of :mod:`formation_ctrl.runner.run`, and stops *before* any tick at
which an event could happen, so that the Python tick runs it: a MuJoCo warning in the
last period, a non-finite state or torque, a pair of safety discs overlapping (min gap
< 0) or two robots closer than ``contact_reach`` (their bodies might touch).
"""

from __future__ import annotations

import math

import numpy as np

from formation_ctrl.control.compiled.records import (
    StageOneConstants,
    StageTwoConstants,
    TickInputs,
)
from formation_ctrl.control.compiled.stages import stage_one_rows, stage_two_rows
from formation_ctrl.control.stage_one import PairTerms, StageOne
from formation_ctrl.control.stage_two import StageOneHeard, StageTwo
from formation_ctrl.deviations.adaptation import projected_rate
from formation_ctrl.deviations.torque_limit import clip_torque
from formation_ctrl.jit import jit
from formation_ctrl.plants.compiled import (
    contact_state,
    cos_sin,
    free_heading,
    planar_rates,
    write_heading_coefficients,
)
from formation_ctrl.sensing.pairs import heard_rows, sweep_pairs

KEPT = (
    "pose",
    "vel",
    "omega",
    "body_vel",
    "tau",
    "tau_requested",
    "saturated",
    "theta_hat",
    "alpha",
    "phi_ie",
    "lyapunov_phi_ie",
    "lyapunov_varpi_ie",
)
"""What :func:`segment` keeps of a tick (its ``kept`` arrays, in this order, a row per
kept tick): the state read, the torques applied and requested, the saturated robots, the
estimate used, alpha and phi_ie — what the recorder takes of a sample, or of the last
tick if the run ends right after it — and, at a sample, phi_ie and varpi_ie = [v_ie,
w_ie] of the law on the relation ``|q_ij| < b_ij``: what the Lyapunov function (44)
takes of the law (:meth:`formation_ctrl.runner.observe.Observer.phi_II`)."""

ADAPT_PAPER, ADAPT_OFF, ADAPT_FREEZE, ADAPT_PROJECT = 0, 1, 2, 3
"""The update law as applied (:func:`formation_ctrl.deviations.compose`)."""


@jit
def sensing_relation(q, R_hi, r_search):
    """Assumption 1: ``(index (N, K), count (N,))`` of :func:`formation_ctrl.sensing.who_hears`
    (i hears j != i iff ``hypot(dx, dy) < R_hi_i``, senders ascending, padded with -1, K >= 1)
    and the candidate pairs ``(a, b)``, a < b, within ``r_search``, which hold every pair of
    the relation — the one pair search's compiled face (:mod:`formation_ctrl.sensing.pairs`)."""
    cand_a, cand_b = sweep_pairs(q, r_search)
    index, count = heard_rows(q, R_hi, cand_a, cand_b)
    return index, count, cand_a, cand_b


@jit
def min_gap(q, R_lo, cand_a, cand_b, covered):
    """``(gap, i, j)``: the team's smallest ``||q_ij|| - (R_lo_i + R_lo_j)`` over i < j
    (:func:`formation_ctrl.recording.team_gaps`' formula and tie to the first pair in
    ``np.triu_indices`` order), from the candidate pairs when their smallest gap is below
    ``covered - 2 max R_lo`` (then no other pair can be smaller), else from every pair."""
    best, bi, bj = math.inf, -1, -1
    for p in range(cand_a.shape[0]):
        i, j = cand_a[p], cand_b[p]
        dx, dy = q[i, 0] - q[j, 0], q[i, 1] - q[j, 1]
        g = np.sqrt(dx * dx + dy * dy) - (R_lo[i] + R_lo[j])
        if g < best or (g == best and (i < bi or (i == bi and j < bj))):
            best, bi, bj = g, i, j
    if best < covered - 2.0 * R_lo.max():
        return best, bi, bj
    best, bi, bj = math.inf, -1, -1
    n = q.shape[0]
    for i in range(n):
        for j in range(i + 1, n):
            dx, dy = q[i, 0] - q[j, 0], q[i, 1] - q[j, 1]
            g = np.sqrt(dx * dx + dy * dy) - (R_lo[i] + R_lo[j])
            if g < best:
                best, bi, bj = g, i, j
    return best, bi, bj


@jit
def team_law(pose, vel, offsets, index, refv, law, theta_hat):
    """The paper's law for the team on the relation ``index`` (N, K): the requested
    torques (N, 2), the update rate (N, 8) of eq. (46), ``alpha`` (N, 3) alpha_phi,
    alpha_v (eq. 30), alpha_w (eq. 38), phi_ie (N,) (eq. 15) and varpi_ie (N, 2) [v_ie,
    w_ie] (eq. 15, 34), by the compiled stage rows of
    :mod:`formation_ctrl.control.compiled.stages` — the one place this module calls them.
    ``law``: the tuple of :meth:`formation_ctrl.runner.fast_loop.FastLoop.law_constants`."""
    (k0, psi_kind, p, bump_K, binom, a_ij, b_ij, k, L, Gamma, r, b) = law
    M, K = index.shape
    e = np.empty
    mask = index >= 0
    nq, nphi, nv, nw = np.zeros((M, K, 2)), np.zeros((M, K)), np.zeros((M, K)), np.zeros((M, K))
    na, nb = e((M, K)), e((M, K))
    for i in range(M):
        for s in range(K):
            j = index[i, s]
            jj = j if j >= 0 else 0  # padding: the pair (i, 0), as LawRows looks it up
            na[i, s] = a_ij[0, 0] if a_ij.shape[0] == 1 else a_ij[i, jj]
            nb[i, s] = b_ij[0, 0] if b_ij.shape[0] == 1 else b_ij[i, jj]
            if j >= 0:
                nq[i, s, 0], nq[i, s, 1], nphi[i, s] = pose[j, 0], pose[j, 1], pose[j, 2]
                nv[i, s], nw[i, s] = vel[j, 0], vel[j, 1]
    inputs = TickInputs(pose, vel, offsets, mask, nq, nphi, nv, nw, na, nb, refv)
    pairs = PairTerms(e((M, K, 2)), e((M, K)), e((M, K)), e((M, K)))
    v2 = [e((M, 2)) for _ in range(10)]
    s1 = StageOne(
        pairs,
        v2[0],
        v2[1],
        v2[2],
        v2[3],
        v2[4],
        e(M),
        e(M),
        e(M),
        e(M),
        v2[5],
        e((M, K, 2)),
        e((M, K, 2)),
        v2[6],
        v2[7],
        e(M),
        e(M),
        v2[8],
        v2[9],
    )
    stage_one_rows(StageOneConstants(k0, psi_kind, p, bump_K, binom), inputs, s1)
    alpha_v, alpha_v_dot, c, phi_ie = s1.alpha_v, s1.alpha_v_dot, s1.c, s1.phi_ie
    av_j, avd_j, c_j = np.zeros((M, K)), np.zeros((M, K)), np.zeros((M, K, 2))
    for i in range(M):  # exchange 2: the messages [alpha_v, alpha_v_dot, c] heard
        for s in range(K):
            j = index[i, s]
            if j >= 0:
                av_j[i, s], avd_j[i, s] = alpha_v[j], alpha_v_dot[j]
                c_j[i, s, 0], c_j[i, s, 1] = c[j, 0], c[j, 1]
    n_theta = theta_hat.shape[1]
    s2 = StageTwo(
        e(M), e(M), e(M), e(M), e((M, 2)), e((M, 2, n_theta)), e((M, 2)), e((M, 2)), e((M, n_theta))
    )
    stage_two_rows(
        StageTwoConstants(k0, k, L, Gamma, r, b),
        inputs,
        StageOneHeard(av_j, avd_j, c_j),
        theta_hat,
        s1,
        s2,
    )
    alpha_phi, alpha_w, tau, theta_hat_dot = s1.alpha_phi, s2.alpha_w, s2.tau, s2.theta_hat_dot
    alpha = np.empty((M, 3))
    alpha[:, 0], alpha[:, 1], alpha[:, 2] = alpha_phi, alpha_v, alpha_w
    return tau, theta_hat_dot, alpha, phi_ie, s2.varpi_ie


@jit
def applied_rate(rate, theta_hat, tau, law_limit, mode, freeze, lower, upper, dt):
    """The update rate as :func:`formation_ctrl.deviations.compose` applies it for
    ``mode`` (``ADAPT_*``): off, or anti-windup (``freeze``) then projection, in that
    order; the saturation read from the law's own limit as :class:`LawRows` does."""
    if mode == ADAPT_PAPER:
        return rate
    if mode == ADAPT_OFF:
        return np.zeros_like(rate)
    saturated = clip_torque(tau, law_limit)[1]
    out = rate.copy()
    if freeze:
        for i in range(rate.shape[0]):
            if saturated[i]:
                out[i, :] = 0.0
    if mode == ADAPT_FREEZE:
        return out
    return projected_rate(out, theta_hat, lower, upper, dt)


@jit
def read_state(planar, qpos, qvel, rows, qvel_adr, heading, r, b):
    """The team state as the plant's ``read``: ``(pose, vel, omega, body_vel)``."""
    if planar:
        n = rows.shape[0]
        pose = np.empty((n, 3))
        for i in range(n):
            for d in range(3):
                pose[i, d] = qpos[rows[i, d]]
        phi = pose[:, 2].copy()
        c, s = cos_sin(phi)
        vel, omega, body_vel = planar_rates(qvel, qvel_adr, c, s, r, b)
        return pose, vel, omega, body_vel
    return contact_state(qpos, qvel, rows, heading, *cos_sin(heading), r, b)


@jit
def segment(
    step,
    m_addr,
    d_addr,
    nstep,
    planar,
    qpos,
    qvel,
    ctrl,
    ctrl_adr,
    warnings,
    before,
    rows,
    qvel_adr,
    heading,
    wrap_prm,
    wrap,
    yaw_adr,
    r,
    b,
    R_hi,
    R_lo,
    r_search,
    covered,
    contact_reach,
    lyapunov,
    R_b,
    b_search,
    offsets,
    refs,
    law,
    theta_hat,
    law_limit,
    mode,
    freeze,
    lower,
    upper,
    dt,
    limit,
    slot,
    interval,
    window,
    applied,
    kept,
):
    """Up to ``refs.shape[0]`` control ticks (``refs`` (S, 14): the reference vectors of
    their times, :func:`formation_ctrl.control.compiled.records.ref_vector`); returns the number of
    ticks done. Updates ``theta_hat`` and the contact plant's unwrapped ``heading`` in place;
    ``before`` gets the warning counters from before the last period. ``kept``: the
    arrays of :data:`KEPT`, (P, ...) each: tick s into row ``slot[s]`` when that is >= 0
    (the recorded samples), and the last tick done into row P - 1. ``window`` (W, 7): the
    recorder's window series of the ticks that are not samples, tick s into row
    ``interval[s]`` (-1: a sample, none): min gap, its tick (index into ``refs``) and pair
    i, j, the peaks of |tau| and |tau requested|, the largest slip; ``applied`` (S, nu) or
    (0, nu): the controls of each tick done, if it has rows. With ``lyapunov``, a sample
    also keeps the law's errors on the relation ``hypot(q_ij) < R_b_i`` (``R_b`` (N,) the
    one b_ij, candidates within ``b_search``) for (44)."""
    for s in range(refs.shape[0]):
        pose, vel, omega, body_vel = read_state(planar, qpos, qvel, rows, qvel_adr, heading, r, b)
        if not (np.all(np.isfinite(pose)) and np.all(np.isfinite(vel))):
            return s
        q = np.ascontiguousarray(pose[:, :2])
        index, _, cand_a, cand_b = sensing_relation(q, R_hi, r_search)
        gap, gi, gj = min_gap(q, R_lo, cand_a, cand_b, covered)
        if not gap >= 0.0 or gap + (R_lo[gi] + R_lo[gj]) < contact_reach:
            return s  # an overlap, or robots close enough to touch
        tau_req, rate, alpha, phi_ie, _ = team_law(
            pose, vel, offsets, index, refs[s], law, theta_hat
        )
        tau, saturated = clip_torque(tau_req, limit)
        if not np.all(np.isfinite(tau)):
            return s
        rate = applied_rate(rate, theta_hat, tau_req, law_limit, mode, freeze, lower, upper, dt)
        for p in (slot[s], kept[0].shape[0] - 1):
            if p >= 0:
                kept[0][p], kept[1][p], kept[2][p], kept[3][p] = pose, vel, omega, body_vel
                kept[4][p], kept[5][p], kept[6][p] = tau, tau_req, saturated
                kept[7][p], kept[8][p], kept[9][p] = theta_hat, alpha, phi_ie
        if lyapunov and interval[s] < 0:  # a sample: the law on |q_ij| < b_ij, for (44)
            b_index = heard_rows(q, R_b, *sweep_pairs(q, b_search))[0]
            b_law = team_law(pose, vel, offsets, b_index, refs[s], law, theta_hat)
            kept[10][slot[s]], kept[11][slot[s]] = b_law[3], b_law[4]
        theta_hat += dt * rate
        w = interval[s]
        if w >= 0:
            if gap < window[w, 0]:
                window[w, 0], window[w, 1], window[w, 2], window[w, 3] = gap, s, gi, gj
            window[w, 4] = max(window[w, 4], np.abs(tau).max())
            window[w, 5] = max(window[w, 5], np.abs(tau_req).max())
            for i in range(vel.shape[0]):  # the slip, np.hypot as the observer's
                slip = math.hypot(vel[i, 0] - body_vel[i, 0], body_vel[i, 1])
                window[w, 6] = max(window[w, 6], slip)
        for i in range(ctrl_adr.shape[0]):
            ctrl[ctrl_adr[i, 0]], ctrl[ctrl_adr[i, 1]] = tau[i, 0], tau[i, 1]
        if applied.shape[0]:
            applied[s, :] = ctrl
        before[:] = warnings
        for _ in range(nstep):
            if planar:
                phi = np.empty(yaw_adr.shape[0])
                for i in range(yaw_adr.shape[0]):
                    phi[i] = qpos[yaw_adr[i]]
                c, sn = cos_sin(phi)
                write_heading_coefficients(wrap_prm, wrap, c, sn, r)
            step(m_addr, d_addr)
        if not planar:
            heading[:] = free_heading(heading, qpos, rows[:, 0].copy())
        if np.any(warnings != before):
            return s + 1
    return refs.shape[0]
