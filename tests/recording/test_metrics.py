"""``summarize`` / ``inspect`` / ``plot`` on the synthetic runs of test_recording, whose
summary numbers are known in closed form (see that module's docstring)."""

from __future__ import annotations

import argparse
import dataclasses
import json
import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from synthetic_run import (
    B_COLLIDE,
    B_SAFE,
    CONTROL_HZ,
    NAMES,
    OFFSETS,
    R_HI,
    R_LO,
    SPIKE_NM,
    TAU,
    TAU_LIMIT,
    N,
    expected_settle_time,
    f,
    gap_12,
    synthetic_ticks,
    write_run,
)

from formation_ctrl.cli.inspect import add_inspect_command
from formation_ctrl.cli.plot import add_plot_command
from formation_ctrl.errors import ConfigError
from formation_ctrl.recording import Recorder
from formation_ctrl.recording.metrics import (
    SUMMARY_KEYS,
    format_summary,
    settle_time,
    summarize,
    wrap_to_pi,
)
from formation_ctrl.recording.plot import plot_fig4
from formation_ctrl.recording.reader import RecordingError, read_recording


@pytest.fixture(scope="module")
def safe(tmp_path_factory):
    run = write_run(tmp_path_factory.mktemp("inspect") / "safe.rrd", b=B_SAFE)
    return run, read_recording(run.path)


@pytest.fixture(scope="module")
def stopped(tmp_path_factory):
    run = write_run(tmp_path_factory.mktemp("inspect") / "stopped.rrd", b=B_COLLIDE, t_stop=2.501)
    return run, read_recording(run.path)


def test_summary_of_a_safe_run_matches_the_closed_form(safe):
    _, data = safe
    s = summarize(data)
    assert tuple(s) == SUMMARY_KEYS
    assert (s["scenario"], s["robots"], s["plant"]) == ("synthetic", 4, "analytic")
    assert (s["status"], s["stop_reason"]) == ("completed", None)
    assert s["duration_s"] == pytest.approx(10.0)
    # robots 1, 2 are closest at t = tau: gap 0.4 - 0.4 tau / e
    assert s["min_gap_m"] == pytest.approx(0.4 - 0.4 * TAU / math.e, abs=1e-12)
    assert s["min_gap_m"] == pytest.approx(gap_12(TAU, B_SAFE), abs=1e-12)
    assert s["min_gap_pair"] == ["robot_01", "robot_02"]
    assert s["min_gap_time_s"] == pytest.approx(TAU, abs=1e-12)
    assert (s["safety_violations"], s["contacts"]) == (0, 0)
    t_settle = expected_settle_time()
    assert t_settle <= s["settle_time_s"] <= t_settle + 0.01 + 1e-9
    assert s["final_position_error_m"] == pytest.approx(0.5 * f(10.0), rel=1e-12)
    # robot 1 ends 2 pi - 0.05 + 0.5 e^-5 from phi_od: wrapped, that is the largest
    assert s["final_heading_error_rad"] == pytest.approx(0.05 - 0.5 * math.exp(-5.0), rel=1e-9)
    assert s["peak_torque_nm"] == TAU_LIMIT
    assert s["peak_requested_torque_nm"] == SPIKE_NM  # at t = 5 ms, between two samples
    # robot i saturates while 1000 (i + 1) e^(-t / 0.1) > 250, on the 100 Hz sample grid
    saturated = sum(math.ceil(10.0 * math.log(4.0 * (i + 1))) for i in range(4))
    assert s["saturated_fraction"] == pytest.approx(saturated / (1001 * 4), rel=1e-12)
    assert s["max_wheel_slip_mps"] == pytest.approx(0.04, rel=1e-6)
    # phi_II = 10 e^-t + 0.5 [t >= 5]: the step between samples 4.99 and 5.00
    rise = 0.5 + 10.0 * (math.exp(-5.0) - math.exp(-4.99))
    assert s["lyapunov_max_increase"] == pytest.approx(rise, rel=1e-9)


def test_summary_of_a_stopped_collision_run(stopped):
    _, data = stopped
    s = summarize(data)
    ticks = np.arange(round(2.501 * CONTROL_HZ) + 1) / CONTROL_HZ
    gaps = gap_12(ticks, B_COLLIDE)
    assert (s["status"], s["stop_reason"]) == ("stopped", "safety disc overlap robot_01-robot_02")
    assert s["duration_s"] == pytest.approx(2.501)
    assert s["min_gap_m"] == pytest.approx(0.4 - 0.6 * TAU / math.e, abs=1e-12)
    assert s["min_gap_m"] < 0.0
    assert s["min_gap_pair"] == ["robot_01", "robot_02"]
    assert s["min_gap_time_s"] == pytest.approx(TAU, abs=1e-12)
    # counted over every 1 kHz control tick, not only over the 100 Hz samples
    assert s["safety_violations"] == np.count_nonzero(gaps < 0.0) > 0
    assert s["contacts"] == np.count_nonzero(gaps < -0.02) > 0
    assert s["settle_time_s"] is None
    # phi_II only decreases here: the largest change is the smallest decrease, the last one
    assert s["lyapunov_max_increase"] == pytest.approx(
        10.0 * (math.exp(-2.501) - math.exp(-2.5)), rel=1e-9
    )


def test_summary_handles_a_lyapunov_that_was_never_computed(safe):
    _, data = safe
    blank = dataclasses.replace(
        data, team={**data.team, "lyapunov": np.full_like(data.team["lyapunov"], np.nan)}
    )
    assert summarize(blank)["lyapunov_max_increase"] is None


def test_a_non_finite_sample_is_recorded_as_nan_and_skipped(tmp_path):
    t = np.arange(5) / 100.0
    ticks = synthetic_ticks(t, B_SAFE)
    nan = np.full((N, N), np.nan)
    ticks[2] = dataclasses.replace(
        ticks[2], distances=nan, min_gap=math.nan, log10_gap_all=math.nan
    )
    path = tmp_path / "nan.rrd"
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
    for t_k, series in zip(t, ticks, strict=True):
        rec.log_tick(float(t_k), series)
    rec.close(status="stopped", reason="non-finite state")
    data = read_recording(path)
    assert math.isnan(data.team["min_gap"][2, 0])
    assert np.isnan(data.team["min_gap_argmin"][2]).all()
    s = summarize(data)
    assert s["min_gap_m"] == pytest.approx(min(ticks[k].min_gap for k in (0, 1, 3, 4)))


@given(angle=st.floats(-50.0, 50.0), turns=st.integers(-5, 5))
def test_wrap_to_pi_is_the_distance_to_the_nearest_full_turn(angle, turns):
    wrapped = float(wrap_to_pi(angle))
    assert 0.0 <= wrapped <= math.pi
    assert float(wrap_to_pi(angle + 2.0 * math.pi * turns)) == pytest.approx(wrapped, abs=1e-9)
    assert wrapped == pytest.approx(
        min(abs(angle - 2.0 * math.pi * k) for k in range(-9, 10)), abs=1e-9
    )


def test_settle_time_is_the_start_of_the_last_stretch_inside_the_radius():
    t = np.arange(6.0)
    worst = np.array([0.5, 0.05, 0.2, 0.05, 0.01, 0.0])  # leaves 0.1 m for good after t = 3
    error = np.zeros((6, 2, 2))
    error[:, 1, 0] = worst
    assert settle_time(t, error, 0.1) == 3.0
    assert settle_time(t, error[::-1], 0.1) is None
    assert settle_time(t, np.zeros((6, 2, 2)), 0.1) == 0.0


def _run_cli(add_command, argv):
    parser = argparse.ArgumentParser()
    add_command(parser.add_subparsers())
    args = parser.parse_args(argv)
    return args.handler(args)


def test_inspect_command_prints_json_and_a_table(safe, capsys):
    run, data = safe
    assert _run_cli(add_inspect_command, ["inspect", str(run.path), "--json"]) == 0
    assert json.loads(capsys.readouterr().out) == json.loads(json.dumps(summarize(data)))
    assert _run_cli(add_inspect_command, ["inspect", str(run.path)]) == 0
    text = capsys.readouterr().out
    assert text == format_summary(summarize(data)) + "\n"
    lines = dict(line.split(None, 1) for line in text.splitlines())
    assert lines["min_gap_pair"] == "robot_01 - robot_02"
    assert lines["stop_reason"] == "-"
    assert float(lines["min_gap_m"]) == pytest.approx(0.4 - 0.4 * TAU / math.e, rel=1e-5)


def test_inspect_command_refuses_a_text_file(tmp_path):
    bad = tmp_path / "bad.rrd"
    bad.write_text("not a recording\n")
    with pytest.raises(RecordingError, match="not a readable Rerun recording"):
        _run_cli(add_inspect_command, ["inspect", str(bad)])


def test_plot_writes_fig4_png(safe, tmp_path, capsys):
    run, data = safe
    out = plot_fig4(data, tmp_path / "fig4.png")
    blob = out.read_bytes()
    assert blob[:8] == b"\x89PNG\r\n\x1a\n" and len(blob) > 50_000
    assert (
        _run_cli(
            add_plot_command,
            ["plot", str(run.path), "-o", str(tmp_path / "all.png"), "--all", "--robot", "1"],
        )
        == 0
    )
    assert capsys.readouterr().out.strip() == str(tmp_path / "all.png")
    assert (tmp_path / "all.png").stat().st_size > 50_000
    with pytest.raises(ConfigError, match=r"robot 7 is not in 0..3"):
        plot_fig4(data, tmp_path / "x.png", robot=7)


PLOT_REFUSED = {
    "--t-max -1": (["--t-max", "-1"], "fig.png", "a finite number of seconds > 0"),
    "--t-max 0": (["--t-max", "0"], "fig.png", "a finite number of seconds > 0"),
    "--t-max nan": (["--t-max", "nan"], "fig.png", "a finite number of seconds > 0"),
    "-o x.txt": ([], "x.txt", "expected a path ending in .png"),
    "missing folder": ([], "gone/fig.png", "does not exist"),
    "existing PNG": ([], "old.png", "exists; pass --force"),
}


@pytest.mark.parametrize("case", list(PLOT_REFUSED))
def test_plot_refuses_bad_options_and_outputs(case, safe, tmp_path, capsys):
    from conftest import one_line_error, run_cli

    run, _ = safe
    extra, name, needle = PLOT_REFUSED[case]
    (tmp_path / "old.png").write_bytes(b"keep")
    code, _, err = run_cli(["plot", run.path, "-o", tmp_path / name, *extra], capsys)
    assert needle in one_line_error(code, err)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["old.png"]
    assert (tmp_path / "old.png").read_bytes() == b"keep"


@pytest.mark.slow
def test_plot_draws_names_that_look_like_mathtext(tmp_path):
    """``$\\frac{$`` is a name, drawn as text (matplotlib would parse it as maths)."""
    run = write_run(tmp_path / "math.rrd", b=B_SAFE)
    data = dataclasses.replace(read_recording(run.path), names=("$\\frac{$", "$x", "a$b$c", "r3"))
    for robot in range(4):
        assert plot_fig4(data, tmp_path / f"m{robot}.png", robot=robot).stat().st_size > 50_000
