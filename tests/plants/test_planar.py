"""The planar velocity-level MuJoCo plant (formation_ctrl.plants.planar, models/planar_model.py):
the paper's robot, its agreement with eq. (5) of [Do2008], contacts, and a scenario run."""

from __future__ import annotations

import math
import subprocess
import sys

import mujoco
import numpy as np
import pytest
from conftest import ROOT
from hypothesis import given, settings
from hypothesis import strategies as st

from benchmarks.agreement import PROFILES, Agreement, compare
from formation_ctrl.errors import ConfigError
from formation_ctrl.models.planar_model import chassis_inertial, planar_spec
from formation_ctrl.params import PAPER_ROBOT
from formation_ctrl.plants.base import Plant
from formation_ctrl.plants.ideal import IdealPlant, varpi_from_omega
from formation_ctrl.plants.mujoco import DEFAULT_MODEL, robot_params, robot_prefix
from formation_ctrl.plants.planar import PlanarPlant
from formation_ctrl.recording.reader import read_recording
from formation_ctrl.runner import run_scenario
from formation_ctrl.scenario import load_scenario_text

P = PAPER_ROBOT
TEST_PROFILES = PROFILES  # within and beyond traction: the planar model never slips
MEASURED_CLOSED_LOOP_GAP = 3.8e-4  # m: smoke.yaml, 1 s, planar vs eq. (5) sampled


def _backward_euler_step_error(h: float, tau: float) -> float:
    """Largest gap between backward Euler and the exact unit-step response of x' = (1 - x)/tau."""
    return max((1.0 + h / tau) ** -k - math.exp(-k * h / tau) for k in range(1, 5000))


def _planar_robot() -> mujoco.MjModel:
    return planar_spec(mujoco.MjModel.from_xml_path(str(DEFAULT_MODEL))).compile()


_PLANAR_ROBOT = _planar_robot()


# --- the model --------------------------------------------------------------------------


def test_planar_model_holds_the_papers_constants() -> None:
    m = _planar_robot()
    contact = mujoco.MjModel.from_xml_path(str(DEFAULT_MODEL))
    chassis = m.body("chassis").id
    assert m.nbody == 2 and m.nv == 3 and m.ntendon == 3 and m.nu == 2
    assert m.body_mass[chassis] == P.m == 32.0
    x_G = m.body_ipos[chassis, 0]
    assert x_G == pytest.approx(P.m_c * P.a / P.m, rel=1e-15)
    yaw_about_P0 = m.body_inertia[chassis, 2] + m.body_mass[chassis] * x_G**2
    assert yaw_about_P0 == pytest.approx(P.I, rel=1e-14) and P.I == pytest.approx(18.83)
    assert chassis_inertial(P) == (m.body_mass[chassis], x_G, m.body_inertia[chassis, 2])
    for name, d_kk in (("right_wheel", P.d11), ("left_wheel", P.d22)):
        t = m.tendon(name).id
        assert m.tendon_damping[t] == d_kk and m.tendon_armature[t] == P.I_w
        a = m.actuator(name)
        assert a.trntype[0] == mujoco.mjtTrn.mjTRN_TENDON and a.trnid[0] == t
        assert a.gear[0] == 1.0 and list(a.ctrlrange) == [-300.0, 300.0]
    assert m.tendon_damping[m.tendon("lateral").id] == 1e6
    hull, source = m.geom("hull"), contact.geom("hull")
    np.testing.assert_array_equal(hull.size, source.size)
    np.testing.assert_allclose(hull.pos, source.pos, atol=1e-15)
    assert (hull.contype[0], hull.conaffinity[0]) == (2, 2) and m.ngeom == 1  # hulls only
    assert np.all(m.opt.gravity == 0.0)


def _rolling_jacobian(phi: float) -> np.ndarray:
    """G (3, 2): [xdot, ydot, phidot] of P0 rolling without slip at wheel speeds omega, eq. (4)."""
    return np.array(
        [
            [0.5 * P.r * np.cos(phi)] * 2,
            [0.5 * P.r * np.sin(phi)] * 2,
            [0.5 * P.r / P.b, -0.5 * P.r / P.b],
        ]
    )


@settings(max_examples=60, deadline=None)
@given(st.floats(-20.0, 20.0), st.floats(-30.0, 30.0), st.floats(-30.0, 30.0))
def test_rolling_mass_matrix_and_coriolis_are_the_papers(phi: float, w1: float, w2: float) -> None:
    """Eq. (1)-(3) of [Do2008] from the compiled planar model restricted to rolling, at any
    heading and wheel speeds: G^T M G = [[m11, m12], [m12, m11]] (the tendon armature adds
    I_w to m11) and G^T (M G_dot omega + bias) = C omega with c = r^2 m_c a / (2 b)."""
    m = _PLANAR_ROBOT
    omega = np.array([w1, w2])
    c, s = np.cos(phi), np.sin(phi)  # tendons right (x y yaw), left (x y yaw), lateral (x y)
    m.wrap_prm[[0, 1, 3, 4, 6, 7]] = [c / P.r, s / P.r, c / P.r, s / P.r, -s, c]
    d = mujoco.MjData(m)
    d.qpos[:] = [1.0, -2.0, phi]
    G = _rolling_jacobian(phi)
    d.qvel[:] = G @ omega
    mujoco.mj_forward(m, d)
    np.testing.assert_allclose(d.ten_velocity[:2], omega, rtol=1e-13, atol=1e-13)  # eq. (4)
    assert abs(d.ten_velocity[2]) < 1e-13  # no lateral velocity
    M = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, M)
    M_red = G.T @ M @ G
    np.testing.assert_allclose(M_red, [[P.m11, P.m12], [P.m12, P.m11]], rtol=0, atol=1e-12)
    w = 0.5 * P.r * (omega[0] - omega[1]) / P.b
    G_dot = np.zeros_like(G)
    G_dot[0:2, :] = w * 0.5 * P.r * np.array([[-np.sin(phi)] * 2, [np.cos(phi)] * 2])
    coriolis = G.T @ (M @ G_dot @ omega + d.qfrc_bias)
    C = np.array([[0.0, P.c * w], [-P.c * w, 0.0]])  # eq. (2)
    np.testing.assert_allclose(coriolis, C @ omega, rtol=1e-9, atol=1e-10)


def test_euler_and_rk4_are_refused() -> None:
    for integrator in ("euler", "rk4"):
        with pytest.raises(ConfigError, match="Euler and RK4 diverge"):
            PlanarPlant(np.zeros((1, 3)), integrator=integrator)
    plant = PlanarPlant(np.zeros((1, 3)), integrator="discrete")
    assert plant.model.opt.integrator == mujoco.mjtIntegrator.mjINT_DISCRETE


# --- the plant --------------------------------------------------------------------------


def test_starts_rolling_at_the_given_speeds_with_names_of_the_contact_model() -> None:
    n = 101  # three-digit prefixes
    idx = np.arange(n)
    pose0 = np.stack([5.0 * (idx % 11), 5.0 * (idx // 11), np.linspace(-6.0, 6.0, n)], axis=1)
    omega0 = np.stack([np.linspace(-3.0, 4.0, n), np.linspace(2.0, 1.0, n)], axis=1)
    plant = PlanarPlant(pose0, omega0=omega0)
    assert isinstance(plant, Plant) and plant.n == n and plant.t == 0.0
    m = plant.model
    for i in (0, 50, n - 1):
        prefix = robot_prefix(i, n)
        assert m.body(prefix + "chassis").id == plant.index.chassis[i]
        assert m.actuator(prefix + "left_wheel").id == plant.index.ctrl[i, 1]
        assert {m.geom(g).name for g in plant.robot_geoms(i)} == {prefix + "hull"}
        assert plant.robot_params(i) == P
    s = plant.read()
    np.testing.assert_array_equal(s.pose, pose0)
    np.testing.assert_allclose(s.omega, omega0, rtol=1e-14, atol=1e-14)
    np.testing.assert_allclose(s.vel, varpi_from_omega(omega0, P.r, P.b), atol=1e-14)
    np.testing.assert_allclose(s.body_vel[:, [0, 2]], s.vel, atol=1e-14)
    assert np.all(np.abs(s.body_vel[:, 1]) < 1e-14)
    np.testing.assert_allclose(plant.data.ten_velocity[_tendons(plant)], omega0, atol=1e-13)
    same = PlanarPlant(pose0, vel0=s.vel)
    np.testing.assert_allclose(same.read().omega, omega0, atol=1e-13)


def _tendons(plant: PlanarPlant) -> np.ndarray:
    return plant.model.actuator_trnid[plant.index.ctrl, 0]


def test_heading_is_continuous_and_follows_the_ideal_plant() -> None:
    """Spinning at 3 rad/s for 3 s: the hinge angle passes 2 pi without a wrap."""
    vel0 = np.array([[0.0, 3.0]])
    tau = np.array([[100.0, -100.0]])
    plant, ideal = PlanarPlant(np.zeros((1, 3)), vel0=vel0), IdealPlant(P, np.zeros((1, 3)), vel0)
    headings = []
    for p in (plant, ideal):
        p.apply(tau)
    for _ in range(300):
        plant.advance(0.01)
        ideal.advance(0.01)
        headings.append(plant.read().pose[0, 2])
    a, b = plant.read(), ideal.read()
    assert a.pose[0, 2] > 2.5 * np.pi and np.all(np.diff(headings) > 0.0)
    assert abs(a.pose[0, 2] - b.pose[0, 2]) < 1e-4  # measured 3.2e-5 rad
    assert np.hypot(*(a.pose[0, :2] - b.pose[0, :2])) < 5e-4  # measured 0.19 mm
    np.testing.assert_allclose(a.vel, b.vel, atol=1e-4)  # measured 3.2e-5 m/s
    # the heading coefficients are one step old: lateral slip ~ v w h = 0.54 mm/s
    assert abs(a.body_vel[0, 1]) == pytest.approx(a.vel[0, 0] * a.vel[0, 1] * 0.002, rel=0.05)


def test_advance_needs_whole_timesteps_and_reports_warnings_by_name() -> None:
    plant = PlanarPlant(np.zeros((1, 3)), timestep=0.001, torque_limit=math.inf)
    assert plant.timestep == 0.001
    plant.advance(0.003)
    assert plant.t == pytest.approx(0.003)
    with pytest.raises(ConfigError, match=r"whole multiple of the timestep 0\.001"):
        plant.advance(0.0025)
    plant.apply(np.array([[1e30, 0.0]]))
    assert "mjWARN_BADCTRL" in plant.advance(0.01).warnings
    plant.apply(np.zeros((1, 2)))
    assert plant.advance(0.01).warnings == ()
    with pytest.raises(ConfigError, match="pose0"):
        PlanarPlant(np.zeros(3))


def test_torque_limit_defaults_to_the_models_range() -> None:
    tau = np.array([[1000.0, -1000.0]])
    for limit, expect in ((None, 300.0), (50.0, 50.0), (math.inf, 1000.0)):
        plant = PlanarPlant(np.zeros((1, 3)), torque_limit=limit)
        plant.apply(tau)
        plant.advance(0.002)
        np.testing.assert_allclose(plant.data.actuator_force, [expect, -expect])


def test_two_robots_driven_into_each_other_touch_and_the_pair_is_reported() -> None:
    """Head-on at 1 m/s each: the hulls (radius 1.0206 m about P_c, a = 0.3 m ahead of P0)
    meet when P0 are 2 (1.0206 + 0.3) = 2.64 m apart."""
    pose0 = np.array([[0.0, 0.0, 0.0], [4.0, 0.0, np.pi], [0.0, 20.0, 0.0]])
    plant = PlanarPlant(pose0, vel0=np.array([[1.0, 0.0], [1.0, 0.0], [1.0, 0.0]]))
    plant.apply(np.full((3, 2), 100.0))  # v -> r (tau1 + tau2) / (2 d) = 1.5 m/s
    seen = []
    for _ in range(150):
        report = plant.advance(0.01)
        assert report.warnings == ()
        seen.append(report.contacts)
    touching = [c for c in seen if c.size]
    assert touching and all(c.tolist() == [[0, 1]] for c in touching)
    assert seen[0].size == 0  # 4 m apart at the start
    gap = np.hypot(*(plant.read().pose[0, :2] - plant.read().pose[1, :2]))
    assert gap == pytest.approx(2.0 * (1.0206207261596576 + P.a), abs=0.03)
    assert plant.read().pose[2, 0] > 2.0  # the third robot rolled on, untouched


# --- agreement with eq. (5) -------------------------------------------------------------


@pytest.fixture(scope="module")
def default() -> dict[str, Agreement]:
    return {p.name: compare(p, plant="mujoco_planar") for p in TEST_PROFILES}


@pytest.fixture(scope="module")
def half_step() -> dict[str, Agreement]:
    return {p.name: compare(p, plant="mujoco_planar", timestep=0.001) for p in TEST_PROFILES}


@pytest.mark.parametrize("profile", TEST_PROFILES, ids=lambda p: p.name)
def test_pose_follows_eq5_to_a_millimetre(profile, default) -> None:
    res = default[profile.name]
    # measured: 0.06 / 0.16 / 0.06 / 0.61 mm and 3.3e-5 / 1.1e-4 / 3.3e-5 / 2.2e-4 rad
    assert res.max_err_pos < 1e-3, res
    assert res.max_err_phi < 3e-4, res


@pytest.mark.parametrize("profile", TEST_PROFILES, ids=lambda p: p.name)
def test_lateral_slip_is_below_a_millimetre_per_second(profile, default) -> None:
    res = default[profile.name]
    assert res.max_lateral_slip < 1e-3, res  # measured at most 0.72 mm/s (60 N m step)
    assert res.max_longitudinal_slip == 0.0  # the wheels are the tendons: no wheel spin


def test_velocity_error_is_the_backward_euler_of_the_wheel_damping(default) -> None:
    """As on the contact model: after a torque step from rest v lags eq. (5) by
    e_BE(h, Mbar11/d) of its step, w by e_BE(h, Mbar22/d), at h = 2 ms."""
    res = default[PROFILES[0].name]
    e_v = _backward_euler_step_error(0.002, P.M_bar[0, 0] / P.d11)
    e_w = _backward_euler_step_error(0.002, P.M_bar[1, 1] / P.d11)
    assert res.rel_err_v == pytest.approx(e_v, rel=0.03)
    assert res.rel_err_w == pytest.approx(e_w, rel=0.03)
    for p in TEST_PROFILES:  # a reversal steps v by twice its peak
        assert default[p.name].rel_err_v < 2.0 * e_v + 1e-4, default[p.name]
        assert default[p.name].rel_err_w < 2.0 * e_v + 1e-4, default[p.name]


@pytest.mark.parametrize("profile", TEST_PROFILES, ids=lambda p: p.name)
def test_errors_halve_with_the_timestep(profile, default, half_step) -> None:
    """First order in the step: the model converges to eq. (5) itself."""
    a, b = default[profile.name], half_step[profile.name]
    for key in ("max_err_pos", "max_err_phi", "max_err_v", "max_err_w", "max_lateral_slip"):
        ratio = getattr(b, key) / getattr(a, key)
        if key == "max_lateral_slip" and profile is PROFILES[2]:
            continue  # 7.6e-6 m/s at the reversal, not a step effect (7.2e-6 at 1 ms)
        assert 0.4 < ratio < 0.6, (key, ratio)


# --- a scenario -------------------------------------------------------------------------


def _smoke(plant: str) -> str:
    text = (ROOT / "scenarios" / "smoke.yaml").read_text()
    assert "plant:\n  kind: mujoco\n" in text
    return text.replace(
        "plant:\n  kind: mujoco\n",
        f"plant:\n  kind: {plant}\n  ideal: {{mode: sampled, substep: 0.001}}\n",
    )


def test_scenario_on_the_planar_plant_runs_and_follows_eq5_in_closed_loop(tmp_path) -> None:
    """The smoke scenario for 1 s on the planar plant and on eq. (5) sampled alike (torques
    held over the 2 ms control period): the closed loops stay within a millimetre (measured
    0.38 mm and 0.36 mrad; the contact model, which slips under the law's first 119 N m,
    ends 18 mm and 26 mrad from eq. (5))."""
    runs = {}
    for plant in ("mujoco_planar", "ideal"):
        sc = load_scenario_text(_smoke(plant), f"smoke_{plant}.yaml", ROOT / "scenarios")
        resolved = sc.resolve(horizon=1.0)
        assert resolved.plant == plant and resolved.control_dt == 0.002
        out = tmp_path / f"{plant}.rrd"
        outcome = run_scenario(resolved, out)
        assert outcome.status == "completed", outcome
        runs[plant] = read_recording(out)
    planar, ideal = runs["mujoco_planar"], runs["ideal"]
    assert planar.plant == "mujoco_planar" and planar.time[-1] == pytest.approx(1.0)
    np.testing.assert_array_equal(planar.time, ideal.time)
    moved = np.max(np.hypot(*(planar.pose[-1, :, :2] - planar.pose[0, :, :2]).T))
    gap = np.max(np.hypot(*(planar.pose[..., :2] - ideal.pose[..., :2]).T))
    assert moved > 0.9 and gap < MEASURED_CLOSED_LOOP_GAP * 2, gap
    assert np.max(np.abs(planar.pose[..., 2] - ideal.pose[..., 2])) < 1e-3  # measured 3.6e-4


def test_cli_runs_a_planar_scenario_and_records(tmp_path) -> None:
    scenario = tmp_path / "smoke_planar.yaml"
    text = (
        _smoke("mujoco_planar")
        .replace("model: diffdrive/diffdrive.xml", f"model: {DEFAULT_MODEL}")
        .replace(
            "    timestep: 0.002\n", "    timestep: 0.002\n  mujoco_planar:\n    timestep: 0.001\n"
        )
    )
    scenario.write_text(text)
    out = tmp_path / "planar.rrd"
    run = subprocess.run(
        [
            sys.executable,
            "-m",
            "formation_ctrl.cli",
            "run",
            str(scenario),
            "-o",
            str(out),
            "--horizon",
            "0.3",
        ],
        capture_output=True,
        text=True,
    )
    assert run.returncode == 0, run.stderr
    data = read_recording(out)
    assert data.plant == "mujoco_planar" and data.status == "completed"
    assert data.time[-1] == pytest.approx(0.3) and np.all(np.isfinite(data.pose))
    assert "mujoco_planar:\n    timestep: 0.001" in data.scenario_text


def test_control_dt_must_be_a_multiple_of_the_planar_timestep() -> None:
    text = _smoke("mujoco_planar") + "\ncontrol_dt: 0.003\n"
    with pytest.raises(ConfigError, match=r"plant\.mujoco_planar\.timestep"):
        load_scenario_text(text, "bad.yaml", ROOT / "scenarios").resolve()


def test_any_robot_of_models_gets_its_planar_model_from_its_own_parameters() -> None:
    """The burger (built from its URDF) as a planar team: the same parameters the contact
    plant reads, its two primitive hull geoms, its motors' range."""
    burger = ROOT / "models" / "turtlebot3_burger" / "turtlebot3_burger.xml"
    plant = PlanarPlant(np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]]), model_path=burger)
    contact = mujoco.MjModel.from_xml_path(str(burger))
    assert plant.robot_params(1) == robot_params(contact) != P
    hulls = {
        mujoco.mj_id2name(contact, mujoco.mjtObj.mjOBJ_GEOM, g)
        for g in range(contact.ngeom)
        if contact.geom_contype[g] == 2 and contact.geom_conaffinity[g] == 2
    }
    assert {plant.model.geom(g).name for g in plant.robot_geoms(0)} == {
        robot_prefix(0, 2) + name for name in hulls
    }
    np.testing.assert_array_equal(
        plant.model.actuator_ctrlrange[plant.index.ctrl[0]], contact.actuator_ctrlrange
    )


def test_a_mesh_hull_is_refused_with_a_reason() -> None:
    spec = mujoco.MjSpec.from_file(str(DEFAULT_MODEL))
    spec.add_mesh(name="tetra", uservert=[0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1])
    spec.geom("hull").type = mujoco.mjtGeom.mjGEOM_MESH
    spec.geom("hull").meshname = "tetra"
    with pytest.raises(ConfigError, match="hull geom hull is a mjGEOM_MESH"):
        PlanarPlant(np.zeros((1, 3)), model_path=spec)


def test_replay_on_fresh_data_with_the_same_calls_is_identical() -> None:
    """Bare physics of a run (benchmarks): from ``initial_data()``, the heading coefficients
    rewritten before each ``mj_step`` as ``advance`` does, the state is bit-identical."""
    plant = PlanarPlant(np.array([[0.0, 0.0, 0.2], [4.0, 0.0, 1.0]]))
    taus = np.random.default_rng(5).uniform(-20, 20, size=(50, 2, 2)) + np.array([40.0, -40.0])
    d = plant.initial_data()
    for tau in taus:
        plant.apply(tau)
        plant.advance(0.01)
        d.ctrl[plant.index.ctrl] = tau
        for _ in range(5):
            plant.set_heading_coefficients(d)
            mujoco.mj_step(plant.model, d)
    np.testing.assert_array_equal(d.qpos, plant.data.qpos)
    np.testing.assert_array_equal(d.qvel, plant.data.qvel)
    turned = np.abs(d.qpos[plant.index.qpos[:, 2]] - [0.2, 1.0])
    assert np.all(turned > 0.3), turned  # the coefficients had to follow the headings
