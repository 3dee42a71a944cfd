"""Determinism with imperfect sensing switched on, and the robustness options a researcher
switches on: each one changes the run, is written into the recording, and is honoured
identically by both controller modes."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import yaml
from conftest import ROOT, locality_scenario, run_text

from formation_ctrl.recording.reader import read_recording
from formation_ctrl.runner import run_scenario
from formation_ctrl.scenario import load_scenario, load_scenario_text

SCENARIOS = ROOT / "scenarios"
SERIES = (
    "tau",
    "tau_requested",
    "position_error",
    "heading_error",
    "theta_hat",
    "vel",
    "pose",
    "distances",
    "slip",
)
NOISY = (
    "sensing: {position_sigma: 0.05, heading_sigma: 0.02, delay_ticks: 3, loss_probability: 0.3}\n"
)
# robots 0 and 1 hear each other, robot 2 is alone (conftest.locality_scenario)
POSITIONS = [[0.0, 0.0], [0.5, 4.7], [0.0, 40.0]]


def _same(a, b) -> None:
    assert a.time.size == b.time.size > 50
    np.testing.assert_array_equal(a.time, b.time)
    for name in SERIES:
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    for name in a.team:
        np.testing.assert_array_equal(a.team[name], b.team[name], err_msg=name)


def test_noise_loss_and_delay_on_same_seed_same_run_in_every_mode(tmp_path: Path) -> None:
    """Position and heading noise, 3-tick delay and 30 % loss, on MuJoCo: two vectorised
    runs, per-robot objects and one process per robot record bit-identical series; the
    same scenario with another seed does not."""
    text = locality_scenario(POSITIONS, plant="mujoco", horizon=0.2, extra=NOISY)
    a = completed_recording(text, tmp_path, "a")
    _same(a, completed_recording(text, tmp_path, "b"))
    _same(a, completed_recording(text, tmp_path, "per", per_robot=True))
    _same(a, completed_recording(text, tmp_path, "proc", processes=True))
    other = completed_recording(text, tmp_path, "seed1", seed=1)
    assert not np.array_equal(other.tau[:, 0], a.tau[:, 0])


@pytest.mark.parametrize(
    ("option", "recorded"),
    [
        ("sensing: {position_sigma: 0.05}", ("sensing", "position_sigma", 0.05)),
        ("sensing: {heading_sigma: 0.05}", ("sensing", "heading_sigma", 0.05)),
        ("sensing: {delay_ticks: 5}", ("sensing", "delay_ticks", 5)),
        ("sensing: {loss_probability: 0.5}", ("sensing", "loss_probability", 0.5)),
    ],
    ids=["position-noise", "heading-noise", "delay", "loss"],
)
def test_each_sensing_option_changes_the_run_is_recorded_and_modes_agree(
    option: str, recorded: tuple, tmp_path: Path
) -> None:
    """Robot 0 hears robot 1: each imperfection of that message changes robot 0's
    torque, robot 2 (who hears nobody) is untouched, the setting is in the recording
    (scenario text and the ``sensing`` static), and per-robot controllers agree."""
    exact = completed_recording(locality_scenario(POSITIONS, horizon=0.2), tmp_path, "exact")
    text = locality_scenario(POSITIONS, horizon=0.2, extra=option + "\n")
    vec = completed_recording(text, tmp_path, "vec")
    per = completed_recording(text, tmp_path, "per", per_robot=True)
    _same(vec, per)
    assert np.max(np.abs(vec.tau[:, 0] - exact.tau[:, 0])) > 1e-6
    np.testing.assert_array_equal(vec.tau[:, 2], exact.tau[:, 2])
    key, field, value = recorded
    assert json.loads(vec.extra[key])[field] == value
    assert option in vec.scenario_text


def test_torque_limit_and_control_period_are_honoured_and_recorded(tmp_path: Path) -> None:
    """A 2 N m torque limit clips every applied torque in both modes (and is recorded);
    a 10 ms control period gives 5x fewer ticks than 2 ms and is recorded."""
    base = locality_scenario(POSITIONS, plant="mujoco", horizon=0.2)
    limited = base.replace("torque_limit: null", "torque_limit: 2.0")
    vec = completed_recording(limited, tmp_path, "lim")
    _same(vec, completed_recording(limited, tmp_path, "lim_per", per_robot=True))
    assert np.max(np.abs(vec.tau)) == pytest.approx(2.0)
    assert np.max(np.abs(vec.tau_requested)) > 2.0 and np.mean(vec.saturated) > 0.1
    assert vec.extra["torque_limit"] == "2.0"
    fast = completed_recording(base, tmp_path, "fast")
    coarse = base.replace("control_dt: 0.002", "control_dt: 0.01")
    slow = completed_recording(coarse, tmp_path, "slow")
    assert (fast.ticks, slow.ticks) == (101, 21)
    assert (fast.extra["control_dt"], slow.extra["control_dt"]) == ("0.002", "0.01")
    assert not np.allclose(fast.tau[-1], slow.tau[-1])


PHYSICAL = SCENARIOS / "paper_fig4_physical.yaml"


def test_paper_physical_scenario_runs_healthily_with_noise_and_delay(tmp_path: Path) -> None:
    """scenarios/paper_fig4_physical.yaml for 1.5 s with 1 cm / 0.01 rad noise, a 2-tick
    delay and 5 % loss: completes, no safety violation, no contact, finite series. Its
    robots start and stay farther apart than R_hi (measured over the full 60 s: closest
    gap 1.72 m, i.e. 5.32 m between centres > R_hi = 5 m), so nobody hears anybody and
    the imperfect channel leaves the run bit-identical to the exact one (locality)."""
    data = yaml.safe_load(load_scenario(PHYSICAL).text)
    exact = load_scenario_text(
        yaml.safe_dump(data, sort_keys=False), "physical.yaml", SCENARIOS
    ).resolve(horizon=1.5)
    data["sensing"] = {
        "position_sigma": 0.01,
        "heading_sigma": 0.01,
        "delay_ticks": 2,
        "loss_probability": 0.05,
    }
    text = yaml.safe_dump(data, sort_keys=False)
    run = load_scenario_text(text, "physical_noisy.yaml", SCENARIOS).resolve(horizon=1.5)
    outcome = run_scenario(run, tmp_path / "physical.rrd")
    assert outcome.status == "completed", outcome.reason
    assert outcome.counts == {"safety_violation": 0, "contact": 0, "instability": 0}
    noisy = read_recording(tmp_path / "physical.rrd")
    assert noisy.time[-1] == pytest.approx(1.5)
    assert np.nanmin(noisy.team["min_gap"][:, 0]) > 5.0 - 2 * 1.8
    assert np.all(np.isfinite(noisy.tau)) and np.all(np.isfinite(noisy.pose))
    assert json.loads(noisy.extra["sensing"])["delay_ticks"] == 2
    assert run_scenario(exact, tmp_path / "exact.rrd").status == "completed"
    _same(noisy, read_recording(tmp_path / "exact.rrd"))


def completed_recording(text: str, tmp_path: Path, name: str, seed: int | None = None, **kwargs):
    """The recording of a run of ``text`` that completed."""
    return run_text(text, tmp_path, name, seed=seed, completed=True, **kwargs)[1]
