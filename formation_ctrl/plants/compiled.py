"""The per-tick arithmetic of the MuJoCo plants compiled with numba: one call instead of a
few dozen small numpy operations (each ~0.5-1 us at N = 10, more than the arithmetic).

Bit for bit the numpy code's results: the same products, sums and quotients in the same
order (IEEE arithmetic is exact to reproduce; no fast-math, no fused multiply-add). The
elementary functions (cos, sin, arctan2) stay with the callers, in numpy, so that they are
numpy's, as before. Every function reads MuJoCo's flat ``qpos``/``qvel`` through index
arrays computed once, and returns new arrays (callers may keep a state across ticks).
"""

from __future__ import annotations

import math

import numpy as np

from formation_ctrl.jit import jit


@jit
def contact_state(
    qpos: np.ndarray,
    qvel: np.ndarray,
    rows: np.ndarray,
    phi: np.ndarray,
    c: np.ndarray,
    s: np.ndarray,
    r: float,
    b: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``(pose (N, 3), vel (N, 2), omega (N, 2), body_vel (N, 3))`` of robots with a free
    joint: P0 and the heading ``phi`` (c, s = its cos, sin), [v, w] by eq. (4) of [Do2008]
    from the wheel speeds, and the chassis' velocity in the heading frame (the yaw rate is
    R[2, :] . w_body from the quaternion). ``rows`` (N, 4): the free joint's qpos and qvel
    address and the qvel address of the right and left wheel."""
    n = rows.shape[0]
    pose, vel = np.empty((n, 3)), np.empty((n, 2))
    omega, body_vel = np.empty((n, 2)), np.empty((n, 3))
    half_r = 0.5 * r
    for i in range(n):
        p, v = rows[i, 0], rows[i, 1]
        pose[i, 0], pose[i, 1], pose[i, 2] = qpos[p], qpos[p + 1], phi[i]
        w, x, y, z = qpos[p + 3], qpos[p + 4], qpos[p + 5], qpos[p + 6]
        o1, o2 = qvel[rows[i, 2]], qvel[rows[i, 3]]
        omega[i, 0], omega[i, 1] = o1, o2
        vel[i, 0] = half_r * (o1 + o2)
        vel[i, 1] = half_r * (o1 - o2) / b
        vx, vy = qvel[v], qvel[v + 1]
        wx, wy, wz = qvel[v + 3], qvel[v + 4], qvel[v + 5]
        body_vel[i, 0] = c[i] * vx + s[i] * vy
        body_vel[i, 1] = c[i] * vy - s[i] * vx
        body_vel[i, 2] = (
            (2.0 * (x * z - w * y)) * wx
            + (2.0 * (y * z + w * x)) * wy
            + (1.0 - 2.0 * (x * x + y * y)) * wz
        )
    return pose, vel, omega, body_vel


@jit
def yaw_arguments(qpos: np.ndarray, qpos_adr: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(2 (w z + x y), 1 - 2 (y^2 + z^2))``, (N,) each: the arctan2 arguments of the
    heading of the body x axis in the floor plane, from the free joints' quaternions."""
    n = qpos_adr.shape[0]
    num, den = np.empty(n), np.empty(n)
    for i in range(n):
        p = qpos_adr[i]
        w, x, y, z = qpos[p + 3], qpos[p + 4], qpos[p + 5], qpos[p + 6]
        num[i] = 2.0 * (w * z + x * y)
        den[i] = 1.0 - 2.0 * (y * y + z * z)
    return num, den


@jit
def cos_sin(phi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(cos phi, sin phi)``, (N,) each, by the C library: the same numbers from Python
    and from every compiled caller (numpy's vector library may differ in the last bit),
    so that the runner's compiled ticks read the state as the plants do."""
    n = phi.shape[0]
    c, s = np.empty(n), np.empty(n)
    for i in range(n):
        c[i], s[i] = math.cos(phi[i]), math.sin(phi[i])
    return c, s


_PI, _TWO_PI = np.pi, 2.0 * np.pi


@jit
def unwrapped(phi: np.ndarray, yaw: np.ndarray) -> np.ndarray:
    """``phi + wrap(yaw - phi)`` (N,), wrap to [-pi, pi) as ``(a + pi) % (2 pi) - pi`` with
    Python's (and numpy's) floored remainder: the heading ``yaw`` in (-pi, pi] made
    continuous against the previous heading ``phi``."""
    out = np.empty(phi.shape[0])
    for i in range(phi.shape[0]):
        out[i] = phi[i] + (((yaw[i] - phi[i]) + _PI) % _TWO_PI - _PI)
    return out


@jit
def free_heading(phi: np.ndarray, qpos: np.ndarray, qpos_adr: np.ndarray) -> np.ndarray:
    """The heading (N,) of the free joints at ``qpos_adr``, made continuous against the
    previous heading ``phi`` (:func:`unwrapped` of the C library's ``atan2`` of
    :func:`yaw_arguments`)."""
    num, den = yaw_arguments(qpos, qpos_adr)
    yaw = np.empty(num.shape[0])
    for i in range(num.shape[0]):
        yaw[i] = math.atan2(num[i], den[i])
    return unwrapped(phi, yaw)


@jit
def planar_rates(
    qvel: np.ndarray, qvel_adr: np.ndarray, c: np.ndarray, s: np.ndarray, r: float, b: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(vel (N, 2), omega (N, 2), body_vel (N, 3))`` of planar robots (slides x, y and
    a yaw hinge at P0, ``qvel_adr`` (N, 3)): [v, w] with v the forward velocity of P0,
    the wheel speeds by eq. (4) of [Do2008], and [forward, lateral, yaw rate]."""
    n = qvel_adr.shape[0]
    vel, omega, body_vel = np.empty((n, 2)), np.empty((n, 2)), np.empty((n, 3))
    for i in range(n):
        vx, vy, wz = qvel[qvel_adr[i, 0]], qvel[qvel_adr[i, 1]], qvel[qvel_adr[i, 2]]
        forward = c[i] * vx + s[i] * vy
        vel[i, 0], vel[i, 1] = forward, wz
        omega[i, 0] = (forward + b * wz) / r
        omega[i, 1] = (forward - b * wz) / r
        body_vel[i, 0], body_vel[i, 1], body_vel[i, 2] = forward, c[i] * vy - s[i] * vx, wz
    return vel, omega, body_vel


@jit
def write_heading_coefficients(
    wrap_prm: np.ndarray, wrap: np.ndarray, c: np.ndarray, s: np.ndarray, r: float
) -> None:
    """Into ``wrap_prm`` at ``wrap`` (N, 6): cos phi / r, sin phi / r (right and left wheel
    tendons, eq. 4 of [Do2008]) and -sin phi, cos phi (lateral tendon)."""
    for i in range(wrap.shape[0]):
        cr, sr = c[i] / r, s[i] / r
        wrap_prm[wrap[i, 0]], wrap_prm[wrap[i, 1]] = cr, sr
        wrap_prm[wrap[i, 2]], wrap_prm[wrap[i, 3]] = cr, sr
        wrap_prm[wrap[i, 4]], wrap_prm[wrap[i, 5]] = -s[i], c[i]


@jit
def touching_pairs(geom_robot: np.ndarray, geom: np.ndarray, n: int) -> np.ndarray:
    """(K, 2) robot index pairs (i < j), sorted, each once, of the contacts ``geom``
    (ncon, 2) between geoms of two different robots (``geom_robot``: robot of each geom,
    -1 for the world's)."""
    codes = np.empty(geom.shape[0], dtype=np.int64)
    k = 0
    for m in range(geom.shape[0]):
        a, b = geom_robot[geom[m, 0]], geom_robot[geom[m, 1]]
        if a >= 0 and b >= 0 and a != b:
            codes[k] = min(a, b) * n + max(a, b)
            k += 1
    # sorted and each once, as np.unique gives them: an insertion sort of the few touching
    # pairs compiles in well under a second, np.unique's sort took ≈ 10 s on a first run
    u = 0
    for m in range(k):
        c = codes[m]
        at = u
        while at > 0 and codes[at - 1] > c:
            at -= 1
        if at > 0 and codes[at - 1] == c:
            continue
        for s in range(u, at, -1):
            codes[s] = codes[s - 1]
        codes[at] = c
        u += 1
    out = np.empty((u, 2), dtype=np.int64)
    for m in range(u):
        out[m, 0], out[m, 1] = codes[m] // n, codes[m] % n
    return out


@jit
def team_vector_field(
    state: np.ndarray,
    tau: np.ndarray,
    r: np.ndarray,
    b: np.ndarray,
    c: np.ndarray,
    m11bar: np.ndarray,
    m22bar: np.ndarray,
    D_bar: np.ndarray,
) -> np.ndarray:
    """Eq. (5)-(6) of [Do2008] compiled: :func:`formation_ctrl.plants.ideal.vector_field`
    of the team state (N, 5) under the torques (N, 2), the coefficients as
    :class:`formation_ctrl.plants.ideal.TeamDynamics` holds them, with the same products
    and sums in the same order (the cos, sin are libm's, numpy's may differ in the last
    bit). Returns a new (N, 5) array, the right-hand side of a compiled integrator."""
    n = state.shape[0]
    out = np.empty((n, 5))
    for i in range(n):
        phi, v, w = state[i, 2], state[i, 3], state[i, 4]
        h0, h1 = 0.5 * r[i] * tau[i, 0], 0.5 * r[i] * tau[i, 1]  # Bbar tau, eq. (6)
        out[i, 0] = v * np.cos(phi)
        out[i, 1] = v * np.sin(phi)
        out[i, 2] = w
        out[i, 3] = (
            b[i] * c[i] * w * w - D_bar[i, 0, 0] * v - D_bar[i, 0, 1] * w + h0 + h1
        ) / m11bar[i]
        out[i, 4] = (
            -(c[i] / b[i]) * w * v - D_bar[i, 1, 0] * v - D_bar[i, 1, 1] * w + (h0 - h1) / b[i]
        ) / m22bar[i]
    return out
