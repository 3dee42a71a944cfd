"""Every registered plant kind, through the one registry (formation_ctrl.plants.registry):
it builds itself from a resolved scenario, steps, and reports contacts the same way."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

from formation_ctrl.errors import ConfigError
from formation_ctrl.plants.base import Plant, StepReport
from formation_ctrl.plants.registry import KINDS, PLANTS, make_plant, plant_class
from formation_ctrl.runner.start import with_initial_state
from formation_ctrl.scenario import load_scenario_text
from formation_ctrl.scenario.schema import PlantKind

SMOKE = Path(__file__).resolve().parents[2] / "scenarios" / "smoke.yaml"
DT = 0.01  # s: a whole number of every plant's steps


def _smoke(kind: str, world: dict | None = None):
    """scenarios/smoke.yaml on plant ``kind`` (optionally with a ``world``), resolved, and
    its initial poses."""
    spec = yaml.safe_load(SMOKE.read_text())
    if world is not None:
        spec["world"] = world
    sc = load_scenario_text(yaml.safe_dump(spec), str(SMOKE), SMOKE.parent)
    return with_initial_state(sc.resolve(plant=kind))


def test_the_schema_offers_exactly_the_registered_kinds():
    assert PlantKind.__args__ == KINDS == tuple(PLANTS)


@pytest.mark.parametrize("kind", KINDS)
def test_every_plant_builds_from_the_scenario_and_steps(kind: str) -> None:
    sc, pose0 = _smoke(kind)
    plant = make_plant(sc, pose0)
    assert isinstance(plant, plant_class(kind)) and isinstance(plant, Plant)
    start = plant.read()
    assert plant.n == sc.n and start.t == 0.0
    np.testing.assert_allclose(start.pose, pose0, atol=1e-6)
    np.testing.assert_allclose(start.omega, np.broadcast_to(sc.omega0, (sc.n, 2)), atol=1e-6)
    plant.apply(np.full((sc.n, 2), 0.05))
    report = plant.advance(DT)
    assert isinstance(report, StepReport)
    assert plant.t == pytest.approx(DT) and plant.read().t == pytest.approx(DT)
    moved = np.linalg.norm(plant.read().pose[:, :2] - pose0[:, :2], axis=1)
    assert np.all(moved > 1e-3)  # 1 m/s for 10 ms
    for pairs in (report.contacts, report.obstacle_contacts):
        assert pairs.ndim == 2 and pairs.shape[1] == 2 and pairs.dtype.kind == "i"
    assert report.contacts.shape[0] == 0  # every pair starts >= 8.9 m apart


@pytest.mark.parametrize("kind", KINDS)
def test_every_plant_reports_an_obstacle_contact_as_robot_obstacle_pairs(kind: str) -> None:
    """Robot 1 built standing on a cylinder (obstacle id 0; the scenario refuses such a
    start, the plant is given it): every plant reports the pair [1, 0] after one period,
    and no other."""
    world = {"obstacles": [{"shape": "cylinder", "center": [20.0, 0.0], "radius": 0.5}]}
    sc, pose0 = _smoke(kind, world)
    pose0 = pose0.copy()
    pose0[1, :2] = [20.0, 0.0]
    plant = make_plant(sc, pose0)
    plant.apply(np.zeros((sc.n, 2)))
    report = plant.advance(DT)
    assert report.obstacle_contacts.tolist() == [[1, 0]]


def test_an_unknown_kind_names_the_valid_ones():
    with pytest.raises(ConfigError, match="unknown plant kind 'gazebo'; valid kinds: mujoco"):
        plant_class("gazebo")
