"""Recorder -> .rrd -> read_recording round trip on runs whose numbers are known in closed form.

The synthetic run: 4 robots in a column along y (offsets l_i = (0, 4 i), R_lo = 1.8 m, so
neighbours' safety gap is 0.4 m in formation) follow q_od = (u t, 0), phi_od = 0, with
position errors e_i(t) = (a_i, b_i) f(t), f(t) = t exp(-t / tau). Robots 1 and 2 share a_i,
so their distance is 4 + (b_2 - b_1) f(t), smallest at t = tau. Control ticks at 1 kHz,
recorded at 100 Hz.
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np
import pytest
import rerun as rr
from conftest import ROOT
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from rerun.chunk import RrdReader
from synthetic_run import (
    B_COLLIDE,
    B_SAFE,
    NAMES,
    OFFSETS,
    R_HI,
    R_LO,
    RATE_HZ,
    SCENARIO_TEXT,
    TAU,
    N,
    Run,
    U,
    expected_settle_time,
    f,
    lyapunov,
    synthetic_recorder,
    synthetic_ticks,
    tick,
    write_run,
)

from formation_ctrl.recording import Recorder, TickSeries, team_gaps
from formation_ctrl.recording.buffer import SampleBuffer
from formation_ctrl.recording.gaps import close_gaps, covered_gaps
from formation_ctrl.recording.reader import RecordingError, read_recording


@pytest.fixture(scope="module")
def safe_run(tmp_path_factory) -> Run:
    return write_run(tmp_path_factory.mktemp("rec") / "safe.rrd", b=B_SAFE)


@pytest.fixture(scope="module")
def safe_data(safe_run):
    return read_recording(safe_run.path)


def test_samples_are_decimated_to_the_rate_and_keep_the_last_tick(safe_run, safe_data):
    t = safe_data.time
    assert t.size == 1001
    np.testing.assert_allclose(t, np.arange(1001) / RATE_HZ, atol=1e-9)
    assert safe_data.ticks == safe_run.ticks == 10001


def test_every_sample_round_trips(safe_data):
    d = safe_data
    expected = synthetic_ticks(d.time, B_SAFE)
    np.testing.assert_allclose(d.team["lyapunov"][:, 0], lyapunov(d.time), rtol=1e-12)
    np.testing.assert_allclose(d.position_error, [s.position_error for s in expected], rtol=1e-12)
    np.testing.assert_allclose(
        d.team["log10_gap_all"][:, 0], [s.log10_gap_all for s in expected], rtol=1e-12
    )
    np.testing.assert_allclose(d.q_od, [s.ref_q_od for s in expected], rtol=1e-12)
    np.testing.assert_allclose(d.pose[:, :, :2], [s.pose[:, :2] for s in expected], atol=1e-5)


def test_series_round_trip(safe_data):
    d = safe_data
    t = d.time
    k = 200  # t = 2 s
    assert t[k] == pytest.approx(2.0)
    expected = tick(float(t[k]), B_SAFE)
    np.testing.assert_allclose(d.position_error[k], expected.position_error, rtol=1e-12)
    np.testing.assert_allclose(d.heading_error[k], expected.heading_error, rtol=1e-12)
    np.testing.assert_allclose(d.tau[k], expected.tau, rtol=1e-12)
    np.testing.assert_allclose(d.tau_requested[k], expected.tau_requested, rtol=1e-12)
    np.testing.assert_allclose(d.vel[k], expected.vel, rtol=1e-12)
    np.testing.assert_allclose(d.theta_hat[k], expected.controller["theta_hat"], rtol=1e-12)
    np.testing.assert_allclose(d.distances[k], expected.distances, rtol=1e-12)
    np.testing.assert_allclose(d.slip[k], expected.slip, rtol=1e-12)
    np.testing.assert_allclose(
        d.alpha[k], np.column_stack([np.zeros(N), np.full(N, U), np.zeros(N)])
    )
    # x, y travel as float32 in /world/robots; phi is rebuilt from phi_od + heading error
    np.testing.assert_allclose(d.pose[k, :, :2], expected.pose[:, :2], atol=1e-5)
    np.testing.assert_allclose(d.pose[k, :, 2], expected.pose[:, 2], rtol=1e-12)
    np.testing.assert_allclose(d.q_d[k], expected.q_d, atol=1e-5)
    np.testing.assert_allclose(d.q_od[:, 0], U * t, rtol=1e-12)
    assert d.distances[k, 1, 2] == pytest.approx(4.0 - 0.4 * TAU / math.e, rel=1e-12)
    np.testing.assert_array_equal(d.theta_true, np.tile(np.arange(8.0), (N, 1)))


def test_static_metadata_round_trips(safe_data):
    d = safe_data
    assert (d.scenario, d.plant, d.version, d.names) == (
        "synthetic",
        "analytic",
        "0.1.0",
        tuple(NAMES),
    )
    assert d.scenario_text == SCENARIO_TEXT
    np.testing.assert_array_equal(d.R_lo, R_LO)
    np.testing.assert_array_equal(d.R_hi, R_HI)
    np.testing.assert_array_equal(d.offsets, OFFSETS)
    assert d.focus_robot == N - 1
    assert d.extra == {"seed": "7"}
    assert (d.status, d.stop_reason) == ("completed", None)
    assert [(e.kind, e.message) for e in d.events] == [("status", "completed")]


def test_log10_gap_all_at_start_equals_the_product_of_the_gaps(safe_data):
    # at t = 0 the robots sit on their offsets: gaps 0.4 (x3), 4.4 (x2), 8.4
    expected = 3 * math.log10(0.4) + 2 * math.log10(4.4) + math.log10(8.4)
    assert safe_data.team["log10_gap_all"][0, 0] == pytest.approx(expected, rel=1e-12)


def test_team_gaps_by_hand():
    q = np.array([[0.0, 0.0], [3.0, 4.0], [0.0, 3.0]])
    gaps = team_gaps(q, np.array([1.0, 1.0, 1.5]))
    # pairs: (0,1) 5-2 = 3, (0,2) 3-2.5 = 0.5, (1,2) sqrt(10)-2.5
    assert gaps.min_gap == pytest.approx(0.5)
    assert gaps.min_gap_pair == (0, 2)
    assert gaps.log10_gap_all == pytest.approx(math.log10(3 * 0.5 * (math.sqrt(10) - 2.5)))
    assert gaps.negative_gaps == 0
    touching = team_gaps(np.array([[0.0, 0.0], [1.0, 0.0], [9.0, 0.0]]), np.ones(3))
    assert touching.negative_gaps == 1 and math.isnan(touching.log10_gap_all)


@settings(max_examples=60, deadline=None)
@given(
    q=arrays(np.float64, st.tuples(st.integers(2, 6), st.just(2)), elements=st.floats(-20.0, 20.0)),
    radius=st.floats(0.1, 3.0),
    shift=st.tuples(st.floats(-100.0, 100.0), st.floats(-100.0, 100.0)),
)
def test_team_gaps_agree_with_brute_force_and_ignore_translation(q, radius, shift):
    n = q.shape[0]
    r_lo = radius * (1.0 + np.arange(n) / n)
    gaps = team_gaps(q, r_lo)
    pairs = [(i, j) for i in range(n) for j in range(i + 1, n)]
    brute = {p: math.dist(q[p[0]], q[p[1]]) - (r_lo[p[0]] + r_lo[p[1]]) for p in pairs}
    assert gaps.min_gap == pytest.approx(min(brute.values()), abs=1e-12)
    assert brute[gaps.min_gap_pair] == pytest.approx(gaps.min_gap, abs=1e-12)
    assert gaps.negative_gaps == sum(g < 0.0 for g in brute.values())
    if all(g > 1e-3 for g in brute.values()):
        assert gaps.log10_gap_all == pytest.approx(
            math.log10(math.prod(brute.values())), rel=1e-9, abs=1e-9
        )
    elif any(g <= 0.0 for g in brute.values()):
        assert math.isnan(gaps.log10_gap_all)
    moved = team_gaps(q + np.array(shift), r_lo)
    assert moved.min_gap == pytest.approx(gaps.min_gap, abs=1e-9)


@settings(max_examples=80, deadline=None)
@given(
    q=arrays(
        np.float64,
        st.tuples(st.integers(2, 40), st.just(2)),
        elements=st.floats(-10.0, 10.0).map(lambda x: round(x, 1)),
    ),  # ties, duplicates
    r_lo=st.lists(st.sampled_from([0.2, 0.5, 1.5]), min_size=40, max_size=40),
)
def test_close_gaps_equal_team_gaps_bit_for_bit(q, r_lo):
    r_lo = np.array(r_lo[: q.shape[0]])
    dense, close = team_gaps(q, r_lo, with_product=False), close_gaps(q, r_lo)
    assert close.min_gap == dense.min_gap  # exact: the recorded window min must not change
    assert close.min_gap_pair == dense.min_gap_pair
    assert close.negative_gaps == dense.negative_gaps
    pairs = close.distances
    np.testing.assert_array_equal(pairs.distances, dense.distances[pairs.i, pairs.j])
    assert np.all(pairs.i < pairs.j) and math.isnan(close.log10_gap_all)


def test_close_gaps_of_a_spread_team_keep_only_the_nearest_pairs():
    # a 30 x 30 grid, spacing 2 m, R_lo = 0.5 m: every gap >= 1 m, the nearest pairs at 2 m
    xy = np.stack(np.meshgrid(np.arange(30.0), np.arange(30.0)), axis=-1).reshape(-1, 2) * 2.0
    gaps = close_gaps(xy, np.full(900, 0.5))
    assert gaps.min_gap == 1.0 and gaps.min_gap_pair == (0, 1) and gaps.negative_gaps == 0
    assert len(gaps.distances.i) == 2 * 30 * 29  # the grid's edges, not 900 * 899 / 2


def test_a_sample_of_close_pairs_records_the_full_distances():
    q = np.array([[0.0, 0.0], [3.0, 4.0], [0.0, 3.0], [7.0, 1.0]])
    n = q.shape[0]
    z2, z1 = np.zeros((n, 2)), np.zeros(n)
    r_lo = np.full(n, 1.0)
    series = {}
    for name, gaps in (("dense", team_gaps(q, r_lo)), ("close", close_gaps(q, r_lo))):
        series[name] = TickSeries(
            pose=np.column_stack([q, z1]),
            vel=z2,
            tau=z2,
            tau_requested=z2,
            ref_q_od=np.zeros(2),
            ref_phi_od=0.0,
            q_d=q,
            position_error=z2,
            heading_error=z1,
            distances=gaps.distances,
            min_gap=gaps.min_gap,
            log10_gap_all=math.nan,
            negative_gaps=gaps.negative_gaps,
            lyapunov=math.nan,
            saturated=np.zeros(n, dtype=bool),
            slip=z1,
            safety_violations=0,
            contacts=0,
        )
        series[name].check_shapes(n)
    window = (0.0, (0.0, 2.0, 0.0), 0, 0, 0.0, 0.0, 0.0, math.nan, 0)
    rows = {}
    for name, s in series.items():
        buffer = SampleBuffer(n, 1, controller=[], focus=n - 1)
        buffer.append(0.0, s, window)
        rows[name] = buffer.distances[0]
    np.testing.assert_array_equal(rows["close"], rows["dense"])
    assert rows["close"][1, 2] == math.sqrt(10.0) and rows["close"][1, 1] == 0.0


def test_blueprint_is_stored_in_the_file(safe_run):
    reader = RrdReader(safe_run.path)
    (blueprint,) = reader.blueprints()
    names, origins = set(), set()
    for chunk in reader.stream(store=blueprint):
        batch = chunk.to_record_batch()
        for column, found in (
            ("ViewBlueprint:display_name", names),
            ("ViewBlueprint:space_origin", origins),
        ):
            if column in batch.schema.names:
                found.update(v[0] for v in batch.column(column).to_pylist() if v)
    assert {"(a) top view", "(b) torques of robot_03 [N m]", "(e) log10 Gap_all"} <= names
    assert {
        "/world",
        "/metrics/robot_03/tau",
        "/metrics/robot_03/distance",
        "/metrics/team/log10_gap_all",
    } <= origins


def test_file_appears_under_its_name_only_at_close(tmp_path):
    path = tmp_path / "run.rrd"
    rec = Recorder(
        path,
        scenario_name="s",
        scenario_text="",
        version="0",
        plant="p",
        names=NAMES,
        R_lo=R_LO,
        R_hi=R_HI,
        offsets=OFFSETS,
    )
    t = np.arange(150) / 100.0
    for t_k, series in zip(t, synthetic_ticks(t, B_SAFE), strict=True):
        rec.log_tick(float(t_k), series)
    assert not path.exists()
    partial = list(tmp_path.iterdir())
    assert len(partial) == 1 and partial[0].name.endswith(".partial")
    with pytest.raises(RecordingError, match="incomplete recording"):
        read_recording(partial[0])
    rec.close(status="interrupted", reason="KeyboardInterrupt")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.rrd"]
    data = read_recording(path)
    assert (data.status, data.stop_reason, data.time.size) == (
        "interrupted",
        "KeyboardInterrupt",
        150,
    )


def test_context_manager_records_a_failure(tmp_path):
    path = tmp_path / "failed.rrd"
    with (
        pytest.raises(ZeroDivisionError),
        Recorder(
            path,
            scenario_name="s",
            scenario_text="",
            version="0",
            plant="p",
            names=NAMES,
            R_lo=R_LO,
            R_hi=R_HI,
            offsets=OFFSETS,
        ) as rec,
    ):
        rec.log_tick(0.0, tick(0.0, B_SAFE))
        _ = 1 / 0
    data = read_recording(path)
    assert data.status == "failed"
    assert data.stop_reason == "ZeroDivisionError: division by zero"


def test_a_run_closed_before_its_first_tick_says_how_it_ended(tmp_path):
    path = tmp_path / "empty.rrd"
    rec = Recorder(
        path,
        scenario_name="s",
        scenario_text="",
        version="0",
        plant="p",
        names=NAMES,
        R_lo=R_LO,
        R_hi=R_HI,
        offsets=OFFSETS,
    )
    rec.close(status="failed", reason="controller refused the gains")
    with pytest.raises(RecordingError, match=r"no samples \(status failed: controller refused"):
        read_recording(path)


def test_bad_status_and_bad_shapes_are_refused(tmp_path):
    rec = Recorder(
        tmp_path / "x.rrd",
        scenario_name="s",
        scenario_text="",
        version="0",
        plant="p",
        names=NAMES,
        R_lo=R_LO,
        R_hi=R_HI,
        offsets=OFFSETS,
    )
    good = tick(0.0, B_SAFE)
    bad = TickSeries(**{**good.__dict__, "tau": np.zeros((N, 3))})
    with pytest.raises(ValueError, match=r"TickSeries.tau: expected shape \(4, 2\), got \(4, 3\)"):
        rec.log_tick(0.0, bad)
    with pytest.raises(ValueError, match="status must be one of"):
        rec.close(status="done", reason=None)


def _one_line_error(path: Path) -> str:
    with pytest.raises(RecordingError) as info:
        read_recording(path)
    message = str(info.value)
    assert "\n" not in message and str(path) in message
    return message


def test_missing_text_truncated_corrupt_and_foreign_files_are_refused(tmp_path, safe_run):
    assert "no such recording" in _one_line_error(tmp_path / "nope.rrd")
    text = tmp_path / "notes.rrd"
    text.write_text("hello\nworld\n")
    assert "not a readable Rerun recording" in _one_line_error(text)
    blob = safe_run.path.read_bytes()
    truncated = tmp_path / "truncated.rrd"
    truncated.write_bytes(blob[: len(blob) // 2])
    _one_line_error(truncated)
    corrupt = tmp_path / "corrupt.rrd"
    corrupt.write_bytes(b"\xff" * 64 + blob[64:])
    _one_line_error(corrupt)
    foreign = tmp_path / "foreign.rrd"
    rec = rr.RecordingStream("someone_else")
    rec.save(foreign)
    rec.log("/points", rr.Points2D([[0.0, 1.0]]))
    rec.disconnect()
    assert "not a formation_ctrl recording" in _one_line_error(foreign)


def test_logging_cost_per_tick_for_ten_robots(tmp_path):
    """Prints the recorder's cost per control tick, N = 10 at 100 Hz for 10 s (not asserted)."""
    n, rate, duration = 10, 100.0, 10.0
    angle = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    offsets = 8.0 * np.column_stack([np.cos(angle), np.sin(angle)])
    r_lo = np.full(n, 1.8)
    rng = np.random.default_rng(0)
    ticks = []
    for k in range(int(duration * rate)):
        t = k / rate
        q_od = np.array([t, np.sin(t)])
        q = q_od + offsets + 0.1 * rng.standard_normal((n, 2))
        gaps = team_gaps(q, r_lo)
        ticks.append(
            (
                t,
                TickSeries(
                    pose=np.column_stack([q, rng.standard_normal(n)]),
                    vel=rng.standard_normal((n, 2)),
                    tau=rng.standard_normal((n, 2)),
                    tau_requested=rng.standard_normal((n, 2)),
                    ref_q_od=q_od,
                    ref_phi_od=0.1,
                    q_d=q_od + offsets,
                    position_error=q - q_od - offsets,
                    heading_error=rng.standard_normal(n),
                    distances=gaps.distances,
                    min_gap=gaps.min_gap,
                    log10_gap_all=gaps.log10_gap_all,
                    negative_gaps=gaps.negative_gaps,
                    lyapunov=1.0,
                    saturated=rng.random(n) > 0.5,
                    slip=rng.random(n),
                    safety_violations=0,
                    contacts=0,
                    controller={"theta_hat": rng.standard_normal((n, 8))},
                ),
            )
        )
    path = tmp_path / "cost.rrd"
    rec = Recorder(
        path,
        scenario_name="cost",
        scenario_text="",
        version="0",
        plant="p",
        names=[f"robot_{i:02d}" for i in range(n)],
        R_lo=r_lo,
        R_hi=np.full(n, 5.0),
        offsets=offsets,
        rate_hz=rate,
    )
    start = time.perf_counter()
    for t, series in ticks:
        rec.log_tick(t, series)
    rec.close(status="completed", reason=None)
    per_tick = (time.perf_counter() - start) / len(ticks)
    size = path.stat().st_size
    print(
        f"\nrecording N={n} at {rate:g} Hz: {per_tick * 1e6:.1f} us per tick (with close), "
        f"{size / 1e6:.2f} MB per {duration:g} s -> {size / 1e6 * 60 / duration:.1f} MB per 60 s"
    )
    assert read_recording(path).time.size == len(ticks)


@pytest.fixture(scope="module")
def stopped_run(tmp_path_factory) -> Run:
    return write_run(tmp_path_factory.mktemp("rec") / "stopped.rrd", b=B_COLLIDE, t_stop=2.501)


def test_stopped_run_round_trips_status_reason_and_event(stopped_run):
    d = read_recording(stopped_run.path)
    assert (d.status, d.stop_reason) == ("stopped", "safety disc overlap robot_01-robot_02")
    assert [(e.kind, e.message) for e in d.events] == [
        ("stop", "safety disc overlap robot_01-robot_02"),
        ("status", "stopped: safety disc overlap robot_01-robot_02"),
    ]
    assert d.events[0].t == pytest.approx(2.501)
    assert d.time[-1] == pytest.approx(2.501)  # the last tick, off the 100 Hz grid
    assert d.time[-2] == pytest.approx(2.50)


def test_expected_settle_time_is_inside_the_run():
    t_settle = expected_settle_time()
    assert 5.0 < t_settle < 10.0 and 0.5 * f(t_settle) == pytest.approx(0.1)


def test_a_large_team_records_only_the_focus_robots_distances(tmp_path):
    """Above layout.ALL_DISTANCES_MAX robots: the focus robot's row exact, the others nan."""
    n, focus, rate = 60, 7, 10.0
    offsets = 3.0 * np.column_stack([np.arange(n) % 10, np.arange(n) // 10]).astype(float)
    r_lo = np.full(n, 1.0)
    rng = np.random.default_rng(1)
    z2, z1 = np.zeros((n, 2)), np.zeros(n)
    path = tmp_path / "large.rrd"
    rec = Recorder(
        path,
        scenario_name="large",
        scenario_text="",
        version="0",
        plant="p",
        names=[f"robot_{i:02d}" for i in range(n)],
        R_lo=r_lo,
        R_hi=np.full(n, 5.0),
        offsets=offsets,
        rate_hz=rate,
        focus_robot=focus,
    )
    expected = []
    for k in range(6):
        t = k / rate
        q = offsets + 0.2 * rng.standard_normal((n, 2))
        gaps = close_gaps(q, r_lo) if k % 2 else team_gaps(q, r_lo)
        expected.append(np.linalg.norm(q[focus] - q, axis=1))
        rec.log_tick(
            t,
            TickSeries(
                pose=np.column_stack([q, z1]),
                vel=z2,
                tau=z2,
                tau_requested=z2,
                ref_q_od=np.zeros(2),
                ref_phi_od=0.0,
                q_d=offsets,
                position_error=q - offsets,
                heading_error=z1,
                distances=gaps.distances,
                min_gap=gaps.min_gap,
                log10_gap_all=gaps.log10_gap_all,
                negative_gaps=gaps.negative_gaps,
                lyapunov=math.nan,
                saturated=z1 > 0.0,
                slip=z1,
                safety_violations=0,
                contacts=0,
                min_gap_pair=gaps.min_gap_pair,
            ),
        )
    rec.close(status="completed", reason=None)
    data = read_recording(path)
    assert data.distances.shape == (6, n, n)
    np.testing.assert_allclose(data.distances[:, focus], np.array(expected), rtol=1e-12)
    others = [i for i in range(n) if i != focus]
    assert np.all(np.isnan(data.distances[:, others]))


@settings(max_examples=80, deadline=None)
@given(
    q=arrays(
        np.float64,
        st.tuples(st.integers(2, 40), st.just(2)),
        elements=st.floats(-10.0, 10.0).map(lambda x: round(x, 1)),
    ),  # ties, duplicates
    r_lo=st.lists(st.sampled_from([0.2, 0.5, 1.5]), min_size=40, max_size=40),
    covered=st.sampled_from([0.5, 3.0, 6.0, 30.0]),
)
def test_covered_gaps_equal_team_gaps_bit_for_bit_or_decline(q, r_lo, covered):
    """From the pairs closer than ``covered`` (and a few farther ones), covered_gaps gives
    team_gaps' numbers exactly, or None when those pairs cannot prove the min gap."""
    r_lo = np.array(r_lo[: q.shape[0]])
    dense = team_gaps(q, r_lo, with_product=False)
    i, j = np.triu_indices(q.shape[0], k=1)
    d = dense.distances[i, j]
    keep = (d < covered) | (np.arange(i.size) % 3 == 0)  # extra pairs change nothing
    gaps = covered_gaps(q, r_lo, i[keep], j[keep], covered)
    provable = (
        covered >= 2 * r_lo.max()
        and np.any(keep)
        and (np.min(d[keep] - r_lo[i[keep]] - r_lo[j[keep]]) < covered - 2 * r_lo.max())
    )
    if not provable:
        assert gaps is None
        return
    assert (gaps.min_gap, gaps.min_gap_pair) == (dense.min_gap, dense.min_gap_pair)
    assert gaps.negative_gaps == dense.negative_gaps
    np.testing.assert_array_equal(gaps.distances.distances, d[keep])


@settings(max_examples=40, deadline=None)
@given(
    q=arrays(
        np.float64,
        st.tuples(st.integers(2, 30), st.just(2)),
        elements=st.floats(-10.0, 10.0).map(lambda x: round(x, 1)),
    )
)
def test_team_gaps_pair_by_pair_equal_the_dense_ones(q):
    r_lo = np.full(q.shape[0], 0.5)
    dense, pairs = team_gaps(q, r_lo), team_gaps(q, r_lo, dense=False)
    assert (pairs.min_gap, pairs.min_gap_pair) == (dense.min_gap, dense.min_gap_pair)
    assert pairs.negative_gaps == dense.negative_gaps
    assert pairs.log10_gap_all == dense.log10_gap_all or (
        math.isnan(pairs.log10_gap_all) and math.isnan(dense.log10_gap_all)
    )
    c = pairs.distances
    np.testing.assert_array_equal(c.distances, dense.distances[c.i, c.j])
    assert len(c.i) == q.shape[0] * (q.shape[0] - 1) // 2


@pytest.mark.parametrize("trail_length_s", [0.0, 0.5, None])
def test_trail_length_sets_the_trail_drawn(trail_length_s, tmp_path):
    """``record.trail_length``: the trail behind each robot covers that many seconds
    (at 10 points per second; None: the whole run)."""
    from rerun.chunk import RrdReader

    from formation_ctrl.recording import layout

    path = tmp_path / "trail.rrd"
    rec = Recorder(
        path,
        scenario_name="s",
        scenario_text="",
        version="0",
        plant="p",
        names=NAMES,
        R_lo=R_LO,
        R_hi=R_HI,
        offsets=OFFSETS,
        rate_hz=100.0,
        flush_every_s=0.5,
        trail_length_s=trail_length_s,
    )
    t = np.arange(301) / 100.0
    for t_k, series in zip(t, synthetic_ticks(t, B_SAFE), strict=True):
        rec.log_tick(float(t_k), series)
    rec.close(status="completed", reason=None)
    reader = RrdReader(path)
    points = []
    for chunk in reader.store(store=reader.recordings()[0]).stream():
        if chunk.entity_path == f"{layout.TRAILS}/{layout.robot_name(0)}" and not chunk.is_static:
            batch = chunk.to_record_batch()
            points.append(len(batch.column("LineStrips3D:strips")[-1][0]))
    expected = 32 if trail_length_s is None else 2 + round(10 * trail_length_s)  # + the last
    assert points[-1] == expected


def test_a_recording_flushed_several_times_is_compacted_on_close(tmp_path):
    """A 25 s smoke run flushes three times (every 10 s simulated); the published file is
    Rerun's compacted form of it (compacting it again changes nothing) and no warning says
    the compaction failed. The compactor works on private copies: nothing but the
    recording is left in the output folder."""
    import subprocess
    import sys
    import warnings

    from formation_ctrl.cli import main

    out = tmp_path / "run.rrd"
    scenario = ROOT / "scenarios" / "smoke.yaml"
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        assert main(["run", str(scenario), "-o", str(out), "--horizon", "25"]) == 0
    assert not [w for w in caught if "not compacted" in str(w.message)]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.rrd"]

    def chunks(path: Path) -> int:
        stats = subprocess.run(
            [sys.executable, "-m", "rerun_cli", "rrd", "stats", str(path)],
            capture_output=True,
            text=True,
            check=True,
        ).stdout
        line = next(line for line in stats.splitlines() if line.startswith("num_chunks ="))
        return int(line.split("=")[1].replace(" ", ""))

    again = tmp_path / "again.rrd"
    subprocess.run(
        [sys.executable, "-m", "rerun_cli", "rrd", "optimize", str(out), "-o", str(again)],
        capture_output=True,
        check=True,
    )
    assert chunks(out) == chunks(again)


def test_sample_after_is_the_schedule_log_tick_keeps(tmp_path: Path) -> None:
    """``sample_after(t)`` of a sample at ``t`` is the ``next_sample_t`` that logging it
    sets (what the compiled ticks plan their samples by); before any sample it refuses."""
    rec = synthetic_recorder(tmp_path / "schedule.rrd")
    with pytest.raises(RuntimeError, match="no sample recorded yet"):
        rec.sample_after(0.0)
    times = np.arange(0.0, 0.5, 0.002)
    kept = 0
    for t, series in zip(times, synthetic_ticks(times, B_SAFE), strict=True):
        due = rec.due(float(t))
        rec.log_tick(float(t), series)
        if due:
            kept += 1
            assert rec.next_sample_t == rec.sample_after(float(t)) > t
    rec.close(status="completed", reason=None)
    assert kept == round(0.5 * RATE_HZ) and rec.samples == kept + 1  # + the last tick
