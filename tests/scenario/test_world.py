"""The scenario's ``world:`` section: what loads, and every bad world refused on load with
one line naming the file, the YAML path, what was found and what is allowed."""

from __future__ import annotations

import copy
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
import yaml
from conftest import ROOT

from formation_ctrl.scenario import ScenarioError, load_scenario_text

REPO = ROOT
SMOKE = REPO / "scenarios" / "smoke.yaml"
BASE = yaml.safe_load(SMOKE.read_text())  # robots at (-0.8, 5.4), (4.6, -3.6), (-5.8, -2.4)
GOOD = {
    "obstacles": [
        {"shape": "box", "center": [3.0, 5.4], "size": [1.0, 2.0], "yaw": 0.2},
        {"shape": "cylinder", "center": [8.0, -3.6], "radius": 0.5},
        {"shape": "wall", "points": [[-10, 9], [10, 9], [12, 12]], "thickness": 0.3},
    ],
    "arena": {"min": [-20, -20], "max": [40, 20]},
    "floor": {"friction": 0.8},
}


def _text(world: dict) -> str:
    data = copy.deepcopy(BASE)
    data["world"] = world
    return yaml.safe_dump(data, sort_keys=False)


def _load(world: dict, base_dir: Path = SMOKE.parent):
    return load_scenario_text(_text(world), "scenarios/w.yaml", base_dir)


def _error(world: dict, base_dir: Path = SMOKE.parent) -> str:
    with pytest.raises(ScenarioError) as info:
        _load(world, base_dir).resolve()
    message = str(info.value)
    assert "\n" not in message and message.startswith("scenarios/w.yaml: ")
    return message


def test_a_good_world_resolves_to_its_obstacles_with_ids_in_file_order():
    world = _load(GOOD).resolve().world
    assert world.names == (
        "world.obstacles[0] (box)",
        "world.obstacles[1] (cylinder)",
        "world.obstacles[2] (wall)",
        "arena x_min",
        "arena x_max",
        "arena y_min",
        "arena y_max",
    )
    assert world.boxes.owner.tolist() == [0, 2, 2, 3, 4, 5, 6]  # the wall: two pieces
    assert world.discs.owner.tolist() == [1]
    assert np.allclose(world.boxes.half[0], [0.5, 1.0]) and world.friction == 0.8


def test_no_world_is_an_empty_plane():
    world = load_scenario_text(SMOKE.read_text(), "s.yaml", SMOKE.parent).resolve().world
    assert world.n_obstacles == 0 and world.friction is None


@pytest.mark.parametrize(
    ("world", "path", "needle"),
    [
        (
            {"obstacles": [{"shape": "box", "center": [30, 0], "size": [0, 1]}]},
            "world.obstacles[0].size[0]",
            "must be > 0",
        ),
        (
            {"obstacles": [{"shape": "cylinder", "center": [30, 0], "radius": -1}]},
            "world.obstacles[0].radius",
            "must be > 0",
        ),
        (
            {"obstacles": [{"shape": "wall", "points": [[30, 0]], "thickness": 1}]},
            "world.obstacles[0].points",
            "at least 2",
        ),
        (
            {"obstacles": [{"shape": "wall", "points": [[30, 0], [30, 0]], "thickness": 1}]},
            "world.obstacles[0].points[1]",
            "the same point",
        ),
        (
            {"obstacles": [{"shape": "cone", "center": [30, 0]}]},
            "world.obstacles[0].shape",
            "'box'",
        ),
        (
            {"obstacles": [{"shape": "box", "center": [30, 0], "size": [1, 1], "colour": 1}]},
            "world.obstacles[0].colour",
            "",
        ),
        ({"arena": {"min": [0, 0], "max": [-1, 5]}}, "world.arena.max", "max > min"),
        ({"arena": {"min": [-3, -30], "max": [40, 30]}}, "world.arena", "robot 2 (robot_02)"),
        ({"floor": {"friction": 0}}, "world.floor.friction", "must be > 0"),
    ],
)
def test_bad_worlds_name_the_field(world, path, needle):
    message = _error(world)
    assert f": {path}: " in message
    assert needle in message


def test_a_robot_starting_on_an_obstacle_is_named_with_the_obstacle():
    far = {"shape": "cylinder", "center": [0.0, 0.0], "radius": 1.0}
    touching = {"obstacles": [far, {"shape": "cylinder", "center": [6.0, -3.6], "radius": 0.5}]}
    message = _error(touching)
    assert ": world.obstacles[1]: robot 1 (robot_01) starts at [4.6, -3.6], 0.9 m from " in message
    assert "R_lo = 1.8 m" in message
    inside = {"obstacles": [{"shape": "box", "center": [-5.8, -2.4], "size": [1, 1]}]}
    assert "robot 2 (robot_02) starts at [-5.8, -2.4], inside world.obstacles[0] (box)" in _error(
        inside
    )
    # the arena walls count as obstacles: a safety disc must be clear of them too
    assert "arena x_min" in _error({"arena": {"min": [-7.0, -20], "max": [40, 20]}})


def _mjcf(tmp_path: Path, body: str) -> Path:
    path = tmp_path / "scene.xml"
    path.write_text(f'<mujoco><compiler angle="radian"/><worldbody>{body}</worldbody></mujoco>')
    return path


def test_include_reads_static_boxes_and_cylinders(tmp_path: Path):
    _mjcf(
        tmp_path,
        '<body pos="20 0 0" euler="0 0 0.5"><geom type="box" size="1 2 0.5"/></body>'
        '<geom name="post" type="cylinder" size="0.4 1" pos="25 5 1"/>'
        '<geom type="sphere" size="3" contype="0" conaffinity="0"/>',
    )
    world = _load({"include": "scene.xml"}, tmp_path).resolve().world
    assert len(world.boxes) == 1 and len(world.discs) == 1
    assert np.allclose(world.boxes.center[0], [20, 0]) and np.isclose(world.boxes.yaw[0], 0.5)
    assert np.allclose(world.boxes.half[0], [1, 2]) and world.discs.radius[0] == pytest.approx(0.4)
    assert world.names[world.discs.owner[0]] == "world.include post"


@pytest.mark.parametrize(
    ("body", "needle"),
    [
        (
            '<body><joint type="slide"/><geom type="box" size="1 1 1" pos="30 0 0"/></body>',
            "1 joints",
        ),
        ('<geom type="sphere" size="1" pos="30 0 0"/>', "is a sphere"),
        ('<geom type="box" size="1 1 1" pos="30 0 0" euler="0.3 0 0"/>', "tilted"),
        ('<geom type="plane" size="1 1 1"/>', "is a plane"),
        ("", "no collision geom"),
        ("<geom type='box'", "XML"),
    ],
)
def test_include_must_be_static_box_and_cylinder_geoms(tmp_path: Path, body, needle):
    _mjcf(tmp_path, body)
    message = _error({"include": "scene.xml"}, tmp_path)
    assert ": world.include: scene.xml: " in message and "only static box" in message
    assert needle.lower() in message.lower()


def test_include_missing_or_not_mjcf(tmp_path: Path):
    assert "no such file" in _error({"include": "nowhere.xml"}, tmp_path)
    (tmp_path / "robot.urdf").write_text("<robot/>")
    assert "not an MJCF file" in _error({"include": "robot.urdf"}, tmp_path)


def test_the_command_refuses_a_bad_world_with_exit_2_and_one_line(tmp_path: Path):
    path = tmp_path / "bad.yaml"
    path.write_text(_text({"obstacles": [{"shape": "cylinder", "center": [0, 5], "radius": 1}]}))
    done = subprocess.run(
        [sys.executable, "-m", "formation_ctrl.cli", "run", str(path), "--check"],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        timeout=300,
    )
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and "world.obstacles[0]: robot 0 (robot_00)" in lines[0]
    assert "Traceback" not in done.stderr and not list(tmp_path.glob("*.rrd"))


def test_the_schema_documents_world():
    from formation_ctrl.scenario import scenario_json_schema

    text = textwrap.shorten(str(scenario_json_schema()), 10**9)
    for key in ("BoxObstacle", "CylinderObstacle", "WallObstacle", "Arena", "Floor"):
        assert key in text
