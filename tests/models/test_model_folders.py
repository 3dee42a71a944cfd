"""models/: every robot folder checked the menagerie / mjlab / dm_control way; models/diffdrive
(the paper's robot in MJCF) also against the paper's constants."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pytest

from formation_ctrl.params import PAPER_ROBOT
from formation_ctrl.plants.mujoco import (
    DEFAULT_MODEL,
    MODEL_DIR,
    MujocoPlant,
    build_world,
    robot_params,
    robot_prefix,
)

P = PAPER_ROBOT
FOLDERS = sorted(d for d in MODEL_DIR.parent.iterdir() if d.is_dir() and d.name != "__pycache__")
SCENES = sorted(s for d in FOLDERS for s in d.glob("scene*.xml"))
ROBOTS = [d / f"{d.name}.xml" for d in FOLDERS]
WARNINGS = [mujoco.mjtWarning(i).name for i in range(mujoco.mjtWarning.mjNWARNING)]


def _robot() -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_path(str(DEFAULT_MODEL))


def test_models_holds_the_papers_robot_and_the_burger() -> None:
    assert {d.name for d in FOLDERS} >= {"diffdrive", "turtlebot3_burger"}
    readme = (MODEL_DIR / "README.md").read_text()
    assert "python -m benchmarks.agreement" in readme


@pytest.mark.parametrize("folder", FOLDERS, ids=lambda p: p.name)
def test_model_folder_has_its_files(folder: Path) -> None:
    for name in (f"{folder.name}.xml", "scene.xml", "README.md", "CHANGELOG.md"):
        assert (folder / name).is_file(), name
    assert "scene.xml" in {s.name for s in SCENES if s.parent == folder}


@pytest.mark.parametrize("robot", ROBOTS, ids=lambda p: p.parent.name)
def test_mjcf_style(robot: Path) -> None:
    spec = mujoco.MjSpec.from_file(str(robot))
    assert spec.compiler.degree == 0 and spec.compiler.autolimits
    assert spec.find_default("visual") is not None and spec.find_default("collision") is not None
    assert all(j.name.endswith("_joint") for j in spec.joints)
    assert [a.name for a in spec.actuators] == ["right_wheel", "left_wheel"]
    for act in spec.actuators:
        assert act.target == act.name + "_joint"
    assert [k.name for k in spec.keys] == ["home"]
    text = robot.read_text().splitlines()
    assert all((len(l) - len(l.lstrip(" "))) % 2 == 0 for l in text), "2-space indentation"


@pytest.mark.parametrize("scene", SCENES, ids=lambda p: f"{p.parent.name}/{p.name}")
def test_scene_steps_under_spread_out_torques_without_warnings(scene: Path) -> None:
    m = mujoco.MjModel.from_xml_path(str(scene))
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, m.key("home").id)
    rng = np.random.default_rng(0)
    lo, hi = m.actuator_ctrlrange.T
    for _ in range(40):  # 4 s: a new torque pair every 0.1 s over the whole range
        d.ctrl[:] = rng.uniform(lo, hi)
        mujoco.mj_step(m, d, round(0.1 / m.opt.timestep))
        raised = [WARNINGS[k] for k in np.flatnonzero(d.warning.number)]
        assert not raised, f"{scene.name} at t = {d.time:.2f} s: {raised}"
    assert np.all(np.isfinite(d.qpos)) and np.all(np.isfinite(d.qvel))
    assert d.qpos[2] < 0.01  # still on the floor


@pytest.mark.parametrize("robot", ROBOTS, ids=lambda p: p.parent.name)
def test_every_element_is_named(robot: Path) -> None:
    for m in (mujoco.MjModel.from_xml_path(str(robot)), build_world(3, robot).compile()):
        for kind, count in (
            (mujoco.mjtObj.mjOBJ_BODY, m.nbody),
            (mujoco.mjtObj.mjOBJ_JOINT, m.njnt),
            (mujoco.mjtObj.mjOBJ_ACTUATOR, m.nu),
            (mujoco.mjtObj.mjOBJ_SENSOR, m.nsensor),
        ):
            names = [mujoco.mj_id2name(m, kind, i) for i in range(count)]
            if kind == mujoco.mjtObj.mjOBJ_BODY:
                names = names[1:]  # the world body
            assert count > 0 and all(names), (kind, names)


def test_compiled_values_are_the_papers_constants() -> None:
    m = _robot()
    assert robot_params(m) == P
    chassis, right, left = (m.body(n).id for n in ("chassis", "right_wheel", "left_wheel"))
    np.testing.assert_array_equal(m.body_ipos[chassis], [P.a, 0.0, P.r])
    np.testing.assert_array_equal(m.body_iquat[chassis], [1, 0, 0, 0])
    assert m.body_inertia[chassis, 2] == P.I_c  # about the vertical through P_c
    assert m.body_mass[chassis] == P.m_c
    for body, y in ((right, -P.b), (left, P.b)):  # wheel 1 = right at y = -b
        np.testing.assert_array_equal(m.body_pos[body], [0.0, y, P.r])
        np.testing.assert_array_equal(m.body_ipos[body], [0.0, 0.0, 0.0])
        np.testing.assert_array_equal(m.body_iquat[body], [1, 0, 0, 0])
        np.testing.assert_array_equal(m.body_inertia[body], [P.I_m, P.I_w, P.I_m])
        assert m.body_mass[body] == P.m_w
    for name, d_ii in (("right_wheel", P.d11), ("left_wheel", P.d22)):
        j = m.joint(name + "_joint")
        assert j.type[0] == mujoco.mjtJoint.mjJNT_HINGE
        np.testing.assert_array_equal(j.axis, [0.0, 1.0, 0.0])
        assert m.dof_damping[j.dofadr[0]] == d_ii
        assert m.dof_armature[j.dofadr[0]] == 0.0
        a = m.actuator(name)
        assert a.trnid[0] == j.id and a.gear[0] == 1.0 and a.biastype == 0
        assert m.geom(name).size[0] == P.r
    assert np.sum(m.body_mass) == P.m


def _rolling_jacobian(m: mujoco.MjModel, d: mujoco.MjData) -> np.ndarray:
    """G (nv, 2): qvel of rolling without slip for wheel speeds [omega_1, omega_2], eq. (1)-(4)."""
    phi = 2.0 * np.arctan2(d.qpos[6], d.qpos[3])
    G = np.zeros((m.nv, 2))
    for k, sign in ((0, 1.0), (1, -1.0)):
        G[0:2, k] = 0.5 * P.r * np.array([np.cos(phi), np.sin(phi)])
        G[5, k] = sign * 0.5 * P.r / P.b
    G[m.joint("right_wheel_joint").dofadr[0], 0] = 1.0
    G[m.joint("left_wheel_joint").dofadr[0], 1] = 1.0
    return G


def test_rolling_mass_matrix_and_coriolis_are_the_papers() -> None:
    """Eq. (1)-(3) of [Do2008] from the compiled model, restricted to rolling without slip.

    G^T M(q) G = [[m11, m12], [m12, m11]] and G^T (M G_dot omega + bias) = C omega.
    """
    m = _robot()
    m.opt.gravity[:] = 0.0
    d = mujoco.MjData(m)
    d.qpos[3:7] = [np.cos(0.35), 0.0, 0.0, np.sin(0.35)]  # phi = 0.7
    omega = np.array([3.0, -1.2])
    G = _rolling_jacobian(m, d)
    d.qvel[:] = G @ omega
    mujoco.mj_forward(m, d)
    M = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, M)
    M_red = G.T @ M @ G
    np.testing.assert_allclose(M_red, [[P.m11, P.m12], [P.m12, P.m11]], rtol=0, atol=1e-12)
    Bw = P.B_w
    Mbar = np.linalg.inv(Bw) @ M_red @ Bw  # eq. (6)
    assert Mbar[0, 0] == pytest.approx(0.365, abs=1e-6)
    assert Mbar[1, 1] == pytest.approx(0.85235, abs=1e-6)
    assert abs(Mbar[0, 1]) < 1e-12 and abs(Mbar[1, 0]) < 1e-12
    # Coriolis: G_dot omega = phi_dot dG/dphi omega, phi_dot = w.
    w = 0.5 * P.r * (omega[0] - omega[1]) / P.b
    phi = 0.7
    G_dot = np.zeros_like(G)
    G_dot[0:2, :] = w * 0.5 * P.r * np.array([[-np.sin(phi)] * 2, [np.cos(phi)] * 2])
    coriolis = G.T @ (M @ G_dot @ omega + d.qfrc_bias)
    C = np.array([[0.0, P.c * w], [-P.c * w, 0.0]])  # eq. (2), phi_dot = w
    np.testing.assert_allclose(coriolis, C @ omega, rtol=1e-9, atol=1e-12)
    assert P.c == pytest.approx(0.2025, rel=1e-12)


def test_stepping_is_deterministic() -> None:
    m = mujoco.MjModel.from_xml_path(str(MODEL_DIR / "scene.xml"))
    torques = np.random.default_rng(3).uniform(-40.0, 40.0, size=(200, 2))
    runs = []
    for _ in range(2):
        d = mujoco.MjData(m)
        mujoco.mj_resetDataKeyframe(m, d, 0)
        for tau in torques:
            d.ctrl[:] = tau
            mujoco.mj_step(m, d, 5)
        runs.append(np.concatenate([d.qpos, d.qvel, d.qacc]))
    np.testing.assert_array_equal(runs[0], runs[1])
    assert np.linalg.norm(runs[0][:2]) > 0.02


@pytest.mark.parametrize("n, width", [(3, 2), (12, 2), (101, 3)])
def test_team_world_names_and_poses(n: int, width: int) -> None:
    rng = np.random.default_rng(n)
    idx = np.arange(n)
    pose0 = np.stack([5.0 * (idx % 11), 5.0 * (idx // 11), rng.uniform(-6, 6, n)], axis=1)
    plant = MujocoPlant(pose0)
    m = plant.model
    assert m.nbody == 1 + 3 * n and m.nu == 2 * n and m.nsensor == 2 * n
    for i in (0, n // 2, n - 1):
        prefix = robot_prefix(i, n)
        assert prefix == f"robot_{i:0{width}d}/"
        assert m.body(prefix + "chassis").id == plant.index.chassis[i]
        assert m.actuator(prefix + "right_wheel").id == plant.index.ctrl[i, 0]
        assert robot_params(m, prefix) == P == plant.robot_params(i)
        geoms = plant.robot_geoms(i)
        assert {m.geom(g).name for g in geoms} >= {prefix + "hull", prefix + "right_wheel"}
    s = plant.read()
    np.testing.assert_allclose(s.pose, pose0, atol=1e-12)
    assert s.omega.shape == (n, 2) and s.body_vel.shape == (n, 3)
    report = plant.advance(0.1)
    assert report.contacts.shape == (0, 2) and report.warnings == ()
    np.testing.assert_allclose(plant.read().pose, pose0, atol=1e-5)  # at rest on the floor


def test_robots_driven_into_each_other_are_reported() -> None:
    # robots 0 and 1 face each other 3 m apart (hulls reach 1.32 m ahead of P0); 2 is far.
    pose0 = np.array([[0.0, 0.0, 0.0], [3.0, 0.0, np.pi], [0.0, 10.0, 0.0]])
    plant = MujocoPlant(pose0)
    plant.apply(np.full((3, 2), 12.0))
    seen = []
    for _ in range(300):
        report = plant.advance(0.01)
        assert report.warnings == ()
        seen.extend(map(tuple, report.contacts))
    assert set(seen) == {(0, 1)}
    gap = plant.read().pose[1, 0] - plant.read().pose[0, 0]
    assert 2.3 < gap < 2.7  # the hulls (1.02 m about P_c, 0.3 m ahead) stopped them


@pytest.mark.parametrize("robot", ROBOTS, ids=lambda p: p.parent.name)
def test_every_robot_reads_alike_alone_and_in_a_team(robot: Path) -> None:
    """The one parameter reader gives the same numbers for the robot file and for each robot
    of a team world (posed anywhere)."""
    alone = robot_params(mujoco.MjModel.from_xml_path(str(robot)))
    pose0 = np.array([[0.0, 0.0, 0.0], [3.0, 1.0, 2.0], [-2.0, 4.0, -2.5]])
    plant = MujocoPlant(pose0, model_path=robot)
    assert [plant.robot_params(i) for i in range(3)] == [alone] * 3 == [plant.params] * 3
    assert min(alone.r, alone.b, alone.m_c, alone.m_w, alone.I_c, alone.I_w, alone.I_m) > 0.0
