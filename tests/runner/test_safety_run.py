"""The obstacles in each robot's Observation and the scenario's safety filter in a run:
obstacles sensed within R_hi only, with noise of their own stream, the same in process,
per robot and with --processes; the filter's series, meta, events and inspect fields, the
same in every mode; the short corridor with and without the filter; the section's
one-line errors."""

from __future__ import annotations

import copy
import subprocess
import sys
import textwrap
from functools import partial

import numpy as np
import pytest
import yaml
from conftest import ROOT
from plugin_scenarios import run_plugin, scenario, write

from formation_ctrl.errors import ConfigError
from formation_ctrl.recording.metrics import summarize
from formation_ctrl.recording.reader import read_recording
from formation_ctrl.runner import run_scenario
from formation_ctrl.runner.obstacles import ObstacleSensing
from formation_ctrl.scenario import load_scenario, load_scenario_text
from formation_ctrl.world import StaticWorld

SEES = "{kind: python, entry: 'ctl/follow.py:Sees', params: {gain: 40.0}}"
# a cylinder 2.5 m ahead of robot 0 (within its R_hi = 5 m), none near robot 2 (x = 40)
WORLD = """\
world:
  obstacles:
    - {shape: cylinder, center: [3.0, 3.0], radius: 0.5}
    - {shape: box, center: [-20.0, -20.0], size: [1.0, 1.0]}
sensing: {position_sigma: 0.05}
"""
FILTER = "safety_filter: {kind: barrier, gamma: 2.0, margin: 0.1}\n"

completed_run = partial(run_plugin, completed=True)
"""A run of a plugin scenario that must complete: (outcome, recording)."""


def test_a_robot_senses_the_obstacles_inside_its_disc_only(tmp_path):
    _, rec = completed_run(tmp_path, scenario(controller=SEES, extra=WORLD), "sees")
    count = rec.controller["obstacles"][..., 0]
    assert np.all(count[:, 0] == 1) and np.all(count[:, 2] == 0)
    nearest = rec.controller["nearest"]
    assert np.all((nearest[:, 0, 0] > 0.0) & (nearest[:, 0, 0] < 5.0))
    # the closest point is on the cylinder's boundary, up to the 0.05 m noise
    radius = np.linalg.norm(nearest[:, 0, 1:] - [3.0, 3.0], axis=1)
    assert np.all(np.abs(radius - 0.5) < 0.3) and np.std(radius) > 0.0


def test_obstacles_reach_the_controller_the_same_in_every_mode(tmp_path):
    text = scenario(controller=SEES, extra=WORLD)
    _, a = completed_run(tmp_path, text, "inproc")
    for name, kwargs in (("per", {"per_robot": True}), ("proc", {"processes": True})):
        _, b = completed_run(tmp_path, text, name, **kwargs)
        for key in ("obstacles", "nearest"):
            np.testing.assert_array_equal(a.controller[key], b.controller[key], err_msg=name)
        np.testing.assert_array_equal(a.tau, b.tau, err_msg=name)


def test_obstacle_noise_is_its_own_stream_per_seed_and_tick(tmp_path):
    sc = load_scenario(write(tmp_path, scenario(controller=SEES, extra=WORLD))).resolve()
    positions = sc.pose0[:, :2]
    one = ObstacleSensing(sc.world, sc.R_hi, 0.05, seed=3)
    again = ObstacleSensing(sc.world, sc.R_hi, 0.05, seed=3)
    other = ObstacleSensing(sc.world, sc.R_hi, 0.05, seed=4)
    np.testing.assert_array_equal(one.sense(7, positions).point, again.sense(7, positions).point)
    assert not np.array_equal(one.sense(7, positions).point, one.sense(8, positions).point)
    assert not np.array_equal(one.sense(7, positions).point, other.sense(7, positions).point)
    exact = ObstacleSensing(sc.world, sc.R_hi, 0.0, seed=3).sense(7, positions)
    assert exact.index.tolist() == [[0], [0], [-1]]  # robot 2 (x = 40) is far from both
    assert ObstacleSensing(StaticWorld(), sc.R_hi, 0.05, seed=3).sense(0, positions) is None


def test_the_filter_is_recorded_named_and_the_same_in_every_mode(tmp_path):
    text = scenario(controller=SEES, extra=WORLD + FILTER, horizon=1.0)
    outcome, a = completed_run(tmp_path, text, "f_inproc")
    assert set(a.safety) == {"requested", "filtered", "active", "min_barrier", "infeasible"}
    np.testing.assert_array_equal(a.safety["requested"], a.tau_requested)
    assert a.safety["filtered"].shape == (a.time.size, 3, 2)
    assert not np.array_equal(a.safety["filtered"], a.safety["requested"])  # it acted
    # robot 2 hears and senses nothing: nothing to filter, no barrier value
    np.testing.assert_array_equal(a.safety["filtered"][:, 2], a.safety["requested"][:, 2])
    assert np.all(np.isnan(a.safety["min_barrier"][:, 2]))
    assert np.all(np.isfinite(a.safety["min_barrier"][:, 0]))
    summary = summarize(a)
    assert summary["safety_filter"] == "barrier" and summary["filter_infeasible"] == 0
    assert outcome.counts["filter_infeasible"] == 0
    assert '"gamma":2.0' in a.extra["safety_filter"]
    _, b = completed_run(tmp_path, text, "f_proc", processes=True)
    for key in a.safety:
        np.testing.assert_array_equal(a.safety[key], b.safety[key], err_msg=key)
    np.testing.assert_array_equal(a.tau, b.tau)


def test_an_unfiltered_run_says_so(tmp_path):
    _, rec = completed_run(tmp_path, scenario(controller=SEES, extra=WORLD), "plain")
    assert rec.safety == {}
    summary = summarize(rec)
    assert summary["safety_filter"] is None and summary["filter_infeasible"] is None


def test_an_infeasible_filter_is_an_event_counted_in_inspect(tmp_path):
    # robot 1 starts at 1 m/s 0.15 m beyond its barrier's margin from a box behind it,
    # with motors of 0.5 N m: the nominal wheel damping of eq. (5) slows it at ~13 m/s^2,
    # faster than h_ddot + 2 gamma h_dot + gamma^2 h >= 0 allows, and no torque in the box
    # (at most ~0.002 m/s^2) can push back: infeasible from the first tick
    world = (
        "world:\n  obstacles:\n    - {shape: box, center: [1.55, 0.5], size: [0.4, 2.0]}\n"
        "torque_limit: 0.5\n"
    )
    text = scenario(controller=SEES, extra=world + FILTER, horizon=1.5)
    outcome, rec = completed_run(tmp_path, text, "infeasible")
    events = [e for e in rec.events if e.kind == "filter_infeasible"]
    assert events and outcome.counts["filter_infeasible"] == len(events)
    assert events[0].message.startswith("robot_01 at t = 0 s") and events[0].t == 0.0
    assert "least-violating torque" in events[0].message
    assert summarize(rec)["filter_infeasible"] == len(events)
    assert rec.safety["infeasible"][0, 1, 0] == 1.0
    assert np.all(np.abs(rec.tau) <= 0.5 + 1e-12)


def _corridor(filtered: bool) -> str:
    """scenarios/corridor.yaml started 7 m before the funnel, 6 s: the flank robots
    reach its walls at ~4.5 s unfiltered."""
    data = copy.deepcopy(yaml.safe_load((ROOT / "scenarios" / "corridor.yaml").read_text()))
    data["horizon"] = 6.0
    data["team"]["positions"]["center"] = [13.0, 0.0]
    data["reference"]["start"] = [13.0, 0.0]
    if filtered:
        data["safety_filter"] = {"kind": "barrier", "gamma": 1.0, "margin": 0.1}
    return yaml.safe_dump(data, sort_keys=False)


@pytest.mark.slow
@pytest.mark.parametrize("filtered", [False, True])
def test_the_corridor_has_contacts_unless_filtered(filtered, tmp_path):
    sc = load_scenario_text(_corridor(filtered), "corridor.yaml", ROOT / "scenarios").resolve()
    out = tmp_path / "corridor.rrd"
    outcome = run_scenario(sc, out)
    assert outcome.status == "completed", outcome.reason
    summary = summarize(read_recording(out))
    assert summary["contacts"] == 0  # robot-robot: none either way in this start
    if filtered:
        assert summary["obstacle_contacts"] == 0 and outcome.counts["obstacle_contact"] == 0
        assert summary["min_obstacle_clearance_m"] > 0.0
        assert summary["safety_violations"] == 0
    else:
        assert summary["obstacle_contacts"] > 0 and outcome.counts["obstacle_contact"] > 0
        assert summary["min_obstacle_clearance_m"] < 0.0


@pytest.mark.parametrize(
    ("section", "what"),
    [
        ("{kind: barier}", "safety_filter.kind"),
        ("{kind: barrier, gamma: 0}", "safety_filter.gamma"),
        ("{kind: barrier, level: velocity}", "safety_filter.level"),
        ("{kind: barrier, gama: 1.0}", "safety_filter.gama"),
        ("{kind: barrier, nominal: {m_c: -1}}", "safety_filter.nominal.m_c"),
    ],
)
def test_a_bad_safety_filter_is_a_one_line_error_exit_2(section, what, tmp_path):
    path = write(tmp_path, scenario(extra=f"safety_filter: {section}\n"), "bad.yaml")
    command = [sys.executable, "-m", "formation_ctrl.cli", "run", str(path)]
    proc = subprocess.run([*command, "-o", str(tmp_path / "x.rrd")], capture_output=True, text=True)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and what in lines[0] and "bad.yaml" in lines[0]
    assert "Traceback" not in proc.stderr


def test_a_filter_needs_a_sampled_run(tmp_path):
    text = scenario(extra=FILTER).replace("mode: sampled", "mode: continuous")
    text = text.replace("control_dt: 0.01", "control_dt: null")
    path = write(tmp_path, text, "cont.yaml")
    with pytest.raises(Exception, match=r"safety_filter: found with continuous-time control"):
        load_scenario(path).resolve()


def test_a_non_finite_request_stops_the_filtered_run_as_an_unfiltered_one(tmp_path):
    nan = "{kind: python, entry: 'ctl/follow.py:Follow', params: {fail: nan, at: 3}}"
    sc = load_scenario(write(tmp_path, scenario(controller=nan, extra=WORLD + FILTER))).resolve()
    outcome = run_scenario(sc, tmp_path / "nan.rrd")
    assert outcome.status == "stopped" and "non-finite torque" in outcome.reason
    assert "robot_01" in outcome.reason


def _head_on(safety_filter: str = "", horizon: float = 8.0) -> str:
    """Two consensus robots (MuJoCo, 300 N m, 2 ms) whose places are each other's start,
    12 m apart, 0.4 m off the line: the baseline drives them through each other."""
    return (
        textwrap.dedent(f"""\
        name: head_on
        horizon: {horizon}
        team:
          count: 2
          model: diffdrive/diffdrive.xml
          R_lo: 1.8
          R_hi: 5.0
          positions: [[-6.0, 0.2], [6.0, -0.2]]
          headings: {{mode: explicit, values: [0.0, 3.141592653589793]}}
          omega0: [0.0, 0.0]
        formation:
          offsets: [[6.0, 0.0], [-6.0, 0.0]]
        reference: {{kind: line, start: [0.0, 0.0], heading: 0.0, speed: 0.1}}
        controller: {{kind: consensus, params: {{k_c: 0.0, v_max: 2.0}}}}
        plant: {{kind: mujoco, mujoco: {{timestep: 0.002}}}}
        control_dt: 0.002
        torque_limit: 300.0
        record: {{rate: 50.0}}
        """)
        + safety_filter
    )


LEVEL1 = "safety_filter: {kind: barrier, gamma: 1.0, margin: 0.1}\n"


@pytest.mark.parametrize("filtered", [False, True])
def test_a_head_on_consensus_pair_collides_unless_filtered_at_level_1(filtered, tmp_path):
    outcome, rec = completed_run(tmp_path, _head_on(LEVEL1 if filtered else ""), "head_on")
    summary = summarize(rec)
    if not filtered:
        assert summary["contacts"] > 0 and summary["min_gap_m"] < -0.5
        return
    assert '"level":"velocity"' in rec.extra["safety_filter"]  # auto: the consensus face
    assert summary["contacts"] == 0 and summary["min_gap_m"] > 0.0
    assert outcome.counts["filter_infeasible"] == 0
    # level 1 records the velocity commands: what the controller asked for, then [v, w]
    # after the filter (the inner loop's input)
    np.testing.assert_array_equal(rec.safety["requested"][..., 0], rec.controller["v_cmd"][..., 0])
    assert np.max(np.abs(rec.safety["filtered"][..., 0])) <= 2.0 + 1e-9
    assert not np.array_equal(rec.safety["filtered"], rec.safety["requested"])


def test_level_1_is_the_same_in_process_per_robot_and_with_processes(tmp_path):
    text = _head_on(LEVEL1, horizon=5.0)
    _, a = completed_run(tmp_path, text, "l1_inproc")
    assert np.any(a.safety["active"] > 0)  # the filter acted within the horizon
    for name, kwargs in (("l1_per", {"per_robot": True}), ("l1_proc", {"processes": True})):
        _, b = completed_run(tmp_path, text, name, **kwargs)
        for key in a.safety:
            np.testing.assert_array_equal(a.safety[key], b.safety[key], err_msg=f"{name} {key}")
        np.testing.assert_array_equal(a.tau, b.tau, err_msg=name)
        np.testing.assert_array_equal(a.pose, b.pose, err_msg=name)


def test_level_velocity_on_a_controller_without_the_face_names_file_field_allowed(tmp_path):
    path = write(
        tmp_path,
        scenario(extra="safety_filter: {kind: barrier, level: velocity}\n"),
        "torque_only.yaml",
    )
    with pytest.raises(ConfigError) as err:
        load_scenario(path).resolve()
    line = str(err.value)
    assert "\n" not in line and "torque_only.yaml" in line and "safety_filter.level" in line
    assert "no velocity command" in line and "torque or auto" in line
