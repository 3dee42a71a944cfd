"""formation_ctrl.plants.memory: a MuJoCo world whose data cannot fit in memory is refused
with one line before MuJoCo tries to allocate it (``run --check`` of 10 000 robots ran
MuJoCo out of memory)."""

from __future__ import annotations

import numpy as np
import pytest

from formation_ctrl.errors import ConfigError
from formation_ctrl.plants import memory
from formation_ctrl.plants.mujoco import MujocoPlant, build_world
from formation_ctrl.plants.planar import PlanarPlant

POSE0 = np.array([[0.0, 0.0, 0.0], [10.0, 0.0, 0.0], [20.0, 0.0, 0.0]])


def test_the_prediction_from_small_worlds_bounds_the_real_need() -> None:
    """The quadratic through 16, 32 and 64 robots predicts the arena of 128 from above,
    within 10 % (it is what large teams are refused on: conservatively)."""
    sizes = [memory.reserved_bytes(build_world(k).compile()) for k in (16, 32, 64, 128)]
    fit = np.polyfit([16, 32, 64], sizes[:3], 2)
    assert sizes[3] <= np.polyval(fit, 128) <= 1.1 * sizes[3]
    assert sizes[3] > 2.05 * sizes[2]  # faster than N: the N^2 term


@pytest.mark.parametrize("plant", [MujocoPlant, PlanarPlant])
@pytest.mark.parametrize("probe", [True, False], ids=["predicted", "compiled"])
def test_a_world_that_does_not_fit_is_refused(plant, probe, monkeypatch) -> None:
    monkeypatch.setattr(memory, "available_bytes", lambda: 1_000_000)
    if probe:
        monkeypatch.setattr(memory, "PROBE_ABOVE", 2)
    with pytest.raises(ConfigError, match=r"world of 3 robots: MuJoCo would reserve .* GB"):
        plant(POSE0)


def test_available_memory_is_read() -> None:
    have = memory.available_bytes()
    assert have is None or have > 0
