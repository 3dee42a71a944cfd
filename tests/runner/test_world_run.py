"""A run in a world: obstacle contacts as events under their policy, the clearance metric,
the obstacles in the recording (drawn, and read back for plot), the fields of inspect, and
the note that the paper's law does not sense obstacles."""

from __future__ import annotations

import copy
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from conftest import ROOT, run_text
from rerun.chunk import RrdReader

from formation_ctrl.recording import layout, plot_fig4
from formation_ctrl.recording.metrics import summarize

REPO = ROOT
SMOKE = REPO / "scenarios" / "smoke.yaml"
# robot 0 starts at (-0.8, 5.4) heading +x at 1 m/s: the box's face at x = 2.5 meets its
# hull after ~2 s; robot 2 rolls past the cylinder 4 m to its side (clearance 1.7 m at t0)
WORLD = {
    "obstacles": [
        {"shape": "box", "center": [3.0, 5.4], "size": [1.0, 2.0]},
        {"shape": "cylinder", "center": [-5.8, -6.4], "radius": 0.5},
    ],
    "arena": {"min": [-20, -20], "max": [40, 20]},
}


def _scenario(
    world: dict | None,
    horizon: float = 3.0,
    faults: dict | None = None,
    plant: str = "ideal",
    mode: str = "sampled",
) -> str:
    data = copy.deepcopy(yaml.safe_load(SMOKE.read_text()))
    data["horizon"] = horizon
    data["plant"] = {"kind": plant, "ideal": {"mode": mode}}
    data["control_dt"] = None if mode == "continuous" else 0.01
    if world is not None:
        data["world"] = world
    if faults is not None:
        data["faults"] = faults
    return yaml.safe_dump(data, sort_keys=False)


@pytest.fixture(scope="module")
def world_run(tmp_path_factory):
    return run_text(_scenario(WORLD), tmp_path_factory.mktemp("world"))


def test_an_obstacle_contact_is_an_event_and_counted(world_run):
    outcome, data = world_run
    assert outcome.status == "completed"
    events = [e for e in data.events if "robot-obstacle contact" in e.message]
    assert len(events) == outcome.counts["obstacle_contact"] == 1
    assert "robot_00 - world.obstacles[0] (box)" in events[0].message
    assert 1.5 < events[0].t < 2.5


@pytest.mark.parametrize(("plant", "mode"), [("ideal", "continuous"), ("mujoco_planar", "-")])
def test_every_plant_and_mode_reports_the_contact_the_same_way(plant, mode, tmp_path: Path):
    text = _scenario(WORLD, horizon=2.5, plant=plant, mode="sampled" if mode == "-" else mode)
    outcome, data = run_text(text, tmp_path)
    (event,) = [e for e in data.events if "robot-obstacle contact" in e.message]
    assert "robot_00 - world.obstacles[0] (box)" in event.message and 1.5 < event.t < 2.5
    assert summarize(data)["obstacle_contacts"] > 0 and outcome.counts["obstacle_contact"] == 1


def test_inspect_reports_obstacle_contacts_and_clearance(world_run):
    _, data = world_run
    summary = summarize(data)
    assert summary["obstacle_contacts"] > 0  # (pair, tick) events while in contact
    # robot 0's safety disc (1.8 m) reaches into the box: clearance down to about -1.5 m
    assert summary["min_obstacle_clearance_m"] < -1.0
    clearance = data.team[layout.MIN_OBSTACLE_CLEARANCE.name][:, 0]
    assert clearance[0] == pytest.approx(3.3 - 1.8, abs=1e-6)  # robot 0 to the box at t0


def test_clearance_is_the_safety_disc_to_the_nearest_obstacle(tmp_path: Path):
    beside = {"obstacles": [{"shape": "cylinder", "center": [-5.8, -6.4], "radius": 0.5}]}
    outcome, data = run_text(_scenario(beside, horizon=0.2), tmp_path)
    summary = summarize(data)
    assert summary["obstacle_contacts"] == 0 and outcome.counts["obstacle_contact"] == 0
    assert summary["min_obstacle_clearance_m"] == pytest.approx(4.0 - 0.5 - 1.8, abs=0.02)


def test_without_a_world_the_obstacle_fields_are_null(tmp_path: Path):
    outcome, data = run_text(_scenario(None, horizon=0.1), tmp_path)
    summary = summarize(data)
    assert summary["obstacle_contacts"] == 0 and summary["min_obstacle_clearance_m"] is None
    assert "obstacle_contact" not in outcome.counts and data.world.n_obstacles == 0
    assert not any(e.kind == "note" for e in data.events)


def test_obstacle_contact_policy_stop_ends_the_run(tmp_path: Path):
    outcome, data = run_text(_scenario(WORLD, faults={"obstacle_contact": "stop"}), tmp_path)
    assert outcome.status == "stopped" and outcome.exit_code == 1
    assert "robot-obstacle contact robot_00 - world.obstacles[0] (box)" in outcome.reason
    assert data.status == "stopped" and data.time[-1] < 2.5


def test_the_recording_draws_and_stores_the_obstacles(world_run, tmp_path: Path):
    _, data = world_run
    reader = RrdReader(data.path)
    store = reader.store(store=reader.recordings()[0])
    found = {}
    for chunk in store.stream():
        if chunk.entity_path.startswith(layout.OBSTACLES):
            found[chunk.entity_path] = chunk.to_record_batch().schema.names
    assert "Boxes3D:half_sizes" in found[layout.OBSTACLE_BOXES]
    assert "Cylinders3D:radii" in found[layout.OBSTACLE_CYLINDERS]
    assert "LineStrips3D:strips" in found[layout.OBSTACLE_ARENA]
    world = data.world  # read back: the same primitives
    assert world.names[:2] == ("world.obstacles[0] (box)", "world.obstacles[1] (cylinder)")
    assert np.allclose(world.boxes.half[0], [0.5, 1.0]) and world.discs.radius.tolist() == [0.5]
    assert np.allclose(world.arena[0], [-20, -20]) and len(world.boxes) == 5
    assert plot_fig4(data, tmp_path / "fig.png").stat().st_size > 10_000


def test_the_note_says_the_paper_law_does_not_sense_obstacles(world_run, tmp_path: Path):
    _, data = world_run
    (note,) = [e for e in data.events if e.kind == "note"]
    assert "does not sense them" in note.message and "6 obstacles" in note.message
    path = tmp_path / "w.yaml"
    path.write_text(_scenario(WORLD, horizon=0.05))
    done = subprocess.run(
        [
            sys.executable,
            "-m",
            "formation_ctrl.cli",
            "run",
            str(path),
            "-o",
            str(tmp_path / "w.rrd"),
        ],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert done.returncode == 0, done.stderr
    assert (
        "note: the world has 6 obstacles; the controller (the law of [Do2008]) does not "
        "sense them" in done.stdout
    )
    inspect = subprocess.run(
        [sys.executable, "-m", "formation_ctrl.cli", "inspect", str(tmp_path / "w.rrd"), "--json"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    summary = json.loads(inspect.stdout)
    assert summary["obstacle_contacts"] == 0
    assert summary["min_obstacle_clearance_m"] == pytest.approx(1.5, abs=0.06)
