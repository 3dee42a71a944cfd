"""Bring your own robot: a scenario names a URDF, the MuJoCo plant builds it (no MJCF by
hand), and six TurtleBot3 Burgers run scenarios/turtlebot3_hexagon.yaml."""

from __future__ import annotations

import math
import warnings
from pathlib import Path

import mujoco
import numpy as np
import pytest
import yaml
from conftest import ROOT, load_robot_model

from formation_ctrl.models.urdf_import import UrdfImportWarning
from formation_ctrl.plants.mujoco import MujocoPlant
from formation_ctrl.recording import read_recording, summarize
from formation_ctrl.runner import run_scenario
from formation_ctrl.scenario import load_scenario, load_scenario_text
from formation_ctrl.scenario.model_info import read_model

SCENARIOS = ROOT / "scenarios"
PAPER_XML = ROOT / "models" / "diffdrive" / "diffdrive.xml"
PAPER_URDF = ROOT / "models" / "diffdrive" / "diffdrive.urdf"
BURGER_XML = ROOT / "models" / "turtlebot3_burger" / "turtlebot3_burger.xml"
BURGER_URDF = ROOT / "models" / "turtlebot3_burger" / "turtlebot3_burger.urdf"
HEXAGON = SCENARIOS / "turtlebot3_hexagon.yaml"


@pytest.fixture(autouse=True)
def _quiet_importer():
    """The Burger's URDF lacks meshes and motor data: the importer says so every time."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UrdfImportWarning)
        yield


def _run(path: Path, model: str, horizon: float, tmp_path: Path, name: str, **top):
    data = yaml.safe_load(path.read_text())
    data["team"]["model"] = model
    data.update(top)
    sc = load_scenario_text(yaml.safe_dump(data), f"{name}.yaml", SCENARIOS).resolve(
        horizon=horizon
    )
    out = tmp_path / f"{name}.rrd"
    outcome = run_scenario(sc, out)
    return sc, outcome, read_recording(out)


def test_a_scenario_naming_the_urdf_records_the_run_of_the_mjcf(tmp_path):
    models = (("diffdrive/diffdrive.urdf", "urdf"), ("diffdrive/diffdrive.xml", "xml"))
    runs = [_run(SCENARIOS / "smoke.yaml", model, 1.0, tmp_path, name) for model, name in models]
    (sc_u, out_u, urdf), (sc_x, out_x, xml) = runs
    assert out_u.status == out_x.status == "completed"
    assert sc_u.params == sc_x.params and sc_u.torque_limit == sc_x.torque_limit == 300.0
    np.testing.assert_array_equal(sc_u.theta_hat0, sc_x.theta_hat0)
    assert urdf.time.shape == xml.time.shape and urdf.time.size > 10
    assert np.ptp(xml.pose[:, :, 0]) > 0.5  # the robots went somewhere
    for name in ("pose", "vel", "tau", "tau_requested", "theta_hat", "position_error"):
        np.testing.assert_allclose(
            getattr(urdf, name), getattr(xml, name), rtol=0, atol=1e-9, err_msg=name
        )


def test_the_plant_takes_a_urdf_or_an_mjspec_and_leaves_the_spec_alone():
    spec, params = load_robot_model(BURGER_XML)
    keys = [k.name for k in spec.keys]
    pose0 = np.array([[0.0, 0.0, 0.4], [1.0, 0.5, -2.0]])
    plants = [MujocoPlant(pose0, model_path=m, timestep=0.0005) for m in (spec, BURGER_XML)]
    assert [k.name for k in spec.keys] == keys == ["home"]
    assert plants[0].params == plants[1].params == params
    for k in range(100):
        tau = np.array([[0.6 + 0.3 * math.sin(0.1 * k), 0.5], [0.2, 0.4 * math.cos(0.05 * k)]])
        for plant in plants:
            plant.apply(tau)
            plant.advance(0.01)
    a, b = (p.read() for p in plants)
    assert np.hypot(*a.pose[0, :2]) > 0.05
    np.testing.assert_array_equal(a.pose, b.pose)
    np.testing.assert_array_equal(a.vel, b.vel)
    urdf = MujocoPlant(pose0, model_path=BURGER_URDF)
    # the source URDF has no motor: same robot, no damping
    assert urdf.params.r == params.r and urdf.params.b == params.b
    assert urdf.params.m_c == pytest.approx(params.m_c, rel=1e-12)
    assert urdf.params.d11 == urdf.params.d22 == 0.0


def test_the_scenario_reads_the_robot_the_plant_builds():
    for path in (PAPER_URDF, BURGER_URDF, BURGER_XML):
        info = read_model(path)
        plant = MujocoPlant(np.array([[1.0, 2.0, 0.7], [-3.0, 0.0, 2.9]]), model_path=path)
        assert info.params == plant.params == plant.robot_params(1), path.name


def test_the_burgers_urdf_named_directly_runs_on_mujoco(tmp_path):
    """The source URDF has no motor (d = 0, no limit): with nothing damping the wheels
    within a held period, the sampled wheel loop multiplies a speed error by 1 - L T / Mbar
    per period T, so the hexagon's 10 ms (factor -1.5 for w) diverges; 2 ms gives 0.5.
    The XL430's 1.4 N m is given in the scenario (unlimited, the start blows up)."""
    sc, outcome, data = _run(
        HEXAGON,
        "turtlebot3_burger/turtlebot3_burger.urdf",
        0.5,
        tmp_path,
        "burger_urdf",
        control_dt=0.002,
        torque_limit=1.4,
    )
    assert sc.model_paths[0] == BURGER_URDF.resolve()
    assert read_model(BURGER_URDF).torque_limit is None  # the URDF names no effort limit
    assert sc.dims.r[0] == 0.033 and sc.dims.b[0] == 0.08
    assert outcome.status == "completed", outcome.reason
    summary = summarize(data)
    assert summary["contacts"] == 0 and summary["safety_violations"] == 0
    assert np.all(np.isfinite(data.pose)) and data.time[-1] == pytest.approx(0.5)


def test_turtlebot3_hexagon_numbers_follow_from_the_robot():
    sc = load_scenario(HEXAGON).resolve()
    p = sc.params[0]
    model = mujoco.MjModel.from_xml_path(str(BURGER_XML))
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    hull = [g for g in range(model.ngeom) if model.geom_contype[g] == 2]
    corners = [
        data.geom_xpos[g][:2] + s * model.geom_size[g, :2]
        for g in hull
        for s in (np.array([1, 1]), np.array([-1, 1]))
    ]
    footprint = max(np.hypot(*c) for c in corners)
    assert footprint == pytest.approx(0.1237, abs=1e-4)
    assert footprint < sc.R_lo[0] <= footprint + 0.03
    assert float(sc.gains.a_ij) == 2 * sc.R_lo[0]
    assert sc.R_hi[0] <= 3.5 - 0.032 - footprint  # LDS-01 range from the lidar's mount
    assert sc.torque_limit == 1.4 == -model.actuator_ctrlrange[0, 0]
    v_max = p.r * 1.4 / p.d11  # the motor line: no-load speed 5.969 rad/s
    u_od = 0.1
    assert u_od == pytest.approx(0.508 * v_max, abs=1e-3)
    assert sc.gains.k0 < 1.0 / (math.pi * u_od)  # (26)
    assert u_od * (1 + math.sqrt(2) * sc.gains.k0 * u_od * math.pi / 2) < v_max
    L = float(sc.gains.L[0, 0])
    assert L < p.d11 and sc.control_dt > 4 * p.M_bar[0, 0] / p.d11  # the sampled wheel loop
    h = sc.plant_settings.timestep
    lag = max(
        max((1.0 + h / tc) ** -k - math.exp(-k * h / tc) for k in range(1, 2000))
        for tc in (p.M_bar[0, 0] / p.d11, p.M_bar[1, 1] / p.d22)
    )
    assert lag < 0.021  # the bound of tests/plants/test_agreement.py


def test_turtlebot3_hexagon_short_run_is_healthy(tmp_path):
    sc = load_scenario(HEXAGON).resolve(horizon=2.0)
    out = tmp_path / "hexagon.rrd"
    outcome = run_scenario(sc, out)
    assert outcome.status == "completed", outcome.reason
    summary = summarize(read_recording(out))
    assert summary["contacts"] == 0 and summary["safety_violations"] == 0
    assert summary["min_gap_m"] > 0.8  # 1.2 at the start, 0.9 in formation
    assert summary["peak_torque_nm"] <= 1.4 + 1e-12
    assert summary["final_position_error_m"] < 0.3  # 0.3 m at the start


def test_the_reader_finds_a_robot_by_structure_and_sums_every_body():
    """The paper's robot, renamed, with a 2 kg mast (tilted principal axes) on the chassis and
    a 0.1 kg hub off each wheel's axle: every part counted about the paper's axes."""
    from formation_ctrl.models.mjcf_xml import params_from_model
    from formation_ctrl.params import PAPER_ROBOT as P

    spec = mujoco.MjSpec.from_file(str(PAPER_XML))
    for key in list(spec.keys):
        spec.delete(key)
    spec.body("chassis").name = "base"
    c, s = math.cos(0.3), math.sin(0.3)
    mast = spec.body("base").add_body(name="mast", pos=[-0.2, 0.1, 0.5], quat=[c, s, 0.0, 0.0])
    mast.explicitinertial = True
    mast.mass, mast.ipos, mast.iquat, mast.inertia = 2.0, [0, 0, 0], [1, 0, 0, 0], [0.1, 0.2, 0.3]
    for side in ("left", "right"):
        hub = spec.body(f"{side}_wheel").add_body(name=f"{side}_hub", pos=[0.05, 0.0, 0.0])
        hub.explicitinertial = True
        hub.mass, hub.ipos, hub.iquat, hub.inertia = 0.1, [0, 0, 0], [1, 0, 0, 0], [1e-4] * 3
    got = params_from_model(spec.compile())
    # mast: rotated by 0.6 rad about x, its zz moment is 0.2 sin^2 0.6 + 0.3 cos^2 0.6
    mast_zz = 0.2 * math.sin(0.6) ** 2 + 0.3 * math.cos(0.6) ** 2
    m_c = P.m_c + 2.0
    x_c, y_c = (P.m_c * P.a - 0.4) / m_c, 0.2 / m_c
    I_c = (
        P.I_c
        + P.m_c * (P.a - x_c) ** 2
        + P.m_c * y_c**2
        + mast_zz
        + 2.0 * ((-0.2 - x_c) ** 2 + (0.1 - y_c) ** 2)
    )
    wheel_x = 0.1 * 0.05 / 1.1  # the wheel's centre of mass moves ahead with the hub
    I_m = P.I_m + 1.0 * wheel_x**2 + 1e-4 + 0.1 * (0.05 - wheel_x) ** 2
    assert got.m_c == pytest.approx(m_c, rel=1e-14) and got.a == pytest.approx(x_c, rel=1e-14)
    assert got.I_c == pytest.approx(I_c, rel=1e-13)
    assert got.m_w == pytest.approx(1.1, rel=1e-14)
    assert got.I_w == pytest.approx(P.I_w + 1e-4 + 0.1 * 0.05**2, rel=1e-13)
    assert got.I_m == pytest.approx(I_m, rel=1e-13)
    assert (got.r, got.b, got.d11, got.d22) == (P.r, P.b, P.d11, P.d22)
