"""The barrier functions of the filter, on the point ahead of the axle (docs/safety.md).

A unicycle's P0 cannot move sideways, so barriers on P0 itself have no relative degree in
w. As in Wang, Ames & Egerstedt (IEEE T-RO 2017) and the Robotarium, the filter works on the
point p = q + l [cos phi, sin phi], ``projection_distance`` l ahead of P0, whose velocity
p_dot = T(phi) varpi, T = [[cos phi, -l sin phi], [sin phi, l cos phi]], is any vector of
the plane (T is invertible for l > 0).

- pair i, j: h_ij = ||p_i - p_j||^2 - D_ij^2 with D_ij = R_lo_i + R_lo_j + margin + 2 l
  (||q_i - q_j|| >= ||p_i - p_j|| - 2 l, so h_ij >= 0 keeps the safety discs ``margin``
  apart);
- obstacle k, sensed at its closest boundary point c_k with outward normal n_k =
  (q_i - c_k) / ||q_i - c_k||: h_ik = n_k . (p_i - c_k) - (R_lo_i + margin + l). A
  primitive is convex, so it lies behind the tangent line at c_k: h_ik >= 0 keeps the
  distance from P0 to it at least R_lo_i + margin. c_k and n_k are taken afresh every tick.
"""

from __future__ import annotations

import numpy as np


def point_ahead(pose: np.ndarray, l: float) -> np.ndarray:
    """p (..., 2) [m]: the point ``l`` ahead of P0 of ``pose`` (..., 3) [x, y, phi]."""
    heading = np.empty((*pose.shape[:-1], 2))
    heading[..., 0], heading[..., 1] = np.cos(pose[..., 2]), np.sin(pose[..., 2])
    return pose[..., :2] + l * heading


def point_velocity(pose: np.ndarray, vel: np.ndarray, l: float) -> np.ndarray:
    """p_dot (k, 2) = T(phi) varpi of ``pose`` (k, 3) moving at ``vel`` (k, 2) [v, w]."""
    c, s = np.cos(pose[:, 2]), np.sin(pose[:, 2])
    v, lw = vel[:, 0], l * vel[:, 1]
    return np.column_stack([c * v - s * lw, s * v + c * lw])


def velocity_map(phi: float, l: float) -> np.ndarray:
    """T(phi) (2, 2): p_dot = T varpi, varpi = [v, w]."""
    c, s = np.cos(phi), np.sin(phi)
    return np.array([[c, -l * s], [s, l * c]])


def velocity_map_rate(phi: float, w: float, l: float) -> np.ndarray:
    """dT/dt = w dT/dphi (2, 2)."""
    c, s = np.cos(phi), np.sin(phi)
    return w * np.array([[-s, -l * c], [c, -l * s]])


def pair_barriers(p_i: np.ndarray, p_j: np.ndarray, D: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """h_ij (k,) and e_ij = p_i - p_j (k, 2) for the k heard robots at ``p_j`` (k, 2)."""
    e = p_i[None, :] - p_j
    return np.einsum("ki,ki->k", e, e) - D * D, e


def obstacle_barriers(
    q_i: np.ndarray, p_i: np.ndarray, point: np.ndarray, distance: np.ndarray, clearance: float
) -> tuple[np.ndarray, np.ndarray]:
    """h_ik (k,) and the outward normals n_k (k, 2) for obstacles sensed at ``point``
    (k, 2), signed ``distance`` (k,) from P0 at ``q_i`` (2,) (negative: P0 inside, the
    normal then points from P0 to the boundary); ``clearance`` = R_lo_i + margin + l. A
    P0 exactly on the boundary (no direction) takes the direction of its point ahead."""
    rel = q_i[None, :] - point
    norm = np.linalg.norm(rel, axis=1)
    rel = np.where((norm > 1e-12)[:, None], rel, p_i[None, :] - point)
    n = rel / np.linalg.norm(rel, axis=1, keepdims=True)
    n = np.where((np.asarray(distance) < 0.0)[:, None], -n, n)
    return np.einsum("ki,ki->k", n, p_i[None, :] - point) - clearance, n
