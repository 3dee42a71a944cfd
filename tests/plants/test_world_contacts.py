"""Every plant reports a robot driven into a wall as a robot-obstacle contact, the same way:
[robot, obstacle id] pairs in its StepReport. MuJoCo's obstacles are static geoms with
their own contact bits (hulls hit them, wheels do not); the ideal plant detects the contact
geometrically with the hull's footprint."""

from __future__ import annotations

import subprocess
import sys

import mujoco
import numpy as np
import pytest

from formation_ctrl.models.loader import compile_robot
from formation_ctrl.params import PAPER_ROBOT
from formation_ctrl.plants.ideal import IdealPlant
from formation_ctrl.plants.mujoco import DEFAULT_MODEL, MujocoPlant, load_robot_spec
from formation_ctrl.plants.planar import PlanarPlant
from formation_ctrl.world import Boxes, Discs, StaticWorld
from formation_ctrl.world.footprint import footprint_contacts, hull_discs
from formation_ctrl.world.mujoco import OBSTACLE_CONAFFINITY, OBSTACLE_CONTYPE, geom_obstacles

WALL_X = 3.0  # the wall's face towards the robots is at x = 2.8


def _world() -> StaticWorld:
    """Obstacle 0: a wall across the path of robot 0; obstacle 1: a post far away."""
    return StaticWorld(
        names=("wall", "post"),
        boxes=Boxes(
            center=np.array([[WALL_X, 0.0]]),
            half=np.array([[0.2, 2.0]]),
            yaw=np.zeros(1),
            owner=np.array([0]),
        ),
        discs=Discs(center=np.array([[-30.0, 0.0]]), radius=np.array([0.5]), owner=np.array([1])),
    )


def _hull() -> np.ndarray:
    return hull_discs(compile_robot(load_robot_spec(DEFAULT_MODEL), "diffdrive"))


def _plant(kind: str, world: StaticWorld):
    pose0 = np.array([[0.0, 0.0, 0.0], [0.0, 8.0, 0.0]])  # robot 1 drives past the wall
    if kind == "mujoco":
        return MujocoPlant(pose0, world=world)
    if kind == "mujoco_planar":
        return PlanarPlant(pose0, world=world)
    return IdealPlant(PAPER_ROBOT, pose0, world=world, footprint=_hull())


def test_the_hull_footprint_of_the_paper_robot():
    assert np.allclose(_hull(), [[0.3, 0.0, 1.0206207261596576]])


def test_a_box_hull_is_covered_by_its_circumscribed_disc():
    spec = mujoco.MjSpec()
    body = spec.worldbody.add_body(name="chassis")
    body.add_freejoint()
    body.add_geom(
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=[0.3, 0.4, 0.1],
        pos=[0.1, 0.0, 0.2],
        contype=2,
        conaffinity=2,
        mass=1.0,
    )
    body.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.05], contype=1, conaffinity=0)
    assert np.allclose(hull_discs(spec.compile()), [[0.1, 0.0, 0.5]])


@pytest.mark.parametrize("kind", ["mujoco", "mujoco_planar", "ideal"])
def test_a_robot_driven_into_a_wall_is_reported_in_contact_with_it(kind: str):
    plant = _plant(kind, _world())
    first = None
    for _ in range(400):
        plant.apply(np.full((2, 2), 60.0))
        report = plant.advance(0.01)
        if len(report.obstacle_contacts):
            first = plant.read().pose[0, 0]
            assert report.obstacle_contacts.tolist() == [[0, 0]]
            assert len(report.contacts) == 0
            break
    assert first is not None, f"{kind}: no contact reported"
    # the hull's front (0.3 + 1.02 m ahead of P0) meets the wall's face at x = 2.8
    assert first == pytest.approx(2.8 - 0.3 - 1.0206, abs=0.05)


@pytest.mark.parametrize("kind", ["mujoco", "mujoco_planar"])
def test_the_wall_stops_a_physical_robot(kind: str):
    plant = _plant(kind, _world())
    for _ in range(500):
        plant.apply(np.full((2, 2), 60.0))
        plant.advance(0.01)
    assert plant.read().pose[0, 0] < 2.8 - 1.3  # held behind the wall, not through it
    assert plant.read().pose[1, 0] > 4.0  # robot 1 rolled on past the wall


def test_without_obstacles_the_plants_report_none():
    empty = StaticWorld()
    ideal = IdealPlant(PAPER_ROBOT, np.zeros((1, 3)), world=empty, footprint=_hull())
    for plant in (MujocoPlant(np.zeros((1, 3)), world=empty), ideal):
        plant.apply(np.full((1, 2), 60.0))
        assert plant.advance(0.01).obstacle_contacts.shape == (0, 2)


def test_obstacle_geoms_collide_with_hulls_only():
    plant = MujocoPlant(np.zeros((1, 3)), world=_world())
    m = plant.model
    ids = geom_obstacles(m)
    assert sorted(set(ids[ids >= 0].tolist())) == [0, 1]
    obstacle = ids >= 0
    assert np.all(m.geom_contype[obstacle] == OBSTACLE_CONTYPE)
    assert np.all(m.geom_conaffinity[obstacle] == OBSTACLE_CONAFFINITY)
    robot = plant.index.geom_robot >= 0
    hits = (
        (m.geom_contype[robot, None] & m.geom_conaffinity[None, obstacle])
        | (m.geom_conaffinity[robot, None] & m.geom_contype[None, obstacle])
    ) > 0
    names = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, g) for g in np.flatnonzero(robot)]
    touching = {names[k] for k in np.flatnonzero(hits.any(axis=1))}
    assert touching == {n for n in names if n.endswith("/hull")}


def test_floor_friction_sets_the_wheel_floor_contacts():
    world = StaticWorld(friction=0.3)
    plant = MujocoPlant(np.zeros((1, 3)), world=world)
    m = plant.model
    for name in ("robot_00/right_wheel", "robot_00/left_wheel", "floor"):
        g = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, name)
        assert m.geom_friction[g, 0] == pytest.approx(0.3)
    caster = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "robot_00/caster")
    assert m.geom_friction[caster, 0] == 0.0  # frictionless (condim 1) as modelled


def test_footprint_contacts_follow_the_heading():
    world = _world()
    hull = _hull()
    # facing the wall 1.5 m away: the hull (to 1.32 m ahead) stops short; 1.4 m: it touches
    assert len(footprint_contacts(np.array([[WALL_X - 0.2 - 1.5, 0.0, 0.0]]), hull, world)) == 0
    assert len(footprint_contacts(np.array([[WALL_X - 0.2 - 1.3, 0.0, 0.0]]), hull, world)) == 1
    # turned away, the same axle position is clear: the hull lies behind P0
    turned = np.array([[WALL_X - 0.2 - 1.3, 0.0, np.pi]])
    assert len(footprint_contacts(turned, hull, world)) == 0


def test_the_plants_with_their_worlds_never_import_the_controller_interface():
    code = (
        "import sys, formation_ctrl.plants.mujoco, formation_ctrl.plants.planar, "
        "formation_ctrl.plants.ideal; "
        "print(sorted(m for m in sys.modules if m.startswith('formation_ctrl.controllers')))"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "[]"
