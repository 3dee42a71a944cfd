"""The per-tick shortcuts of the observer and the fault monitor change nothing: the
unrecorded ticks' gaps (dense up to 100 robots, KD-tree above) are team_gaps' numbers,
and the monitor, which skips its searches on quiet ticks, logs and counts the same
episodes as the full search at every tick."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from formation_ctrl.params import PAPER_ROBOT
from formation_ctrl.plants.base import TeamState
from formation_ctrl.recording.gaps import distance_matrix, team_gaps
from formation_ctrl.reference import Sinusoid
from formation_ctrl.runner.controllers import TeamTick
from formation_ctrl.runner.events import FaultMonitor, violating_pairs
from formation_ctrl.runner.observe import Observer
from formation_ctrl.scenario.schema import Faults


class _Events:
    """A recorder that only keeps the events logged to it."""

    def __init__(self) -> None:
        self.events: list[tuple[float, str, str]] = []

    def log_event(self, t: float, kind: str, message: str) -> None:
        self.events.append((t, kind, message))


def _full_search(monitor: FaultMonitor, q: np.ndarray, R_lo: np.ndarray, t: float) -> None:
    """FaultMonitor.gaps / contacts as they were before the quiet-tick shortcut: the pair
    search at every tick."""
    gaps = team_gaps(q, R_lo)
    monitor.episodes(
        "safety_violation",
        violating_pairs(gaps.distances, R_lo),
        t,
        0,
        "safety-disc violation",
        f" (min gap {gaps.min_gap:.4g} m)",
    )


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**31 - 1), st.integers(2, 12), st.floats(0.0, 0.6))
def test_monitor_counts_and_logs_what_the_full_search_does(seed, n, overlap_rate) -> None:
    """Over a run of snapshots where pairs enter and leave violation, the monitor with its
    shortcut logs the same events and counts the same episodes as the search at every
    tick; contacts and MuJoCo warnings likewise."""
    rng = np.random.default_rng(seed)
    R_lo = rng.uniform(0.3, 1.0, n)
    fast_rec, full_rec = _Events(), _Events()
    faults = Faults(safety_violation="record", contact="record", instability="record")
    names = [f"r{i}" for i in range(n)]
    fast, full = FaultMonitor(faults, fast_rec, names), FaultMonitor(faults, full_rec, names)
    base = 4.0 * np.column_stack([np.arange(n), np.zeros(n)])
    for k in range(30):
        q = base + rng.normal(0.0, 0.2, (n, 2))
        if rng.random() < overlap_rate:  # push a random pair into overlap
            i, j = rng.choice(n, size=2, replace=False)
            q[j] = q[i] + rng.uniform(0.0, R_lo[i] + R_lo[j]) * np.array([1.0, 0.0])
        t = 0.01 * k
        gaps = team_gaps(q, R_lo)
        fast.gaps(gaps.distances, R_lo, gaps.min_gap, t, 0)
        _full_search(full, q, R_lo, t)
        contacts = np.array([[0, 1]]) if rng.random() < overlap_rate else np.zeros((0, 2), int)
        warnings = ["Nan, Inf or huge value in QACC"] if rng.random() < overlap_rate else []
        fast.contacts(contacts, t, 0)
        fast.warnings(warnings, t, 0, reset=False)
        full.episodes("contact", {(0, 1)} if len(contacts) else set(), t, 0, "robot-robot contact")
        full.episodes("instability", set(warnings), t, 0, "MuJoCo warning")
    assert fast_rec.events == full_rec.events
    assert fast.counts == full.counts


def _observer_case(n: int, seed: int):
    rng = np.random.default_rng(seed)
    columns = int(np.ceil(np.sqrt(n)))
    q = 3.0 * np.column_stack([np.arange(n) % columns, np.arange(n) // columns])
    q = q + rng.normal(0.0, 0.6, (n, 2))  # some pairs overlap (R_lo = 1.2)
    pose = np.column_stack([q, rng.uniform(-np.pi, np.pi, n)])
    vel = np.column_stack([rng.uniform(0.5, 2.0, n), rng.uniform(-1.0, 1.0, n)])
    state = TeamState(t=0.0, pose=pose, vel=vel, omega=np.zeros((n, 2)), body_vel=vel.copy())
    R_lo = np.full(n, 1.2)
    observer = Observer((PAPER_ROBOT,) * n, q.copy(), R_lo, None)
    tick = TeamTick(
        tau=np.zeros((n, 2)),
        tau_requested=np.zeros((n, 2)),
        saturated=np.zeros(n, bool),
        series={"theta_hat": np.tile(PAPER_ROBOT.Theta, (n, 1))},
    )
    return observer, state, tick, R_lo


@pytest.mark.parametrize("n", [10, 100, 101, 300])
@pytest.mark.parametrize("seed", [0, 1])
def test_unrecorded_tick_gaps_are_team_gaps(n: int, seed: int) -> None:
    """On both sides of the dense/KD-tree switch (100 robots) an unrecorded tick carries
    team_gaps' min gap, its pair, the negative-gap count and the violating pairs."""
    observer, state, tick, R_lo = _observer_case(n, seed)
    series = observer.series(
        state, tick, Sinusoid().sample(0.0), 0, with_lyapunov=False, gap_all=False
    )
    full = team_gaps(state.pose[:, :2], R_lo)
    assert full.negative_gaps > 0  # the case has overlapping pairs
    assert series.min_gap == full.min_gap
    assert series.min_gap_pair == full.min_gap_pair
    assert series.negative_gaps == full.negative_gaps
    assert np.isnan(series.log10_gap_all)
    assert violating_pairs(series.distances, R_lo) == violating_pairs(full.distances, R_lo)


@pytest.mark.parametrize("n", [101, 300])
@pytest.mark.parametrize("R_hi", [3.0, 6.0])
def test_unrecorded_tick_gaps_from_the_sensing_pairs_are_team_gaps(n: int, R_hi: float) -> None:
    """With the tick's sensing relation the observer takes the gaps from its pairs (no
    search of its own): team_gaps' numbers, bit for bit. R_hi = 3 m leaves pairs of the
    jittered 3 m grid out of the relation, R_hi = 6 m holds all close pairs."""
    from formation_ctrl.sensing import who_hears

    observer, state, tick, R_lo = _observer_case(n, 0)
    observer = Observer((PAPER_ROBOT,) * n, observer.offsets, R_lo, None, R_hi=np.full(n, R_hi))
    in_range = who_hears(state.pose[:, :2], np.full(n, R_hi))
    series = observer.series(
        state,
        tick,
        Sinusoid().sample(0.0),
        0,
        with_lyapunov=False,
        gap_all=False,
        in_range=in_range,
    )
    full = team_gaps(state.pose[:, :2], R_lo)
    assert (series.min_gap, series.min_gap_pair) == (full.min_gap, full.min_gap_pair)
    assert series.negative_gaps == full.negative_gaps > 0
    assert violating_pairs(series.distances, R_lo) == violating_pairs(full.distances, R_lo)
    np.testing.assert_array_equal(series.distances.i, in_range.pairs[0])  # no search made


def test_sensing_pairs_need_an_observer_that_knows_R_hi() -> None:
    from formation_ctrl.sensing import who_hears

    observer, state, tick, _ = _observer_case(101, 0)
    with pytest.raises(ValueError, match="R_hi"):
        observer.series(
            state,
            tick,
            Sinusoid().sample(0.0),
            0,
            with_lyapunov=False,
            gap_all=False,
            in_range=who_hears(state.pose[:, :2], 6.0),
        )


@pytest.mark.parametrize("n", [101, 300])
def test_recorded_tick_gaps_of_a_large_team_are_team_gaps(n: int) -> None:
    """A recorded tick above 100 robots forms its gaps pair by pair (no (N, N) matrix):
    the same min gap, pair, count, Gap_all and violating pairs as the dense team_gaps."""
    observer, state, tick, R_lo = _observer_case(n, 1)
    state.pose[:, :2] += 10.0 * np.arange(n)[:, None]  # spread: every gap > 0, Gap_all finite
    series = observer.series(state, tick, Sinusoid().sample(0.0), 0, with_lyapunov=False)
    full = team_gaps(state.pose[:, :2], R_lo)
    assert (series.min_gap, series.min_gap_pair) == (full.min_gap, full.min_gap_pair)
    assert series.log10_gap_all == full.log10_gap_all and np.isfinite(full.log10_gap_all)
    assert series.negative_gaps == full.negative_gaps
    assert violating_pairs(series.distances, R_lo) == violating_pairs(full.distances, R_lo)


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**31 - 1), st.integers(2, 40), st.sampled_from(["finite", "nan", "inf"]))
def test_dense_team_gaps_are_the_numpy_forms(seed: int, n: int, fault: str) -> None:
    """team_gaps' compiled dense path = distance_matrix, argmin and count_nonzero of the
    pair gaps, bit for bit (a non-finite position: NaN distances, the first NaN's pair),
    on a strided (N, 2) view of poses with ties and overlaps; and the same numbers as
    the pair-by-pair (dense=False) path."""
    rng = np.random.default_rng(seed)
    pose = np.round(rng.uniform(0.0, 0.6 * np.sqrt(n), (n, 3)), 1)  # rounded: exact ties
    if fault != "finite":
        pose[rng.integers(n), rng.integers(2)] = np.nan if fault == "nan" else -np.inf
    q = pose[:, :2]
    R_lo = rng.choice([0.1, 0.2, 0.3], n)
    gaps = team_gaps(q, R_lo)
    with np.errstate(invalid="ignore"):  # inf - inf on the faulty robot's entries
        expected = distance_matrix(q)
        sparse = team_gaps(q, R_lo, dense=False)
    np.testing.assert_array_equal(gaps.distances, expected)
    iu, ju = np.triu_indices(n, k=1)
    pair_gaps = expected[iu, ju] - (R_lo[iu] + R_lo[ju])
    k = int(np.argmin(pair_gaps))
    np.testing.assert_array_equal(gaps.min_gap, pair_gaps[k])
    assert gaps.min_gap_pair == (int(iu[k]), int(ju[k]))
    assert gaps.negative_gaps == int(np.count_nonzero(pair_gaps < 0.0))
    np.testing.assert_array_equal(sparse.distances.distances, expected[iu, ju])
    assert (sparse.min_gap_pair, sparse.negative_gaps) == (gaps.min_gap_pair, gaps.negative_gaps)
    np.testing.assert_array_equal(sparse.log10_gap_all, gaps.log10_gap_all)
