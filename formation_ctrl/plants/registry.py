"""Plant kinds by name (``plant.kind`` of a scenario, ``--plant``) -> their class.

Each kind is named by ``module:Class`` and imported only when a run asks for it, so that
reading this table (the scenario schema's ``PlantKind`` does) never loads scipy, numba or
MuJoCo. Every class is a :class:`~formation_ctrl.plants.base.Plant` that builds itself from
a resolved scenario (``from_scenario(sc, pose0)``); adding a plant is adding one module and
one line here.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

from formation_ctrl.errors import ConfigError

if TYPE_CHECKING:
    import numpy as np

    from formation_ctrl.plants.base import Plant
    from formation_ctrl.scenario.resolve import ResolvedScenario

PLANTS = {
    "mujoco": "formation_ctrl.plants.mujoco:MujocoPlant",
    "ideal": "formation_ctrl.plants.ideal:IdealPlant",
    "mujoco_planar": "formation_ctrl.plants.planar:PlanarPlant",
}
"""Every plant kind -> where its class lives."""

KINDS: tuple[str, ...] = tuple(PLANTS)
"""The plant kinds a scenario can name, in the order of :data:`PLANTS`."""


def plant_class(kind: str) -> type[Plant]:
    """The class of plant ``kind``; ConfigError (one line, the valid kinds) if unknown."""
    if kind not in PLANTS:
        raise ConfigError(f"unknown plant kind {kind!r}; valid kinds: {', '.join(KINDS)}")
    module, _, name = PLANTS[kind].partition(":")
    return getattr(importlib.import_module(module), name)


def make_plant(sc: ResolvedScenario, pose0: np.ndarray) -> Plant:
    """The plant of kind ``sc.plant`` built from the resolved scenario ``sc`` at the poses
    ``pose0`` (N, 3); ConfigError if the scenario cannot give it."""
    return plant_class(sc.plant).from_scenario(sc, pose0)
