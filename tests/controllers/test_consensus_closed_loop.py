"""The consensus baseline's defaults work (issue 11): closed loop on the ideal plant
(eq. 5 of [Do2008]) and on MuJoCo, per-robot controllers on the ideal channel, with the
teams, controller params, control period and torque limit of scenarios/consensus_smoke.yaml
and scenarios/consensus_fig4_physical.yaml — through docs/consensus_study.py, the script
that gives docs/controllers.md its numbers."""

from __future__ import annotations

import importlib.util

import numpy as np
import pytest
from conftest import ROOT

REPO = ROOT
_spec = importlib.util.spec_from_file_location(
    "consensus_study", REPO / "docs" / "consensus_study.py"
)
study = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(study)


@pytest.mark.parametrize("name", sorted(study.SOURCES))
def test_consensus_scenarios_take_their_source_team(name):
    """The same robots, places, reference and start as the source, up to what only the
    paper's law reads (theta_hat0; headings represented near alpha_phi, whole turns)."""
    mine, source = study.scenario_yaml(name), study.scenario_yaml(study.SOURCES[name])
    assert mine["controller"]["kind"] == "consensus"
    for key in ("formation", "reference", "seed", "plant"):
        assert mine[key] == source[key], key
    team, source_team = dict(mine["team"]), dict(source["team"])
    source_team.pop("theta_hat0")
    if source_team["headings"] == {"mode": "near_alpha_phi"}:
        source_team["headings"] = {"mode": "drawn"}
    assert team == source_team
    assert mine["horizon"] >= 30.0


@pytest.mark.parametrize("plant_kind", ["ideal", "mujoco"])
def test_smoke_team_converges_within_30_s(plant_kind):
    trace, run = study.consensus_loop("consensus_smoke", plant_kind)
    err = study.position_errors(trace, run)
    assert err[0].max() > 0.9  # it starts about 1 m from its places
    settle = study.settle_time(trace, err)
    assert settle is not None and settle < 10.0, settle
    assert err[-1].max() < 1e-3
    assert trace.contacts.sum() == 0
    assert np.abs(trace.tau).max() <= 300.0


@pytest.mark.slow
def test_fig4_team_from_the_physical_start_completes_on_mujoco_without_contact():
    trace, run = study.consensus_loop("consensus_fig4_physical", "mujoco")
    assert trace.t[-1] == pytest.approx(60.0 - 0.01)
    assert np.all(np.isfinite(trace.pose)) and np.all(np.isfinite(trace.tau))
    assert trace.contacts.sum() == 0
    assert study.closest_pair(trace) > 2.0 * run.R_lo.max()  # safety discs never overlap
    assert np.abs(trace.tau).max() <= 300.0
    assert study.position_errors(trace, run)[-1].max() < 0.01
