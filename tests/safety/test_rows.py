"""The compiled barrier rows (formation_ctrl.safety.rows) give the numbers of the numpy
build they replaced (written out below as it was) to 1e-12, on sampled situations: robots
heard in and beyond the band, obstacles near, touching and around P0, nothing heard."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from formation_ctrl.controllers.base import SensedObstacles
from formation_ctrl.params import PAPER_ROBOT
from formation_ctrl.safety import BarrierParams, NominalDynamics, Situation
from formation_ctrl.safety.filter import torque_qp, velocity_qp

MODEL = NominalDynamics.of(PAPER_ROBOT)


# -- the numpy build of the rows before they were compiled (the reference) --------------


def _point_ahead(pose, l):
    return pose[..., :2] + l * np.stack([np.cos(pose[..., 2]), np.sin(pose[..., 2])], axis=-1)


def _T(phi, l):
    c, s = np.cos(phi), np.sin(phi)
    return np.array([[c, -l * s], [s, l * c]])


def _geometry(s, params):
    l = params.projection_distance
    p_i = _point_ahead(s.pose, l)
    D = s.R_lo + s.heard_R_lo + params.margin + 2.0 * l
    e = p_i[None, :] - _point_ahead(s.heard_pose, l)
    h_pair = np.einsum("ki,ki->k", e, e) - D * D
    point, distance = s.obstacles.point.reshape(-1, 2), s.obstacles.distance
    rel = s.pose[None, :2] - point
    norm = np.linalg.norm(rel, axis=1)
    rel = np.where((norm > 1e-12)[:, None], rel, p_i[None, :] - point)
    n = rel / np.linalg.norm(rel, axis=1, keepdims=True)
    n = np.where((np.asarray(distance) < 0.0)[:, None], -n, n)
    h_obs = np.einsum("ki,ki->k", n, p_i[None, :] - point) - (s.R_lo + params.margin + l)
    values = np.concatenate([np.sqrt(np.maximum(h_pair + D * D, 0.0)) - D, h_obs])
    return h_pair, e, h_obs, n, float(values.min()) if values.size else np.inf


def _velocity_rows(s, params):
    g = params.barrier_gain
    h_pair, e, h_obs, n, value = _geometry(s, params)
    T = _T(s.pose[2], params.projection_distance)
    G = -np.concatenate([2.0 * e, n]) @ T
    h = np.concatenate([0.5 * g * h_pair, g * h_obs])
    return G, h, value, bool(np.all(h_pair >= 0.0) and np.all(h_obs >= 0.0))


def _torque_rows(s, model, params):
    l, g = params.projection_distance, params.barrier_gain
    h_pair, e, h_obs, n, value = _geometry(s, params)
    phi, vel = s.pose[2], s.vel
    T = _T(phi, l)
    T_dot = vel[1] * np.array([[-np.sin(phi), -l * np.cos(phi)], [np.cos(phi), -l * np.sin(phi)]])
    p_dot = T @ vel
    A = T @ model.input_map
    a = T @ model.drift(vel) + T_dot @ vel
    c, si = np.cos(s.heard_pose[:, 2]), np.sin(s.heard_pose[:, 2])
    v, lw = s.heard_vel[:, 0], l * s.heard_vel[:, 1]
    e_dot = p_dot[None, :] - np.column_stack([c * v - si * lw, si * v + c * lw])
    h_dot = 2.0 * np.einsum("ki,ki->k", e, e_dot)
    rhs_pair = 2.0 * e @ a + np.einsum("ki,ki->k", e_dot, e_dot) + g * h_dot + 0.5 * g * g * h_pair
    rhs_obs = n @ a + 2.0 * g * (n @ p_dot) + g * g * h_obs
    certified = bool(
        np.all(h_pair >= 0.0)
        and np.all(h_obs >= 0.0)
        and np.all(h_dot + g * h_pair >= 0.0)
        and np.all(n @ p_dot + g * h_obs >= 0.0)
    )
    return -np.concatenate([2.0 * e, n]) @ A, np.concatenate([rhs_pair, rhs_obs]), value, certified


# -- sampled situations ------------------------------------------------------------------


def _situation(seed: int, heard: int, sensed: int) -> Situation:
    rng = np.random.default_rng(seed)
    pose = np.array([*rng.uniform(-2, 2, 2), rng.uniform(-np.pi, np.pi)])
    heard_pose = np.column_stack(
        [pose[:2] + rng.uniform(-6, 6, (heard, 2)), rng.uniform(-np.pi, np.pi, heard)]
    )
    point = pose[:2] + rng.uniform(-4, 4, (sensed, 2))
    distance = np.linalg.norm(point - pose[:2], axis=1) * rng.choice([-1.0, 1.0], sensed)
    if sensed:
        point[0] = pose[:2]  # P0 on the boundary: the point ahead gives the direction
        distance[0] = 0.0
    return Situation.of(
        pose,
        [rng.uniform(-1, 2.5), rng.uniform(-1.5, 1.5)],
        rng.uniform(0.5, 2.0),
        heard_pose,
        np.column_stack([rng.uniform(-1, 2.5, heard), rng.uniform(-1.5, 1.5, heard)]),
        rng.uniform(0.5, 2.0, heard),
        SensedObstacles(index=np.arange(sensed), point=point, distance=distance),
    )


def _close(compiled, reference):
    G, h, value, certified = reference
    np.testing.assert_allclose(
        compiled.G, G, rtol=1e-12, atol=1e-12 * (1 + np.abs(G).max(initial=0))
    )
    np.testing.assert_allclose(
        compiled.h, h, rtol=1e-12, atol=1e-12 * (1 + np.abs(h).max(initial=0))
    )
    assert compiled.min_barrier == pytest.approx(value, rel=1e-12, abs=1e-12)
    assert compiled.certified == certified


@settings(max_examples=300, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(0, 6), st.integers(0, 4),
       st.floats(0.1, 5.0), st.floats(0.0, 0.5), st.floats(0.05, 0.5))  # fmt: skip
def test_compiled_rows_equal_the_numpy_build(seed, heard, sensed, gain, margin, l):
    s = _situation(seed, heard, sensed)
    params = BarrierParams(barrier_gain=gain, margin=margin, projection_distance=l)
    _close(velocity_qp(s, [1.0, 0.2], params), _velocity_rows(s, params))
    _close(torque_qp(s, [10.0, -5.0], MODEL, 300.0, params), _torque_rows(s, MODEL, params))


def test_nothing_heard_or_sensed_gives_no_row_and_no_barrier():
    s = Situation.of([0.0, 0.0, 0.3], [1.0, 0.0], 1.8)
    for qp in (
        velocity_qp(s, [1.0, 0.0], BarrierParams()),
        torque_qp(s, [1.0, 1.0], MODEL, 300.0, BarrierParams()),
    ):
        assert qp.G.shape == (0, 2) and qp.h.shape == (0,)
        assert qp.min_barrier == np.inf and qp.certified
