"""scenarios/paper_fig4_physical.yaml: the Fig. 4 team on MuJoCo with a realistic torque limit
and control period stays healthy over its first seconds (docs/paper_on_physics.md), and the
``team.omega0: virtual`` start puts every robot at its virtual controls."""

from __future__ import annotations

import numpy as np
import yaml
from conftest import ROOT

from formation_ctrl.controllers.do2008 import team_control
from formation_ctrl.plants.ideal import varpi_from_omega
from formation_ctrl.recording import read_recording
from formation_ctrl.recording.metrics import summarize
from formation_ctrl.runner import run_scenario
from formation_ctrl.runner.start import with_initial_state
from formation_ctrl.scenario import load_scenario, load_scenario_text

PHYSICAL = ROOT / "scenarios" / "paper_fig4_physical.yaml"
PAPER = ROOT / "scenarios" / "paper_fig4.yaml"


def test_virtual_start_zeroes_the_velocity_errors_at_t0():
    data = yaml.safe_load(PAPER.read_text())
    data["team"]["omega0"] = "virtual"
    data["team"]["headings"] = {"mode": "near_alpha_phi"}
    sc = load_scenario_text(yaml.safe_dump(data), "v.yaml", PAPER.parent).resolve()
    sc0, pose0 = with_initial_state(sc)
    r, b = sc.dims.team(sc.n)
    vel0 = varpi_from_omega(sc0.omega0, r, b)
    out = team_control(
        pose0, vel0, sc.theta_hat0, sc.offsets, sc.reference.sample(0.0), sc.gains, sc.dims
    )
    # eq. (15), (34): v_ie = v_i - alpha_v_i, w_ie = w_i - alpha_w_i vanish at t0
    np.testing.assert_allclose(out.v_ie, 0.0, atol=1e-9)
    np.testing.assert_allclose(out.w_ie, 0.0, atol=1e-9)
    # and the wheels really turn: the paper start asks for up to ~600 rad/s of yaw
    assert np.max(np.abs(vel0[:, 1])) > 100.0 and np.all(vel0[:, 0] > 0.5)
    # numbers given in the file are kept as they are
    plain = load_scenario(PAPER).resolve()
    np.testing.assert_array_equal(with_initial_state(plain)[0].omega0, np.zeros((10, 2)))


def test_physical_variant_keeps_the_paper_team_and_law():
    phys = load_scenario(PHYSICAL).resolve()
    paper = load_scenario(PAPER).resolve()
    np.testing.assert_array_equal(phys.offsets, paper.offsets)
    np.testing.assert_array_equal(phys.theta_true, paper.theta_true)
    assert phys.reference.sample(7.0).q_od.tolist() == paper.reference.sample(7.0).q_od.tolist()
    assert phys.torque_limit == 300.0 and phys.control_dt >= 1e-3
    assert phys.plant == "mujoco"


def test_physical_variant_runs_healthy_on_mujoco(tmp_path):
    sc = load_scenario(PHYSICAL).resolve(horizon=3.0)
    out = tmp_path / "phys.rrd"
    outcome = run_scenario(sc, out)
    assert outcome.status == "completed", outcome.reason
    data = read_recording(out)
    s = summarize(data)
    assert s["contacts"] == 0 and s["safety_violations"] == 0
    assert s["min_gap_m"] > 0.5
    assert np.all(np.isfinite(data.tau)) and np.all(np.isfinite(data.pose))
    assert np.all(np.isfinite(data.theta_hat))
    assert s["peak_torque_nm"] <= 300.0 + 1e-9
