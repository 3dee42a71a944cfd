"""The runner: the control tick of architecture.md, the two controller modes, locality,
and how a run ends (each way leaves a valid recording that says why)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
from pathlib import Path

import numpy as np
import pytest
from conftest import ROOT, locality_scenario, run_text

from formation_ctrl.recording.reader import read_recording
from formation_ctrl.runner import run_scenario
from formation_ctrl.scenario import load_scenario, load_scenario_text

SCENARIOS = ROOT / "scenarios"


def test_robot_outside_every_disc_changes_nothing(tmp_path: Path) -> None:
    """Locality (architecture.md): moving robot 3, far outside the discs of robots 0, 1
    and 2 and of their neighbours, leaves their recorded torques and paths unchanged."""
    base = [[0.0, 0.0], [0.5, 4.7], [0.0, 40.0], [60.0, -30.0]]
    moved = [[0.0, 0.0], [0.5, 4.7], [0.0, 40.0], [-70.0, 90.0]]
    _, a = run_text(locality_scenario(base), tmp_path, "base")
    _, b = run_text(locality_scenario(moved), tmp_path, "moved")
    assert a.time.size == b.time.size > 100
    # robots 0 and 1 interact (they hear each other), so this is not trivially true
    assert np.max(a.distances[:, 0, 1]) < 5.0
    for series in ("tau", "tau_requested", "position_error", "heading_error", "theta_hat"):
        np.testing.assert_array_equal(getattr(a, series)[:, :3], getattr(b, series)[:, :3])
    assert not np.array_equal(a.position_error[:, 3], b.position_error[:, 3])


def test_neighbour_inside_the_disc_does_change_the_torque(tmp_path: Path) -> None:
    """The converse, so the locality test can fail: moving robot 1 (inside robot 0's
    disc) changes robot 0's torque."""
    _, a = run_text(locality_scenario([[0.0, 0.0], [0.5, 4.7]]), tmp_path, "near")
    _, b = run_text(locality_scenario([[0.0, 0.0], [-0.5, 4.7]]), tmp_path, "near2")
    assert np.max(np.abs(a.tau[:, 0] - b.tau[:, 0])) > 1e-3


@pytest.mark.parametrize("plant", ["ideal", "mujoco"])
def test_controller_modes_record_identical_runs(tmp_path: Path, plant: str) -> None:
    """Vectorised (default), per-robot objects, and one OS process per robot: the same
    recorded series to 1e-12 (architecture.md: one implementation, two faces)."""
    text = locality_scenario([[0.0, 0.0], [0.5, 4.7], [0.0, 40.0]], plant=plant, horizon=0.3)
    _, vec = run_text(text, tmp_path, "vec")
    _, per = run_text(text, tmp_path, "per", per_robot=True)
    _, proc = run_text(text, tmp_path, "proc", processes=True)
    for other in (per, proc):
        assert other.time.size == vec.time.size
        for series in ("tau", "position_error", "heading_error", "theta_hat", "vel"):
            np.testing.assert_allclose(
                getattr(other, series), getattr(vec, series), rtol=0.0, atol=1e-12
            )


def test_same_seed_same_run(tmp_path: Path) -> None:
    """Determinism: the same scenario and seed give identical recorded series."""
    text = locality_scenario([[0.0, 0.0], [0.5, 4.7]], plant="mujoco", horizon=0.2)
    _, a = run_text(text, tmp_path, "a")
    _, b = run_text(text, tmp_path, "b")
    for series in ("tau", "position_error", "heading_error", "theta_hat", "slip"):
        np.testing.assert_array_equal(getattr(a, series), getattr(b, series))


def test_literal_paper_run_on_mujoco_stops_cleanly_and_says_why(tmp_path: Path) -> None:
    """derivation.md §8: the law taken literally on physics fails; the run stops at the
    first non-finite torque or state with a valid recording that names the reason."""
    sc = load_scenario(SCENARIOS / "paper_fig4.yaml").resolve(horizon=4.0)
    out = tmp_path / "literal.rrd"
    outcome = run_scenario(sc, out)
    assert outcome.status == "stopped"
    assert outcome.exit_code == 1
    assert "non-finite" in outcome.reason or "MuJoCo warning" in outcome.reason
    data = read_recording(out)
    assert data.status == "stopped" and data.stop_reason == outcome.reason
    assert any(e.kind == "stop" and outcome.reason in e.message for e in data.events)
    assert data.time[-1] == pytest.approx(outcome.t_end, abs=0.05)
    assert data.time[-1] < 4.0


def test_interrupt_ends_the_run_with_a_valid_recording(tmp_path: Path) -> None:
    """SIGINT mid-run: status interrupted, exit code 130, recording complete up to it."""
    text = locality_scenario([[0.0, 0.0], [0.5, 4.7]], plant="mujoco", horizon=600.0)
    sc = load_scenario_text(text, "long.yaml", SCENARIOS).resolve()
    out = tmp_path / "interrupted.rrd"
    timer = threading.Timer(1.5, os.kill, (os.getpid(), signal.SIGINT))
    timer.start()
    try:
        outcome = run_scenario(sc, out)
    finally:
        timer.cancel()
    assert outcome.status == "interrupted" and outcome.exit_code == 130
    data = read_recording(out)
    assert data.status == "interrupted"
    assert 0.0 < data.time[-1] < 600.0


def test_cli_run_then_inspect(tmp_path: Path) -> None:
    """The README's flow: run a scenario to .rrd, then inspect it (JSON keys stable)."""
    out = tmp_path / "smoke.rrd"
    exe = [sys.executable, "-m", "formation_ctrl.cli"]
    run = subprocess.run(
        [*exe, "run", str(SCENARIOS / "smoke.yaml"), "-o", str(out), "--horizon", "0.5"],
        capture_output=True,
        text=True,
    )
    assert run.returncode == 0, run.stderr
    again = subprocess.run(
        [*exe, "run", str(SCENARIOS / "smoke.yaml"), "-o", str(out)], capture_output=True, text=True
    )
    assert again.returncode == 2 and "--force" in again.stderr
    assert "Traceback" not in again.stderr and len(again.stderr.strip().splitlines()) == 1
    insp = subprocess.run([*exe, "inspect", str(out), "--json"], capture_output=True, text=True)
    assert insp.returncode == 0, insp.stderr
    import json

    summary = json.loads(insp.stdout)
    for key in (
        "scenario",
        "robots",
        "plant",
        "duration_s",
        "min_gap_m",
        "min_gap_pair",
        "min_gap_time_s",
        "safety_violations",
        "contacts",
        "settle_time_s",
        "final_position_error_m",
        "final_heading_error_rad",
        "peak_torque_nm",
        "saturated_fraction",
        "max_wheel_slip_mps",
        "lyapunov_max_increase",
    ):
        assert key in summary
    assert summary["robots"] == 3 and summary["plant"] == "mujoco"
    assert summary["duration_s"] == pytest.approx(0.5)


def test_continuous_ideal_run_is_the_law_s_own_setting(tmp_path: Path) -> None:
    """Ideal plant, continuous-time law inside the adaptive integrator: completes, the
    recording holds every sample, and the Lyapunov function (44) never rises (eq. 48)."""
    text = (
        locality_scenario([[0.0, 0.0], [0.5, 4.7], [0.0, 40.0]], horizon=0.5)
        .replace("ideal: {mode: sampled, substep: 0.001}", "ideal: {mode: continuous}")
        .replace("control_dt: 0.002\n", "")
    )
    outcome, data = run_text(text, tmp_path, "continuous")
    assert outcome.status == "completed" and outcome.exit_code == 0
    assert data.time[-1] == pytest.approx(0.5)
    lyap = data.team["lyapunov"]
    lyap = lyap[np.isfinite(lyap)]
    assert lyap.size > 50
    assert np.max(np.diff(lyap)) <= 1e-7 * lyap[0]


def test_smooth_bump_scenario_runs(tmp_path: Path) -> None:
    """bump: smooth (f = exp(-1/y), Lemma 1) is a working choice end to end, and differs
    from the polynomial bump where a pair is inside its band."""
    poly = locality_scenario([[0.0, 0.0], [0.5, 4.7]], horizon=0.1)
    smooth = poly.replace("gains: {k0: 0.1,", "gains: {bump: smooth, k0: 0.1,")
    assert smooth != poly
    out_s, s = run_text(smooth, tmp_path, "smooth")
    _, p = run_text(poly, tmp_path, "poly")
    assert out_s.status == "completed"
    assert np.all(np.isfinite(s.tau))
    assert np.max(np.abs(s.tau[:, 0] - p.tau[:, 0])) > 1e-6


@pytest.mark.parametrize("backend", ["numpy", "compiled"])
def test_a_collided_pair_poisons_only_its_own_outputs(backend: str) -> None:
    """Robots 0 and 1 at 1 m (inside a_ij = 3.6 m: beta' = -inf, the law is undefined for
    them); robot 2 hears nobody, so its exchange-2 slot is padding. Padding carries zeros,
    never robot 0's non-finite values: robot 2's torques stay finite in both kernels."""
    import dataclasses

    from formation_ctrl.runner.controllers import ControlledTeam, build_team, team_observation
    from formation_ctrl.sensing import Channel, who_hears

    sc = load_scenario(ROOT / "scenarios" / "smoke.yaml").resolve()
    pose = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [20.0, 0.0, 0.0]])
    vel = np.tile([1.0, 0.0], (3, 1))
    setup = dataclasses.replace(sc.controller, params={**sc.controller.params, "backend": backend})
    heard = Channel().transmit(0, who_hears(pose[:, :2], sc.R_hi), pose, vel, sc.offsets)
    assert list(heard.heard.count) == [1, 1, 0]
    with np.errstate(all="ignore"):
        obs = team_observation(0.0, heard, pose, vel, sc.reference.sample(0.0))
        tick = ControlledTeam(setup, build_team(setup)).tick(obs)
    assert not np.isfinite(tick.tau_requested[:2]).all()
    assert np.isfinite(tick.tau_requested[2]).all()
