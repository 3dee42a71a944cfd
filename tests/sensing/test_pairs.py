"""The one pair search (formation_ctrl.sensing.pairs.close_pairs) against a plain loop over
every pair: radius per team, per robot and per pair, ties at the radius, duplicate
positions, non-finite positions, N = 0, 1, 2, and the dense, cells and KD-tree paths."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from formation_ctrl.sensing import pairs as pair_search
from formation_ctrl.sensing.pairs import DENSE_MAX, close_pairs, largest_radius, nearest


def pairs_by_loop(q: np.ndarray, radius: float | np.ndarray) -> list[tuple[int, int, float]]:
    """Every ``(i, j, distance)``, i < j ascending, with ``hypot(q_i - q_j) < r_ij``: the
    scalar, ``max(r_i, r_j)`` per robot, or ``r[i, j]`` per pair."""
    r = np.asarray(radius, dtype=float)
    found = []
    for i in range(len(q)):
        for j in range(i + 1, len(q)):
            r_ij = r if r.ndim == 0 else (max(r[i], r[j]) if r.ndim == 1 else r[i, j])
            d = float(np.hypot(q[i, 0] - q[j, 0], q[i, 1] - q[j, 1]))
            if d < r_ij:
                found.append((i, j, d))
    return found


def as_list(pairs) -> list[tuple[int, int, float]]:
    return list(zip(pairs.i.tolist(), pairs.j.tolist(), pairs.distance.tolist(), strict=True))


RADII = [0.5, 1.0, 1.5, 2.5]

# coordinates on a 0.5 m lattice: duplicates and pairs exactly at a radius are frequent
lattice = st.integers(-12, 12).map(lambda k: 0.5 * k)


@st.composite
def teams(draw, max_n: int):
    n = draw(st.integers(0, max_n))
    q = draw(arrays(float, (n, 2), elements=lattice))
    kind = draw(st.sampled_from(["team", "robot", "pair"]))
    if kind == "team":
        radius = draw(st.sampled_from(RADII))
    elif kind == "robot":
        radius = draw(arrays(float, (n,), elements=st.sampled_from(RADII)))
    else:
        upper = draw(arrays(float, (n, n), elements=st.sampled_from(RADII)))
        radius = np.triu(upper, 1) + np.triu(upper, 1).T + np.diag(np.full(n, 99.0))
    return q, radius


@settings(max_examples=150, deadline=None)
@given(teams(max_n=DENSE_MAX))
def test_dense_path_equals_the_loop(case):
    q, radius = case
    assert as_list(close_pairs(q, radius)) == pairs_by_loop(q, radius)


@settings(max_examples=40, deadline=None)
@given(teams(max_n=160))
def test_cells_path_equals_the_loop(case):
    q, radius = case
    assert as_list(close_pairs(q, radius)) == pairs_by_loop(q, radius)


@settings(max_examples=40, deadline=None)
@given(teams(max_n=160))
def test_kdtree_path_equals_the_loop(case):
    q, radius = case
    with pytest.MonkeyPatch.context() as patch:  # no grid, as for a team too sparse for one
        patch.setattr(pair_search, "cell_pairs", lambda q, r: None)
        assert as_list(close_pairs(q, radius)) == pairs_by_loop(q, radius)


@pytest.mark.parametrize("n", [0, 1])
def test_no_pairs_below_two_robots(n):
    for radius in (5.0, np.full(n, 5.0), np.full((n, n), 5.0)):
        pairs = close_pairs(np.zeros((n, 2)), radius)
        assert pairs.n == n and pairs.i.size == pairs.j.size == pairs.distance.size == 0
        idx, mask = pairs.rows()
        assert idx.shape == mask.shape == (n, 0)


@pytest.mark.parametrize("n", [2, DENSE_MAX + 30])
def test_a_pair_exactly_at_the_radius_is_out_one_ulp_closer_in(n):
    q = np.column_stack([50.0 * np.arange(n), np.zeros(n)])  # all others far apart
    q[1] = [3.0, 4.0]  # 5 m from robot 0, exactly
    assert close_pairs(q, 5.0).i.size == 0
    q[1] = [np.nextafter(5.0, 0.0), 0.0]
    assert as_list(close_pairs(q, 5.0)) == [(0, 1, np.nextafter(5.0, 0.0))]


@pytest.mark.parametrize("n", [3, DENSE_MAX + 30])
def test_duplicate_positions_are_a_pair_at_distance_zero(n):
    q = np.column_stack([50.0 * np.arange(n), np.zeros(n)])
    q[2] = q[0]
    assert as_list(close_pairs(q, 1.0)) == [(0, 2, 0.0)]


@pytest.mark.parametrize("n", [4, DENSE_MAX + 30])
def test_a_robot_with_a_non_finite_coordinate_is_in_no_pair(n):
    rng = np.random.default_rng(n)
    q = rng.uniform(0.0, 3.0 * np.sqrt(n), (n, 2))
    b = rng.uniform(1.0, 3.0, (n, n))
    b = np.triu(b, 1) + np.triu(b, 1).T
    bad = q.copy()
    bad[1] = [np.nan, 0.0]
    bad[3] = [0.0, np.inf]
    want = [p for p in pairs_by_loop(q, b) if not {p[0], p[1]} & {1, 3}]
    assert as_list(close_pairs(bad, b)) == want
    assert as_list(close_pairs(bad, np.full(n, 2.0))) == [
        p for p in pairs_by_loop(q, 2.0) if not {p[0], p[1]} & {1, 3}
    ]


def test_per_robot_radius_is_either_disc():
    q = np.array([[0.0, 0.0], [4.0, 0.0], [0.0, 9.0]])
    got = close_pairs(q, np.array([5.0, 3.0, 10.0]))
    assert [(i, j) for i, j, _ in as_list(got)] == [(0, 1), (0, 2), (1, 2)]
    got = close_pairs(q, np.array([3.0, 3.0, 10.0]))  # |q_01| = 4 is in neither disc
    assert [(i, j) for i, j, _ in as_list(got)] == [(0, 2), (1, 2)]
    got = close_pairs(q, np.array([4.0, 3.0, 9.0]))  # |q_01| = 4, |q_02| = 9: on the circles
    assert as_list(got) == []


def test_largest_radius_ignores_the_diagonal():
    r = np.array([[100.0, 2.0, 3.0], [2.0, 100.0, 4.0], [3.0, 4.0, 100.0]])
    assert largest_radius(r, 3) == 4.0
    assert largest_radius(np.array([1.0, 7.0, 2.0]), 3) == 7.0
    assert largest_radius(2.5, 3) == 2.5


@settings(max_examples=30, deadline=None)
@given(teams(max_n=120))
def test_rows_are_the_symmetric_relation_ascending(case):
    q, radius = case
    pairs = close_pairs(q, radius)
    idx, mask = pairs.rows()
    n = len(q)
    for r in range(n):
        want = sorted(
            {j for i, j, _ in as_list(pairs) if i == r}
            | {i for i, j, _ in as_list(pairs) if j == r}
        )
        assert idx[r][mask[r]].tolist() == want
        assert not mask[r, len(want) :].any()


def test_nearest_is_each_robots_closest_other():
    rng = np.random.default_rng(5)
    q = rng.uniform(0.0, 10.0, (60, 2))
    distance, index = nearest(q)
    d = np.hypot(q[:, None, 0] - q[None, :, 0], q[:, None, 1] - q[None, :, 1])
    np.fill_diagonal(d, np.inf)
    np.testing.assert_array_equal(index, np.argmin(d, axis=1))
    np.testing.assert_allclose(distance, d.min(axis=1), rtol=1e-15)


@settings(max_examples=120, deadline=None)
@given(
    q=st.integers(2, 60).flatmap(lambda n: arrays(float, (n, 2), elements=lattice)),
    data=st.data(),
)
def test_the_compiled_face_gives_who_hears_rows(q, data):
    """The compiled callers' face (the compiled tick, the compiled closed loop):
    ``heard_rows`` on the candidates of ``dense_pairs`` or of ``sweep_pairs`` is
    ``who_hears`` row for row, senders ascending (a per-robot sensing radius)."""
    from formation_ctrl.sensing import who_hears

    n = len(q)
    R_hi = data.draw(arrays(float, (n,), elements=st.sampled_from(RADII)))
    want = who_hears(q, R_hi)
    a, b, _ = pair_search.dense_pairs(q, R_hi.reshape(1, n), 1)
    swept = pair_search.sweep_pairs(q, float(R_hi.max()) * (1.0 + pair_search.SEARCH_MARGIN))
    for cand_a, cand_b in ((a, b), swept):
        index, count = pair_search.heard_rows(q, R_hi, cand_a, cand_b)
        np.testing.assert_array_equal(count, want.count)
        for i in range(n):
            assert index[i, : count[i]].tolist() == want.of(i).tolist()
        assert np.all(index[np.arange(index.shape[1]) >= count[:, None]] == -1)
