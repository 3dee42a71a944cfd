"""The barrier rows of one robot's filter QP, compiled (the runner builds N of them per tick).

The barriers act on the point p = q + l [cos phi, sin phi] ahead of P0 (Wang, Ames &
Egerstedt, IEEE T-RO 2017; docs/safety.md "The barriers"), whose velocity is
p_dot = T(phi) varpi, T = [[cos phi, -l sin phi], [sin phi, l cos phi]]:

- pair i, j: h_ij = ||p_i - p_j||^2 - D_ij^2, D_ij = R_lo_i + R_lo_j + margin + 2 l;
- obstacle k sensed at its closest boundary point c_k, outward normal n_k = (q_i - c_k) /
  ||q_i - c_k|| (flipped when P0 is inside; a P0 exactly on the boundary takes the
  direction of its point ahead): h_ik = n_k . (p_i - c_k) - (R_lo_i + margin + l).

:func:`velocity_rows` gives level 1's rows in x = [v, w] (h_dot >= -gamma h, half of each
pair's): ``-2 e_ij^T T x <= gamma h_ij / 2`` and ``-n_k^T T x <= gamma h_ik``.
:func:`torque_rows` gives level 2's rows in tau on the nominal eq. (5) of [Do2008]
(p_ddot = A tau + a, A = T G, a = T f(varpi) + T_dot varpi; h_ddot + 2 gamma h_dot +
gamma^2 h >= 0): ``-2 e^T A tau <= 2 e^T a + ||e_dot||^2 + gamma h_dot + gamma^2 h / 2``
and ``-n^T A tau <= n^T a + 2 gamma n^T p_dot + gamma^2 h``. Both return (G (k, 2), h (k,),
the smallest barrier value [m] (pairs ||p_i - p_j|| - D_ij, obstacles h_ik; +inf with no
row), certified) with the pairs' rows first; the numbers of the numpy form they replace to
1e-12 (tests/safety/test_rows.py).
"""

from __future__ import annotations

import numpy as np

from formation_ctrl.jit import jit


@jit
def _geometry(pose, R_lo, heard_pose, heard_R_lo, ob_point, ob_distance, margin, l):
    """e (k, 2) = p_i - p_j, h_pair (k,); n (m, 2), h_obs (m,); the smallest barrier
    value [m]."""
    k, m = heard_pose.shape[0], ob_point.shape[0]
    c, s = np.cos(pose[2]), np.sin(pose[2])
    px, py = pose[0] + l * c, pose[1] + l * s
    e, h_pair = np.empty((k, 2)), np.empty(k)
    value = np.inf
    for j in range(k):
        ex = px - (heard_pose[j, 0] + l * np.cos(heard_pose[j, 2]))
        ey = py - (heard_pose[j, 1] + l * np.sin(heard_pose[j, 2]))
        D = R_lo + heard_R_lo[j] + margin + 2.0 * l
        e[j, 0], e[j, 1] = ex, ey
        h_pair[j] = (ex * ex + ey * ey) - D * D
        value = min(value, np.sqrt(max(h_pair[j] + D * D, 0.0)) - D)
    n, h_obs = np.empty((m, 2)), np.empty(m)
    clearance = R_lo + margin + l
    for o in range(m):
        rx, ry = pose[0] - ob_point[o, 0], pose[1] - ob_point[o, 1]
        if not np.sqrt(rx * rx + ry * ry) > 1e-12:
            rx, ry = px - ob_point[o, 0], py - ob_point[o, 1]
        norm = np.sqrt(rx * rx + ry * ry)
        nx, ny = rx / norm, ry / norm
        if ob_distance[o] < 0.0:
            nx, ny = -nx, -ny
        n[o, 0], n[o, 1] = nx, ny
        h_obs[o] = (nx * (px - ob_point[o, 0]) + ny * (py - ob_point[o, 1])) - clearance
        value = min(value, h_obs[o])
    return e, h_pair, n, h_obs, value


@jit
def velocity_rows(pose, R_lo, heard_pose, heard_R_lo, ob_point, ob_distance, margin, l, gamma):
    """Level 1's (G, h, min_barrier, certified) for robot i at ``pose`` (3,) with safety
    radius ``R_lo`` [m], hearing robots at ``heard_pose`` (k, 3) of radii ``heard_R_lo``
    (k,), sensing obstacles at ``ob_point`` (m, 2) with signed ``ob_distance`` (m,)
    (module docstring)."""
    e, h_pair, n, h_obs, value = _geometry(
        pose, R_lo, heard_pose, heard_R_lo, ob_point, ob_distance, margin, l
    )
    k, m = e.shape[0], n.shape[0]
    c, s = np.cos(pose[2]), np.sin(pose[2])
    T = np.array([[c, -l * s], [s, l * c]])
    G, h = np.empty((k + m, 2)), np.empty(k + m)
    certified = True
    for j in range(k):
        for col in range(2):
            G[j, col] = -(2.0 * e[j, 0] * T[0, col] + 2.0 * e[j, 1] * T[1, col])
        h[j] = 0.5 * gamma * h_pair[j]
        certified = certified and h_pair[j] >= 0.0
    for o in range(m):
        for col in range(2):
            G[k + o, col] = -(n[o, 0] * T[0, col] + n[o, 1] * T[1, col])
        h[k + o] = gamma * h_obs[o]
        certified = certified and h_obs[o] >= 0.0
    return G, h, value, certified


@jit
def torque_rows(
    pose,
    vel,
    R_lo,
    heard_pose,
    heard_vel,
    heard_R_lo,
    ob_point,
    ob_distance,
    margin,
    l,
    gamma,
    r,
    b,
    c_m,
    m11,
    m22,
    D_bar,
):
    """Level 2's (G, h, min_barrier, certified) for robot i at ``pose`` (3,) moving at
    ``vel`` (2,) [v, w], hearing robots at ``heard_pose`` (k, 3) moving at ``heard_vel``
    (k, 2), on the nominal eq. (5) with r, b [m], c_m = c, m11 = m11bar, m22 = m22bar and
    ``D_bar`` (2, 2) (:class:`~formation_ctrl.safety.params.NominalDynamics`)."""
    e, h_pair, n, h_obs, value = _geometry(
        pose, R_lo, heard_pose, heard_R_lo, ob_point, ob_distance, margin, l
    )
    k, m = e.shape[0], n.shape[0]
    c, s = np.cos(pose[2]), np.sin(pose[2])
    v, w = vel[0], vel[1]
    T = np.array([[c, -l * s], [s, l * c]])
    T_dot = w * np.array([[-s, -l * c], [c, -l * s]])
    f = np.array(
        [
            (b * c_m * w * w - D_bar[0, 0] * v - D_bar[0, 1] * w) / m11,
            (-(c_m / b) * w * v - D_bar[1, 0] * v - D_bar[1, 1] * w) / m22,
        ]
    )
    k1, k2 = 0.5 * r / m11, 0.5 * r / (b * m22)
    In = np.array([[k1, k1], [k2, -k2]])
    A = T @ In
    a = T @ f + T_dot @ vel
    p_dot = T @ vel
    G, h = np.empty((k + m, 2)), np.empty(k + m)
    certified = True
    g2 = gamma * gamma
    for j in range(k):
        cj, sj, lw = np.cos(heard_pose[j, 2]), np.sin(heard_pose[j, 2]), l * heard_vel[j, 1]
        edx = p_dot[0] - (cj * heard_vel[j, 0] - sj * lw)
        edy = p_dot[1] - (sj * heard_vel[j, 0] + cj * lw)
        h_dot = 2.0 * (e[j, 0] * edx + e[j, 1] * edy)
        for col in range(2):
            G[j, col] = -(2.0 * e[j, 0] * A[0, col] + 2.0 * e[j, 1] * A[1, col])
        h[j] = (
            2.0 * (e[j, 0] * a[0] + e[j, 1] * a[1])
            + (edx * edx + edy * edy)
            + gamma * h_dot
            + 0.5 * g2 * h_pair[j]
        )
        certified = certified and h_pair[j] >= 0.0 and h_dot + gamma * h_pair[j] >= 0.0
    for o in range(m):
        for col in range(2):
            G[k + o, col] = -(n[o, 0] * A[0, col] + n[o, 1] * A[1, col])
        n_p_dot = n[o, 0] * p_dot[0] + n[o, 1] * p_dot[1]
        h[k + o] = (n[o, 0] * a[0] + n[o, 1] * a[1]) + 2.0 * gamma * n_p_dot + g2 * h_obs[o]
        certified = certified and h_obs[o] >= 0.0 and n_p_dot + gamma * h_obs[o] >= 0.0
    return G, h, value, certified
