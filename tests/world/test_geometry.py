"""The signed distances of formation_ctrl.world.geometry and the obstacle queries built on
them: zero on the boundary, the closest point on the boundary, the gradient the outward
normal, finite differences of the distance, and the per-obstacle union of primitives."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from formation_ctrl.world import Boxes, Discs, StaticWorld
from formation_ctrl.world.geometry import box_corners, box_distance, disc_distance
from formation_ctrl.world.obstacles import arena_walls, rectangle_of_segment
from formation_ctrl.world.sensing import noisy_obstacles, obstacles_in_disc

coord = st.floats(-20.0, 20.0)
size = st.floats(0.1, 5.0)
angle = st.floats(-4.0, 4.0)
point = st.tuples(coord, coord)


def _box(center, half, yaw):
    return np.array([center], float), np.array([half], float), np.array([yaw], float)


def _on_box_boundary(q, center, half, yaw) -> bool:
    c, s = np.cos(yaw), np.sin(yaw)
    rel = np.asarray(q) - center
    local = np.array([c * rel[0] + s * rel[1], -s * rel[0] + c * rel[1]])
    excess = np.abs(local) - half
    return bool(np.max(excess) < 1e-9 and np.min(np.abs(excess)) < 1e-9)


@settings(max_examples=300)
@given(point, point, st.tuples(size, size), angle)
def test_box_closest_point_is_on_the_boundary_at_the_distance(p, center, half, yaw):
    C, H, Y = _box(center, half, yaw)
    d, c = box_distance(np.array([p]), C, H, Y)
    assert _on_box_boundary(c[0, 0], C[0], H[0], yaw)
    assert abs(abs(d[0, 0]) - np.linalg.norm(np.array(p) - c[0, 0])) < 1e-9
    # the sign says inside / outside
    c_, s_ = np.cos(yaw), np.sin(yaw)
    rel = np.array(p) - C[0]
    local = np.array([c_ * rel[0] + s_ * rel[1], -s_ * rel[0] + c_ * rel[1]])
    assert (d[0, 0] < 0) == bool(np.all(np.abs(local) < H[0]))


def _segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    t = np.clip(np.dot(p - a, b - a) / np.dot(b - a, b - a), 0.0, 1.0)
    return float(np.linalg.norm(p - (a + t * (b - a))))


@settings(max_examples=300)
@given(point, point, st.tuples(size, size), angle)
def test_box_distance_is_the_distance_to_its_four_edges(p, center, half, yaw):
    """Against a second formulation: the nearest of the rectangle's four edges (from its
    corners), negative inside (the compiled rows work in the rectangle's own frame)."""
    C, H, Y = _box(center, half, yaw)
    d, _ = box_distance(np.array([p]), C, H, Y)
    corners = box_corners(C, H, Y)[0]
    q = np.array(p)
    edge = min(_segment_distance(q, corners[k], corners[(k + 1) % 4]) for k in range(4))
    assert abs(abs(d[0, 0]) - edge) < 1e-9


def test_a_point_with_a_nan_coordinate_is_at_a_nan_distance():
    C, H, Y = _box((1.0, 2.0), (1.0, 0.5), 0.3)
    d, _ = box_distance(np.array([[np.nan, 0.0], [0.0, np.nan], [1.0, 2.0]]), C, H, Y)
    assert np.isnan(d[0, 0]) and np.isnan(d[1, 0]) and d[2, 0] == -0.5


@settings(max_examples=200)
@given(point, st.tuples(size, size), angle, st.floats(0.0, 1.0), st.integers(0, 3))
def test_box_distance_is_zero_on_its_boundary(center, half, yaw, u, side):
    corners = box_corners(*_box(center, half, yaw))[0]
    q = corners[side] + u * (corners[(side + 1) % 4] - corners[side])
    d, c = box_distance(q[None], *_box(center, half, yaw))
    assert abs(d[0, 0]) < 1e-9
    assert np.allclose(c[0, 0], q, atol=1e-9)


def _fd_gradient(f, p, h=1e-6):
    p = np.asarray(p, float)
    return np.array([(f(p + h * e) - f(p - h * e)) / (2 * h) for e in np.eye(2)])


@settings(max_examples=300)
@given(point, point, st.tuples(size, size), angle)
def test_box_distance_gradient_is_the_outward_normal(p, center, half, yaw):
    C, H, Y = _box(center, half, yaw)
    p = np.array(p)
    d, c = box_distance(p[None], C, H, Y)
    d = d[0, 0]
    # away from the kinks (the medial axis inside, the boundary itself)
    local = np.abs(np.array([[np.cos(yaw), np.sin(yaw)], [-np.sin(yaw), np.cos(yaw)]]) @ (p - C[0]))
    depth = H[0] - local
    inside_kink = d < 0 and (abs(depth[0] - depth[1]) < 1e-3 or local[np.argmin(depth)] < 1e-3)
    # outside, where the nearest feature turns from a face to a corner (|local_k| = half_k)
    # the distance is C1, not C2: a central difference straddling it errs by ~ h / (4 d)
    outside_seam = d > 0 and np.min(np.abs(depth)) < 1e-3
    if abs(d) < 1e-3 or inside_kink or outside_seam:
        return
    normal = (p - c[0, 0]) / d  # (p - c)/d outside, (c - p)/|d| inside: the outward normal
    grad = _fd_gradient(lambda q: box_distance(q[None], C, H, Y)[0][0, 0], p)
    assert np.allclose(grad, normal, atol=1e-5)
    assert abs(np.linalg.norm(normal) - 1.0) < 1e-9


@settings(max_examples=300)
@given(point, point, size)
def test_disc_distance_properties(p, center, radius):
    p, C, R = np.array(p), np.array([center]), np.array([radius])
    d, c = disc_distance(p[None], C, R)
    assert abs(np.linalg.norm(c[0, 0] - C[0]) - radius) < 1e-9  # on the circle
    assert abs(abs(d[0, 0]) - np.linalg.norm(p - c[0, 0])) < 1e-9
    if abs(d[0, 0]) > 1e-3 and np.linalg.norm(p - C[0]) > 1e-3:
        grad = _fd_gradient(lambda q: disc_distance(q[None], C, R)[0][0, 0], p)
        assert np.allclose(grad, (p - c[0, 0]) / d[0, 0], atol=1e-5)


def test_vectorised_over_points_and_primitives():
    rng = np.random.default_rng(0)
    P = rng.uniform(-10, 10, (7, 2))
    C = rng.uniform(-5, 5, (4, 2))
    H = rng.uniform(0.2, 3, (4, 2))
    Y = rng.uniform(-3, 3, 4)
    d, c = box_distance(P, C, H, Y)
    assert d.shape == (7, 4) and c.shape == (7, 4, 2)
    for i in range(7):
        for m in range(4):
            di, ci = box_distance(P[i : i + 1], C[m : m + 1], H[m : m + 1], Y[m : m + 1])
            assert di[0, 0] == d[i, m] and np.array_equal(ci[0, 0], c[i, m])


def _wall_world() -> StaticWorld:
    """Obstacle 0: an L-shaped wall of two pieces; obstacle 1: a disc."""
    pieces = [
        rectangle_of_segment(np.array(a), np.array(b), 0.4)
        for a, b in (([0.0, 0.0], [10.0, 0.0]), ([10.0, 0.0], [10.0, 10.0]))
    ]
    return StaticWorld(
        names=("wall", "disc"),
        boxes=Boxes(
            center=np.array([p[0] for p in pieces]),
            half=np.array([p[1] for p in pieces]),
            yaw=np.array([p[2] for p in pieces]),
            owner=np.array([0, 0]),
        ),
        discs=Discs(center=np.array([[3.0, 5.0]]), radius=np.array([1.0]), owner=np.array([1])),
    )


def test_an_obstacle_of_several_pieces_is_the_nearest_piece():
    world = _wall_world()
    d, c = world.distances(np.array([[5.0, 2.0], [12.0, 5.0], [3.0, 5.0]]))
    assert np.allclose(d[:, 0], [1.8, 1.8, 4.8])
    assert np.allclose(c[0, 0], [5.0, 0.2]) and np.allclose(c[1, 0], [10.2, 5.0])
    assert np.allclose(d[:, 1], [np.hypot(2, 3) - 1, 9 - 1, -1.0])


def test_clearance_and_touching_use_the_safety_disc():
    world = _wall_world()
    q = np.array([[5.0, 2.0], [5.0, 1.0]])
    assert np.allclose(world.clearance(q, np.array([1.0, 1.0])), [0.8, -0.2])
    assert world.touching(q, np.array([1.0, 1.0])).tolist() == [[1, 0]]
    assert np.all(np.isinf(StaticWorld().clearance(q, np.ones(2))))


def test_arena_walls_have_their_inner_faces_on_the_arena_edge():
    lo, hi = np.array([-3.0, -2.0]), np.array([5.0, 4.0])
    walls = arena_walls(lo, hi)
    world = StaticWorld(
        names=tuple(w[0] for w in walls),
        boxes=Boxes(
            center=np.array([w[1] for w in walls]),
            half=np.array([w[2] for w in walls]),
            yaw=np.zeros(4),
            owner=np.arange(4),
        ),
    )
    d, _ = world.distances(np.array([[0.0, 0.0]]))
    assert np.allclose(d[0], [3.0, 5.0, 2.0, 4.0])


def test_obstacles_in_disc_are_those_whose_boundary_is_inside():
    world = _wall_world()
    q = np.array([[5.0, 2.0], [5.0, 5.0], [30.0, 30.0]])
    sensed = obstacles_in_disc(q, np.array([2.0, 3.0, 5.0]), world)
    assert sensed[0].index.tolist() == [0]  # wall at 1.8, disc at 2.61
    assert sensed[1].index.tolist() == [1]  # wall at 4.8, disc at 1.0
    assert len(sensed[2]) == 0
    assert np.allclose(sensed[0].point, [[5.0, 0.2]]) and np.allclose(sensed[0].distance, [1.8])


def test_obstacle_noise_moves_the_points_and_keeps_distances_consistent():
    world = _wall_world()
    q = np.array([[5.0, 2.0], [5.0, 5.0]])
    sensed = obstacles_in_disc(q, np.array([5.0, 5.0]), world)
    assert noisy_obstacles(sensed, q, 0.0, np.random.default_rng(1)) is sensed
    noisy = noisy_obstacles(sensed, q, 0.05, np.random.default_rng(1))
    again = noisy_obstacles(sensed, q, 0.05, np.random.default_rng(1))
    for i, (s, n, a) in enumerate(zip(sensed, noisy, again, strict=True)):
        assert np.array_equal(n.point, a.point)  # the rng decides, nothing else
        assert np.array_equal(s.index, n.index) and not np.array_equal(s.point, n.point)
        assert np.allclose(n.distance, np.linalg.norm(n.point - q[i], axis=1))


@settings(max_examples=100)
@given(st.integers(0, 2**32 - 1))
def test_each_obstacle_is_its_nearest_primitive_whatever_the_order(seed):
    """Random worlds whose obstacles own several boxes and discs, listed in any order:
    the distance and closest point are those of the obstacle's nearest primitive."""
    rng = np.random.default_rng(seed)
    k = int(rng.integers(1, 5))
    owners = rng.permutation(np.r_[np.arange(k), rng.integers(0, k, int(rng.integers(0, 8)))])
    nb = int(rng.integers(0, len(owners) + 1))  # the first nb primitives are boxes
    world = StaticWorld(
        names=tuple(f"o{i}" for i in range(k)),
        boxes=Boxes(
            center=rng.uniform(-5, 5, (nb, 2)),
            half=rng.uniform(0.2, 2, (nb, 2)),
            yaw=rng.uniform(-3, 3, nb),
            owner=owners[:nb],
        ),
        discs=Discs(
            center=rng.uniform(-5, 5, (len(owners) - nb, 2)),
            radius=rng.uniform(0.2, 2, len(owners) - nb),
            owner=owners[nb:],
        ),
    )
    points = rng.uniform(-8, 8, (6, 2))
    dist, closest = world.distances(points)
    bd, bc = box_distance(points, world.boxes.center, world.boxes.half, world.boxes.yaw)
    dd, dc = disc_distance(points, world.discs.center, world.discs.radius)
    all_d, all_c = np.concatenate([bd, dd], axis=1), np.concatenate([bc, dc], axis=1)
    for o in range(k):
        mine = np.flatnonzero(owners == o)
        best = mine[np.argmin(all_d[:, mine], axis=1)]
        assert np.array_equal(dist[:, o], all_d[np.arange(6), best])
        assert np.array_equal(closest[:, o], all_c[np.arange(6), best])
