"""The consensus baseline's defaults work (issue 11): closed loop on the ideal plant
(eq. 5 of [Do2008]) and on MuJoCo, per-robot controllers on the ideal channel
(formation_ctrl.controllers.testing.close_loop), with the teams, controller params,
control period and torque limit of scenarios/consensus_smoke.yaml and
scenarios/consensus_fig4_physical.yaml."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

from formation_ctrl.controllers.consensus import Consensus
from formation_ctrl.controllers.testing import Trace, close_loop, make_team, robot_infos
from formation_ctrl.plants.ideal import IdealPlant
from formation_ctrl.plants.mujoco import MujocoPlant
from formation_ctrl.scenario import load_scenario

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"
SOURCES = {"consensus_smoke": "smoke", "consensus_fig4_physical": "paper_fig4_physical"}
"""Each consensus scenario and the scenario whose team and start it takes."""


def _yaml(name: str) -> dict:
    return yaml.safe_load((SCENARIOS / f"{name}.yaml").read_text())


@pytest.mark.parametrize("name", sorted(SOURCES))
def test_consensus_scenarios_take_their_source_team(name):
    """The same robots, places, reference and start as the source, up to what only the
    paper's law reads (theta_hat0; headings represented near alpha_phi, whole turns)."""
    mine, source = _yaml(name), _yaml(SOURCES[name])
    assert mine["controller"]["kind"] == "consensus"
    for key in ("formation", "reference", "seed", "plant"):
        assert mine[key] == source[key], key
    team, source_team = dict(mine["team"]), dict(source["team"])
    source_team.pop("theta_hat0")
    if source_team["headings"] == {"mode": "near_alpha_phi"}:
        source_team["headings"] = {"mode": "drawn"}
    assert team == source_team


def _loop(name: str, plant_kind: str, horizon: float) -> tuple[Trace, object]:
    mine = _yaml(name)
    run = load_scenario(SCENARIOS / f"{SOURCES[name]}.yaml").resolve()
    dt, limit = mine["control_dt"], mine["torque_limit"]
    infos = robot_infos(run.offsets, run.R_hi[0], run.R_lo[0], limit, dt)
    team = make_team(Consensus, infos, mine["controller"]["params"])
    if plant_kind == "ideal":
        plant = IdealPlant(run.params[0], run.pose0, omega0=run.omega0)
    else:
        plant = MujocoPlant(
            run.pose0, omega0=run.omega0, model_path=run.model_paths[0],
            timestep=mine["plant"]["mujoco"]["timestep"], torque_limit=limit,
        )  # fmt: skip
    return close_loop(plant, team, infos, run.reference, dt, horizon), run


def _position_errors(trace: Trace, run) -> np.ndarray:
    """(T, N) |q_i - q_od - l_i| [m] (eq. 8)."""
    q_od = np.array([run.reference.sample(t).q_od for t in trace.t])
    return np.linalg.norm(trace.pose[:, :, :2] - q_od[:, None] - run.offsets[None], axis=2)


@pytest.mark.parametrize("plant_kind", ["ideal", "mujoco"])
def test_smoke_team_converges_within_30_s(plant_kind):
    trace, run = _loop("consensus_smoke", plant_kind, 30.0)
    err = _position_errors(trace, run).max(axis=1)
    assert err[0] > 0.9  # it starts about 1 m from its places
    late = trace.t >= 10.0
    assert np.all(err[late] < 0.1), f"max error after 10 s: {err[late].max():.3f} m"
    assert err[-1] < 1e-3
    assert trace.contacts.sum() == 0
    assert np.abs(trace.tau).max() <= 300.0


def test_fig4_team_from_the_physical_start_completes_on_mujoco_without_contact():
    trace, run = _loop("consensus_fig4_physical", "mujoco", 60.0)
    assert np.all(np.isfinite(trace.pose)) and np.all(np.isfinite(trace.tau))
    assert trace.contacts.sum() == 0
    q = trace.pose[:, :, :2]
    gap = np.linalg.norm(q[:, :, None] - q[:, None], axis=-1)
    gap[:, np.arange(run.n), np.arange(run.n)] = np.inf
    assert gap.min() > 2.0 * run.R_lo.max()  # safety discs never overlap
    assert np.abs(trace.tau).max() <= 300.0
    assert _position_errors(trace, run)[-1].max() < 0.01
