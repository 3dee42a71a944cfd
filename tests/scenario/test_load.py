"""Scenario files load, resolve to the numbers they name, and export their JSON Schema."""

from __future__ import annotations

import argparse
import json
import shutil

import numpy as np
import pytest
import yaml
from conftest import ROOT

from formation_ctrl.cli.schema import add_schema_command
from formation_ctrl.params import PAPER_ROBOT
from formation_ctrl.scenario import (
    ScenarioError,
    load_scenario,
    load_scenario_text,
    scenario_json_schema,
)
from formation_ctrl.scenario.model_info import read_model

REPO = ROOT
SCENARIOS = sorted((REPO / "scenarios").glob("*.yaml"))
PAPER = REPO / "scenarios" / "paper_fig4.yaml"
TURTLEBOT = REPO / "models" / "turtlebot3_burger" / "turtlebot3_burger.urdf"
"""The upstream TurtleBot3 URDF, kept unmodified in the repo (tests/models/test_urdf_import.py)."""


def test_the_scenarios_directory_holds_the_named_files():
    names = {p.name for p in SCENARIOS}
    assert {
        "paper_fig4.yaml",
        "paper_fig4_ideal.yaml",
        "smoke.yaml",
        "hexagon_circle.yaml",
        "swap_rows_20.yaml",
        "mixed_radii.yaml",
    } <= names


@pytest.mark.parametrize("path", SCENARIOS, ids=lambda p: p.name)
def test_every_scenario_loads_and_resolves(path):
    run = load_scenario(path).resolve()
    n = run.n
    assert run.pose0.shape == (n, 3)
    assert run.omega0 is None or run.omega0.shape == (n, 2)  # None: team.omega0: virtual
    assert run.offsets.shape == (n, 2) and run.theta_hat0.shape == (n, 8)
    assert run.a_ij.shape == (n, n) and run.b_ij.shape == (n, n)
    assert len(run.names) == len(set(run.names)) == n
    assert np.all(np.isfinite(run.pose0)) and np.all(np.isfinite(run.theta_hat0))
    assert run.u_od_bounds[0] > 0.0
    assert run.text == path.read_text()
    if run.paper_law:  # (26) holds with its margin; other kinds have no gains
        assert run.gains.k0 < 1.0 / (2.0 * run.gains.psi_fn.rho_1 * run.u_od_bounds[1])
    else:
        assert run.gains is None
    every = run.reference.sample(0.5 * run.horizon)
    assert every.u_od > 0.0


def test_paper_scenario_is_section_v_exactly():
    run = load_scenario(PAPER).resolve()
    i = np.arange(10)
    R0 = np.where(i < 6, 9.0, 5.0)
    angle = i * 2.0 * np.pi / 6.0
    np.testing.assert_allclose(run.pose0[:, 0], R0 * np.sin(angle), atol=1e-12)
    np.testing.assert_allclose(run.pose0[:, 1], R0 * np.cos(angle), atol=1e-12)
    assert np.all((run.pose0[:, 2] >= 0.0) & (run.pose0[:, 2] < 2.0 * np.pi))
    np.testing.assert_array_equal(
        run.pose0[:, 2], np.random.default_rng(0).uniform(0.0, 2.0 * np.pi, 10)
    )
    assert run.headings_mode == "drawn"
    np.testing.assert_array_equal(run.omega0, np.zeros((10, 2)))
    beta = i * 2.0 * np.pi / 10.0
    np.testing.assert_allclose(
        run.offsets, 10.0 * np.column_stack([np.sin(beta), np.cos(beta)]), atol=1e-12
    )
    np.testing.assert_array_equal(run.R_lo, np.full(10, 1.8))
    np.testing.assert_array_equal(run.R_hi, np.full(10, 5.0))
    off = ~np.eye(10, dtype=bool)
    np.testing.assert_allclose(run.a_ij[off], 3.6, rtol=1e-15)
    np.testing.assert_allclose(run.b_ij[off], 5.0, rtol=1e-15)
    g = run.gains
    assert float(g.k0) == 0.1 and float(g.k) == 2.0
    np.testing.assert_array_equal(g.L, 4.0 * np.eye(2))
    np.testing.assert_array_equal(g.Gamma, 0.2 * np.eye(8))
    assert (g.psi, g.bump, g.p) == ("arctan", "polynomial", 4)
    # True Theta of the paper's robot (platform-notes.md), halved: theta_hat(0) = Theta / 2.
    theta = np.array([0.10125, 10.0, 0.0, 0.365, 0.405, 0.0, 10.0, 0.85235])
    np.testing.assert_allclose(
        run.theta_hat0, np.tile(theta / 2.0, (10, 1)), rtol=1e-12, atol=1e-15
    )
    np.testing.assert_allclose(run.theta_true[0], PAPER_ROBOT.Theta, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(run.dims.team(10)[0], 0.15)
    np.testing.assert_allclose(run.dims.team(10)[1], 0.5)
    np.testing.assert_allclose(run.u_od_bounds, (2.0, 2.0 * np.sqrt(2.0)), rtol=1e-9)
    s = run.reference.sample(5.0)
    np.testing.assert_allclose(s.q_od, [10.0, 10.0 * np.sin(1.0)], rtol=1e-12)
    assert (run.horizon, run.seed, run.plant) == (60.0, 0, "mujoco")
    assert run.control_dt == 0.002 and run.plant_settings.timestep == 0.002
    assert run.torque_limit == 300.0  # the model's ctrlrange
    assert run.adaptation.enabled and not run.adaptation.freeze_while_saturated


def test_paper_ideal_file_equals_the_paper_file_with_plant_ideal():
    ideal = load_scenario(REPO / "scenarios" / "paper_fig4_ideal.yaml").resolve()
    override = load_scenario(PAPER).resolve(plant="ideal")
    for name in ("pose0", "omega0", "offsets", "R_lo", "R_hi", "theta_hat0"):
        np.testing.assert_array_equal(getattr(ideal, name), getattr(override, name))
    assert ideal.plant == override.plant == "ideal"
    assert ideal.control_dt is override.control_dt is None
    assert ideal.torque_limit is override.torque_limit is None
    assert ideal.plant_settings == override.plant_settings
    assert ideal.plant_settings.mode == "continuous"


def test_overrides_of_seed_horizon_and_plant():
    sc = load_scenario(PAPER)
    run = sc.resolve(seed=7, horizon=10.0, plant="ideal")
    assert (run.seed, run.horizon, run.plant) == (7, 10.0, "ideal")
    np.testing.assert_array_equal(
        run.pose0[:, 2], np.random.default_rng(7).uniform(0, 2 * np.pi, 10)
    )
    assert not np.array_equal(run.pose0[:, 2], sc.resolve().pose0[:, 2])
    assert sc.resolve(plant="mujoco").plant == "mujoco"
    for bad in ({"seed": -1}, {"plant": "gazebo"}, {"horizon": 0.0}, {"horizon": 1e9}):
        with pytest.raises(ScenarioError) as err:
            sc.resolve(**bad)
        assert "\n" not in str(err.value) and str(PAPER) in str(err.value)


def test_horizon_override_rechecks_the_reference():
    data = yaml.safe_load(PAPER.read_text())
    data["horizon"] = 30.0
    data["reference"] = {
        "kind": "waypoints", "waypoints": [[0, 0], [40, 0], [80, 10], [120, 0]], "speed": 2.0
    }  # fmt: skip
    sc = load_scenario_text(yaml.safe_dump(data), "wp.yaml", PAPER.parent)
    assert sc.resolve().horizon == 30.0
    with pytest.raises(ScenarioError, match=r"^wp\.yaml: reference: .*defined on"):
        sc.resolve(horizon=100.0)


def test_mixed_radii_defaults_are_section_v_pair_rules():
    run = load_scenario(REPO / "scenarios" / "mixed_radii.yaml").resolve()
    R_lo, R_hi = run.R_lo, run.R_hi
    np.testing.assert_array_equal(R_lo, [1.5, 1.8, 2.0, 1.6, 2.2, 1.8])
    np.testing.assert_array_equal(run.a_ij, R_lo[:, None] + R_lo[None, :])
    np.testing.assert_array_equal(run.b_ij, np.minimum(R_hi[:, None], R_hi[None, :]))
    assert run.names[0] == "scout"


def test_swap_rows_offsets_put_each_row_where_the_other_started():
    run = load_scenario(REPO / "scenarios" / "swap_rows_20.yaml").resolve()
    q0 = run.pose0[:, :2]
    start = run.reference.sample(0.0).q_od
    desired = start + run.offsets
    np.testing.assert_allclose(desired[:10], q0[10:], atol=1e-12)
    np.testing.assert_allclose(desired[10:], q0[:10], atol=1e-12)


def test_model_reader_measures_the_paper_robot_from_its_mjcf():
    info = read_model(REPO / "models" / "diffdrive" / "diffdrive.xml")
    assert info.kind == "mjcf" and info.torque_limit == 300.0
    for name in ("r", "b", "a", "m_c", "m_w", "I_c", "I_w", "I_m", "d11", "d22"):
        assert getattr(info.params, name) == pytest.approx(getattr(PAPER_ROBOT, name), rel=1e-12)


def test_model_reader_reads_a_third_party_urdf():
    info = read_model(TURTLEBOT)
    # TurtleBot3 Burger: wheels of radius 0.033 m at y = +-0.08 m, no damping, no limits.
    assert info.kind == "urdf" and info.torque_limit is None
    assert info.params.r == pytest.approx(0.033) and info.params.b == pytest.approx(0.08)
    assert info.params.m_w == pytest.approx(0.028499, rel=1e-4)
    assert info.params.d11 == info.params.d22 == 0.0


def test_model_paths_are_relative_to_the_file_or_models_dir(tmp_path):
    shutil.copy(REPO / "models" / "diffdrive" / "diffdrive.xml", tmp_path / "bot.xml")
    text = PAPER.read_text().replace("model: diffdrive/diffdrive.xml", "model: bot.xml")
    (tmp_path / "local.yaml").write_text(text)
    run = load_scenario(tmp_path / "local.yaml").resolve()
    assert run.model_paths[0] == (tmp_path / "bot.xml").resolve()
    data = yaml.safe_load(PAPER.read_text())
    data["team"]["model"] = str(TURTLEBOT)
    run = load_scenario_text(yaml.safe_dump(data), "tb.yaml", tmp_path).resolve()
    np.testing.assert_allclose(run.theta_hat0, 0.5 * run.theta_true)
    assert run.theta_true[0, 1] == 0.0  # no wheel damping in the URDF


def test_yaml_1_2_floats_and_defaults():
    text = PAPER.read_text().replace("    timestep: 0.002", "    timestep: 2e-3")
    run = load_scenario_text(text, "f.yaml", PAPER.parent).resolve()
    assert run.plant_settings.timestep == 0.002
    assert run.faults.nan == "stop" and run.faults.contact == "record"
    assert run.sensing.position_sigma == 0.0 and run.sensing.delay_ticks == 0


def test_adaptation_frozen_control_experiment():
    data = yaml.safe_load(PAPER.read_text())
    data["team"]["theta_hat0"] = {"fraction": 1.0}
    data["adaptation"] = {"enabled": False}
    run = load_scenario_text(yaml.safe_dump(data), "frozen.yaml", PAPER.parent).resolve()
    np.testing.assert_allclose(run.theta_hat0, run.theta_true)
    assert run.adaptation.enabled is False


def test_omega0_virtual_is_left_to_the_runner_and_misspellings_are_refused():
    data = yaml.safe_load(PAPER.read_text())
    data["team"]["omega0"] = "virtual"
    run = load_scenario_text(yaml.safe_dump(data), "v.yaml", PAPER.parent).resolve()
    assert run.omega0 is None
    data["team"]["omega0"] = "virtul"
    with pytest.raises(ScenarioError, match=r"team\.omega0"):
        load_scenario_text(yaml.safe_dump(data), "v.yaml", PAPER.parent)


def test_json_schema_exports_every_top_level_key():
    schema = scenario_json_schema()
    json.dumps(schema)
    props = set(schema["properties"])
    assert {
        "name",
        "seed",
        "horizon",
        "team",
        "formation",
        "reference",
        "gains",
        "plant",
        "control_dt",
        "torque_limit",
        "adaptation",
        "sensing",
        "faults",
        "record",
        "controller",
    } <= props
    assert set(schema["required"]) == {"name", "horizon", "team", "formation", "reference"}
    assert schema["additionalProperties"] is False
    assert all(
        d.get("additionalProperties") is False
        for d in schema["$defs"].values()
        if "properties" in d
    )


def test_schema_subcommand_prints_the_schema(capsys, tmp_path):
    parser = argparse.ArgumentParser()
    add_schema_command(parser.add_subparsers(dest="command"))
    args = parser.parse_args(["schema"])
    assert args.handler(args) == 0
    assert json.loads(capsys.readouterr().out) == scenario_json_schema()
    out = tmp_path / "s.json"
    args = parser.parse_args(["schema", "-o", str(out)])
    assert args.handler(args) == 0 and json.loads(out.read_text()) == scenario_json_schema()


def test_the_largest_team_loads_without_n_squared_memory():
    data = yaml.safe_load(PAPER.read_text())
    grid = {"generator": "grid", "columns": 100, "spacing": 6.0, "row_spacing": 6.0}
    data["team"].update(count=10_000, positions=grid)
    data["formation"]["offsets"] = {**grid, "origin": [-300.0, -300.0]}
    run = load_scenario_text(yaml.safe_dump(data), "big.yaml", PAPER.parent).resolve()
    assert run.n == 10_000 and run.a_ij.shape == (10_000, 10_000)
    assert run.a_ij.strides == (0, 0) and float(run.gains.a_ij) == 3.6  # a view, not 800 MB
    data["team"]["positions"] = {**grid, "spacing": 3.0}
    with pytest.raises(
        ScenarioError, match=r"big\.yaml: team\.positions: robots 0 and 1 start 3 m"
    ):
        load_scenario_text(yaml.safe_dump(data), "big.yaml", PAPER.parent)


def test_model_reader_agrees_with_the_mujoco_plant_reader():
    import mujoco

    from formation_ctrl.plants.mujoco import robot_params

    path = REPO / "models" / "diffdrive" / "diffdrive.xml"
    assert read_model(path).params == robot_params(mujoco.MjModel.from_xml_path(str(path)))


def test_the_paper_robots_urdf_reads_as_the_paper_robot():
    info = read_model(REPO / "models" / "diffdrive" / "diffdrive.urdf")
    assert info.kind == "urdf"
    for name in ("r", "b", "a", "m_c", "m_w", "I_c", "I_w", "I_m", "d11", "d22"):
        assert getattr(info.params, name) == pytest.approx(getattr(PAPER_ROBOT, name), rel=1e-9)
