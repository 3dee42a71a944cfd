"""Who hears whom (KD-tree vs brute force, strict disc, asymmetry) and the sensing channel."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from formation_ctrl.errors import ConfigError, FormationCtrlError
from formation_ctrl.sensing import Channel, Heard, SensingOptions, gather, select, who_hears
from formation_ctrl.sensing import pairs as pair_search
from formation_ctrl.sensing.cells import cell_pairs


def heard_from_dense(adjacency: np.ndarray) -> Heard:
    """The padded layout of an (N, N) bool "i hears j" adjacency (diagonal ignored)."""
    adjacency = np.array(adjacency, dtype=bool)
    np.fill_diagonal(adjacency, False)
    receiver, sender = np.nonzero(adjacency)
    return Heard.from_links(adjacency.shape[0], receiver, sender)


def heard_by_loop(q: np.ndarray, R: np.ndarray | float) -> Heard:
    """Assumption 1 by a plain loop over every ordered pair: i hears j iff
    ``hypot(q_j - q_i) < R_i``, j != i."""
    n = len(q)
    R = np.broadcast_to(np.asarray(R, dtype=float), (n,))
    adjacency = np.zeros((n, n), dtype=bool)
    for i in range(n):
        for j in range(n):
            d = np.hypot(q[j, 0] - q[i, 0], q[j, 1] - q[i, 1])
            adjacency[i, j] = i != j and d < R[i]
    return heard_from_dense(adjacency)


def spread_team(n: int, per_robot: float, R: float, seed: int) -> np.ndarray:
    """N robots uniform in a square sized so that each has about ``per_robot`` in range."""
    side = np.sqrt(n * np.pi * R**2 / per_robot)
    return np.random.default_rng(seed).uniform(0.0, side, (n, 2))


# --- the relation -------------------------------------------------------------------------

team = st.integers(0, 40).flatmap(
    lambda n: st.tuples(
        # coordinates on a 0.5 m grid: many pairs land exactly on a disc's boundary
        arrays(float, (n, 2), elements=st.integers(-24, 24).map(lambda k: 0.5 * k)),
        arrays(float, (n,), elements=st.sampled_from([1.0, 2.5, 5.0, 7.0])),
    )
)


@settings(max_examples=150, deadline=None)
@given(team)
def test_kdtree_equals_brute_force(case):
    q, R = case
    fast, slow = who_hears(q, R), heard_by_loop(q, R)
    np.testing.assert_array_equal(fast.dense(), slow.dense())
    np.testing.assert_array_equal(fast.index, slow.index)
    np.testing.assert_array_equal(fast.count, slow.count)


@settings(max_examples=50, deadline=None)
@given(
    arrays(float, (25, 2), elements=st.floats(-1e3, 1e3)),
    arrays(float, (25,), elements=st.floats(0.1, 400.0)),
)
def test_kdtree_equals_definition_on_continuous_teams(q, R):
    adjacency = who_hears(q, R).dense()
    for i in range(len(q)):
        for j in range(len(q)):
            d = np.hypot(q[j, 0] - q[i, 0], q[j, 1] - q[i, 1])
            assert adjacency[i, j] == (i != j and d < R[i])


def test_boundary_is_outside_the_disc():
    # 3-4-5: robot 1 sits exactly on robot 0's 5 m circle; robot 2 just inside it
    q = np.array([[0.0, 0.0], [3.0, 4.0], [np.nextafter(5.0, 0.0), 0.0]])
    nb = who_hears(q, 5.0)
    assert nb.dense().tolist() == [
        [False, False, True],
        [False, False, True],  # |q1 - q2| = hypot(2, 4) = 4.47 < 5
        [True, True, False],
    ]


def test_asymmetric_radii():
    q = np.array([[0.0, 0.0], [4.0, 0.0], [0.0, 9.0]])
    nb = who_hears(q, np.array([5.0, 3.0, 10.0]))
    # 0 hears 1 (4 < 5) but 1 does not hear 0 (4 > 3); 2 hears 0 (9 < 10) but not vice versa
    assert nb.dense().tolist() == [
        [False, True, False],
        [False, False, False],
        [True, True, False],  # |q2 - q1| = hypot(4, 9) = 9.85 < 10
    ]
    assert nb.index.tolist() == [[1, -1], [-1, -1], [0, 1]]
    assert nb.count.tolist() == [1, 0, 2]
    assert nb.of(2).tolist() == [0, 1]
    receiver, sender = nb.links()
    assert list(zip(receiver.tolist(), sender.tolist(), strict=True)) == [(0, 1), (2, 0), (2, 1)]


def test_tiny_teams_and_coincident_robots():
    assert who_hears(np.zeros((0, 2)), 5.0).index.shape == (0, 1)
    assert who_hears(np.zeros((1, 2)), 5.0).count.tolist() == [0]
    nb = who_hears(np.zeros((2, 2)), 5.0)  # distance 0 < R: they hear each other
    assert nb.dense().tolist() == [[False, True], [True, False]]


@pytest.mark.parametrize("search", ["cells", "tree"])
def test_pair_search_is_linear_in_spread_teams(monkeypatch, search):
    """The number of candidate pairs whose distance is evaluated grows like N, not N^2
    (a 2000-robot team), by the grid of cells and by the KD-tree (a sparse team's)."""
    evaluated = []

    class CountingTree(pair_search.cKDTree):
        def query_pairs(self, *args, **kwargs):
            pairs = super().query_pairs(*args, **kwargs)
            evaluated.append(len(pairs))
            return pairs

    def counting_cells(q, r):
        if search == "tree":
            return None
        pairs = cell_pairs(q, r)
        evaluated.append(len(pairs[0]))
        return pairs

    monkeypatch.setattr(pair_search, "cKDTree", CountingTree)
    monkeypatch.setattr(pair_search, "cell_pairs", counting_cells)
    for n in (100, 2000):
        nb = who_hears(spread_team(n, per_robot=6.0, R=5.0, seed=n), 5.0)
        assert 4.0 * n < nb.n_links < 8.0 * n
    assert evaluated[0] < 5 * 100 and evaluated[1] < 5 * 2000  # vs N(N-1)/2 = 2e6


@pytest.mark.parametrize(
    ("q", "R", "field"),
    [
        (np.zeros((3, 3)), 5.0, "positions must be an \\(N, 2\\) array"),
        (np.array([[0.0, 0.0], [np.nan, 1.0]]), 5.0, "position of robot 1 is not finite"),
        (np.zeros((2, 2)), np.array([5.0, 0.0]), "R_hi of robot 1 must be positive"),
    ],
)
def test_bad_input_is_a_config_error(q, R, field):
    with pytest.raises(ConfigError, match=field):
        who_hears(q, R)


def test_dense_round_trip_gather_and_select():
    adjacency = np.array([[0, 1, 1], [0, 0, 0], [1, 0, 0]], dtype=bool)
    nb = heard_from_dense(adjacency)
    np.testing.assert_array_equal(nb.dense(), adjacency)
    values = np.array([[10.0, 11.0], [20.0, 21.0], [30.0, 31.0]])
    got = gather(nb, values)
    np.testing.assert_array_equal(got[0], [[20.0, 21.0], [30.0, 31.0]])
    assert (got[1] == 0.0).all()
    np.testing.assert_array_equal(got[2, 0], [10.0, 11.0])
    assert (got[2, 1] == 0.0).all()
    assert np.isnan(gather(nb, values, fill=np.nan)[1]).all()
    assert select(nb, ["a", "b", "c"]) == [["b", "c"], [], ["a"]]


# --- the channel --------------------------------------------------------------------------


def broadcast(n: int, tick: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A broadcast whose values encode robot and tick: pose = (100 j + t, -j, 0.01 t)."""
    j = np.arange(n, dtype=float)
    pose = np.column_stack([100.0 * j + tick, -j, np.full(n, 0.01 * tick)])
    vel = np.column_stack([j, np.full(n, float(tick))])
    offset = np.column_stack([j + 0.5, -j - 0.5])
    return pose, vel, offset


def test_default_channel_is_exact_pass_through():
    q = spread_team(50, 6.0, 5.0, seed=1)
    nb = who_hears(q, 5.0)
    channel = Channel()
    assert channel.options.exact
    for tick in range(3):
        pose, vel, offset = broadcast(50, tick)
        rx = channel.transmit(tick, nb, pose, vel, offset)
        assert rx.heard is nb
        for i in range(50):
            senders, p, v, o = rx.rows(i)
            np.testing.assert_array_equal(p, pose[senders])
            np.testing.assert_array_equal(v, vel[senders])
            np.testing.assert_array_equal(o, offset[senders])


def test_noise_has_the_set_sigma_and_touches_only_pose():
    n = 400
    nb = heard_from_dense(~np.eye(n, dtype=bool))  # everyone hears everyone
    options = SensingOptions(position_noise_sigma=0.05, heading_noise_sigma=0.02, seed=7)
    pose, vel, offset = broadcast(n, 0)
    rx = Channel(options).transmit(0, nb, pose, vel, offset)
    error = (rx.pose - gather(nb, pose))[nb.mask]  # (n (n - 1), 3) ≈ 160 000 draws
    # deterministic (seeded); the sample std of 1.6e5 normals is within 1 % w.p. ~1 - 1e-40
    np.testing.assert_allclose(error.std(axis=0), [0.05, 0.05, 0.02], rtol=0.01)
    np.testing.assert_allclose(error.mean(axis=0), 0.0, atol=3e-4)
    assert abs(np.corrcoef(error[:, 0], error[:, 1])[0, 1]) < 0.01
    np.testing.assert_array_equal(rx.vel, gather(nb, vel))
    np.testing.assert_array_equal(rx.offset, gather(nb, offset))


def test_noise_and_loss_depend_only_on_seed_tick_and_range():
    nb = who_hears(spread_team(60, 6.0, 5.0, seed=2), 5.0)
    options = SensingOptions(position_noise_sigma=0.1, loss_probability=0.3, seed=11)
    a, b = Channel(options), Channel(options)
    for tick in range(4):
        rx_a = a.transmit(tick, nb, *broadcast(60, tick))
        if tick < 2:
            continue  # channel b starts late: tick 2 must not depend on ticks 0-1
        rx_b = b.transmit(tick, nb, *broadcast(60, tick))
        np.testing.assert_array_equal(rx_a.heard.index, rx_b.heard.index)
        np.testing.assert_array_equal(rx_a.pose, rx_b.pose)
    other = Channel(SensingOptions(position_noise_sigma=0.1, loss_probability=0.3, seed=12))
    for tick in range(4):
        rx_c = other.transmit(tick, nb, *broadcast(60, tick))
    assert not np.array_equal(rx_c.heard.index, rx_a.heard.index)


def test_delay_hears_the_broadcast_of_k_ticks_ago():
    n, k = 5, 3
    nb = heard_from_dense(~np.eye(n, dtype=bool))
    channel = Channel(SensingOptions(delay_ticks=k))
    for tick in range(10):
        rx = channel.transmit(tick, nb, *broadcast(n, tick))
        sent = max(tick - k, 0)
        pose, vel, offset = broadcast(n, sent)
        np.testing.assert_array_equal(rx.pose, gather(nb, pose))
        np.testing.assert_array_equal(rx.vel, gather(nb, vel))
        np.testing.assert_array_equal(rx.offset, gather(nb, offset))


def test_loss_rate_and_lost_sender_is_absent():
    n, p = 200, 0.25
    nb = heard_from_dense(~np.eye(n, dtype=bool))
    channel = Channel(SensingOptions(loss_probability=p, seed=3))
    kept = []
    for tick in range(5):
        pose, vel, offset = broadcast(n, tick)
        rx = channel.transmit(tick, nb, pose, vel, offset)
        kept.append(rx.heard.n_links / nb.n_links)
        # what is heard is exact and only from senders in range
        assert (rx.heard.dense() <= nb.dense()).all()
        np.testing.assert_array_equal(rx.pose, gather(rx.heard, pose))
    # 5 x 39 800 Bernoulli draws: deterministic, std of the rate ≈ 0.001
    np.testing.assert_allclose(kept, 1.0 - p, atol=0.01)
    assert len(set(kept)) == 5  # a fresh draw every tick


def test_ticks_must_be_consecutive():
    nb = who_hears(np.zeros((2, 2)), 1.0)
    channel = Channel()
    channel.transmit(4, nb, *broadcast(2, 4))
    with pytest.raises(FormationCtrlError, match="tick 6 follows tick 4"):
        channel.transmit(6, nb, *broadcast(2, 6))


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"position_noise_sigma": -0.1}, "position_noise_sigma"),
        ({"heading_noise_sigma": float("nan")}, "heading_noise_sigma"),
        ({"delay_ticks": -1}, "delay_ticks"),
        ({"delay_ticks": 1.5}, "delay_ticks"),
        ({"loss_probability": 1.0}, "loss_probability"),
        ({"seed": -3}, "seed"),
    ],
)
def test_bad_options_are_config_errors(kwargs, field):
    with pytest.raises(ConfigError, match=f"sensing.{field}"):
        SensingOptions(**kwargs)


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**31 - 1), st.integers(2, 120), st.booleans())
def test_pairs_are_the_unordered_relation_in_triu_order(seed, n, asymmetric):
    """Heard.pairs: each pair in which one robot hears the other, once, i < j,
    ascending, on both sides of the dense/KD-tree switch; the padded layout of the tree
    path (argsort of the packed key) is the brute force's."""
    rng = np.random.default_rng(seed)
    q = rng.uniform(0.0, 20.0, (n, 2)).round(1)  # ties and boundary pairs
    R = rng.choice([1.0, 2.5, 4.0], n) if asymmetric else np.full(n, 2.5)
    fast = who_hears(q, R)
    slow = heard_by_loop(q, R)
    np.testing.assert_array_equal(fast.index, slow.index)
    adjacency = slow.dense()
    i, j = np.nonzero(np.triu(adjacency | adjacency.T, k=1))
    got_i, got_j = fast.pairs
    np.testing.assert_array_equal(got_i, i)
    np.testing.assert_array_equal(got_j, j)


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**31 - 1), st.integers(2, 200), st.sampled_from([0.5, 2.0, 5.0, 50.0]))
def test_cell_pairs_are_exactly_the_pairs_within_r(seed, n, r):
    """The grid search returns each pair a < b with dx^2 + dy^2 <= r^2 once, and no other,
    on teams with duplicates and pairs exactly r apart (coordinates on a lattice of step
    r / 2, exact in binary)."""
    rng = np.random.default_rng(seed)
    m = max(2, int(np.sqrt(n)))  # a lattice of step r / 2, m x m cells of width ~ r
    q = 0.5 * r * rng.integers(-m, m, (n, 2)).astype(float)
    got = cell_pairs(q, r)
    assert got is not None
    a, b = got
    dx = q[None, :, 0] - q[:, None, 0]
    dy = q[None, :, 1] - q[:, None, 1]
    i, j = np.nonzero(np.triu(dx * dx + dy * dy <= r * r, k=1))
    assert np.all(a < b)
    assert sorted(zip(a.tolist(), b.tolist(), strict=True)) == list(
        zip(i.tolist(), j.tolist(), strict=True)
    )


def test_a_sparse_team_falls_back_to_the_tree_and_gives_the_same_relation():
    rng = np.random.default_rng(3)
    q = rng.uniform(0.0, 1.0e4, (200, 2))
    q[:100] = rng.uniform(0.0, 10.0, (100, 2))  # a dense cluster in a wide, empty box
    R = np.full(200, 2.0)
    assert cell_pairs(q, 2.0) is None  # 5000 x 5000 cells for 200 robots
    fast, slow = who_hears(q, R), heard_by_loop(q, R)
    np.testing.assert_array_equal(fast.index, slow.index)
    assert fast.n_links > 50
