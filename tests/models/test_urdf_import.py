"""URDF import: derived parameters, MJCF structure, bad files, the import-urdf command."""

from __future__ import annotations

import argparse
import hashlib
import math
import shutil
import warnings

import mujoco
import numpy as np
import pytest
from conftest import ROOT, load_robot_model
from hypothesis import given, settings
from hypothesis import strategies as st

from formation_ctrl.cli.import_urdf import add_import_urdf_command
from formation_ctrl.models.inertia import (
    MassProperties,
    combine,
    in_frame,
    is_physical,
    moment_about_line,
)
from formation_ctrl.models.mjcf_builder import CONTACT, build_mjcf
from formation_ctrl.models.mjcf_xml import params_from_model, to_xml
from formation_ctrl.models.urdf_import import (
    DcMotor,
    UrdfImportWarning,
    import_diffdrive_urdf,
)
from formation_ctrl.models.urdf_tree import UrdfImportError
from formation_ctrl.params import PAPER_ROBOT
from formation_ctrl.plants.mujoco import DEFAULT_MODEL, MujocoPlant

DATA = ROOT / "tests" / "data"
PAPER_URDF = ROOT / "models" / "diffdrive" / "diffdrive.urdf"
PAPER_XML = ROOT / "models" / "diffdrive" / "diffdrive.xml"
PAPER_SCENE = ROOT / "models" / "diffdrive" / "scene.xml"
BURGER_URDF = ROOT / "models" / "turtlebot3_burger" / "turtlebot3_burger.urdf"
PARAM_NAMES = ("r", "b", "a", "m_c", "m_w", "I_c", "I_w", "I_m", "d11", "d22")


def quiet_import(path, **options):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UrdfImportWarning)
        return import_diffdrive_urdf(path, **options)


def assert_params_close(got, want, tol):
    for name in PARAM_NAMES:
        assert getattr(got, name) == pytest.approx(getattr(want, name), rel=tol, abs=tol), name


# --- the paper's robot ---------------------------------------------------------------


def test_paper_urdf_gives_the_paper_robot():
    robot = import_diffdrive_urdf(PAPER_URDF)
    assert robot.warnings == ()
    assert_params_close(robot.params, PAPER_ROBOT, 1e-12)
    p = robot.params
    assert p.m11 == pytest.approx(PAPER_ROBOT.m11, abs=1e-12)
    assert p.m12 == pytest.approx(PAPER_ROBOT.m12, abs=1e-12)
    assert p.c == pytest.approx(0.2025, abs=1e-12)
    assert p.I == pytest.approx(18.83, abs=1e-9)
    np.testing.assert_allclose(np.diag(p.M_bar), [0.365, 0.85235], atol=1e-12)
    np.testing.assert_allclose(p.Theta, PAPER_ROBOT.Theta, atol=1e-12)
    assert (robot.right.joint, robot.left.joint) == ("right_wheel_joint", "left_wheel_joint")
    assert robot.effort == 300.0 and robot.wheel_speed_limit == 30.0
    assert [s.link for s in robot.supports] == ["base_link"]
    assert robot.supports[0].kind == "sphere" and robot.supports[0].lowest == pytest.approx(0)


def test_paper_urdf_mjcf_equals_the_hand_written_model():
    mine = build_mjcf(import_diffdrive_urdf(PAPER_URDF)).compile()
    hand = mujoco.MjModel.from_xml_path(str(PAPER_XML))
    for field in (
        "body_mass",
        "body_inertia",
        "body_ipos",
        "body_iquat",
        "body_pos",
        "dof_damping",
        "dof_armature",
        "actuator_gear",
        "actuator_ctrlrange",
        "jnt_axis",
        "opt.timestep",
    ):
        obj_m, obj_h = mine, hand
        for part in field.split("."):
            obj_m, obj_h = getattr(obj_m, part), getattr(obj_h, part)
        np.testing.assert_array_equal(obj_m, obj_h, err_msg=field)
    assert mine.opt.integrator == hand.opt.integrator == mujoco.mjtIntegrator.mjINT_DISCRETE
    assert mine.opt.cone == hand.opt.cone
    for name in ("chassis", "right_wheel", "left_wheel"):
        assert mine.body(name).id == hand.body(name).id
    for name in ("hull", "caster", "right_wheel", "left_wheel"):
        g_m, g_h = mine.geom(name), hand.geom(name)
        for attr in (
            "type",
            "size",
            "pos",
            "contype",
            "conaffinity",
            "condim",
            "priority",
            "friction",
            "solref",
            "solimp",
        ):
            np.testing.assert_array_equal(
                getattr(g_m, attr), getattr(g_h, attr), err_msg=f"{name}.{attr}"
            )
    for name in ("right_wheel", "left_wheel"):
        assert mine.actuator(name).trnid[0] == mine.joint(f"{name}_joint").id
        assert mine.sensor(f"{name}_vel").type == hand.sensor(f"{name}_vel").type
    assert_params_close(params_from_model(hand), PAPER_ROBOT, 1e-12)
    assert_params_close(params_from_model(mine), PAPER_ROBOT, 1e-12)


def test_contact_classes_equal_the_hand_written_model():
    spec = mujoco.MjSpec.from_file(str(PAPER_XML))
    for cls, contact in CONTACT.items():
        geom = spec.find_default(cls).geom
        assert geom.condim == contact["condim"], cls
        np.testing.assert_array_equal(geom.friction, contact["friction"], err_msg=cls)
        if "solref" in contact:
            np.testing.assert_array_equal(geom.solref, contact["solref"], err_msg=cls)


def _floor(spec: mujoco.MjSpec) -> mujoco.MjSpec:
    spec.worldbody.add_geom(
        name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0, 0, 0.05], contype=0, conaffinity=1
    )
    return spec


def _open_loop(model: mujoco.MjModel, seconds: float) -> np.ndarray:
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, 0)
    out = []
    for k in range(round(seconds / model.opt.timestep)):
        t = k * model.opt.timestep
        data.ctrl[:] = [40.0 * np.sin(2.0 * t) + 30.0, 20.0 * np.cos(3.0 * t) + 25.0]
        mujoco.mj_step(model, data)
        out.append(np.concatenate([data.qpos, data.qvel]))
    return np.array(out)


def test_paper_urdf_open_loop_response_equals_the_hand_written_model():
    mine = _open_loop(_floor(build_mjcf(import_diffdrive_urdf(PAPER_URDF))).compile(), 2.0)
    hand = _open_loop(mujoco.MjModel.from_xml_path(str(PAPER_SCENE)), 2.0)
    assert np.linalg.norm(hand[-1, :2]) > 0.5  # it moved
    np.testing.assert_allclose(mine, hand, rtol=0, atol=1e-6)  # measured: 0.0


def test_load_robot_model_reads_urdf_and_mjcf_alike():
    spec_u, params_u = load_robot_model(PAPER_URDF)
    spec_x, params_x = load_robot_model(PAPER_XML)
    assert_params_close(params_u, params_x, 1e-12)
    assert spec_u.compile().nu == spec_x.compile().nu == 2


# --- the TurtleBot3 Burger, by hand from its URDF ------------------------------------


def test_burger_parameters_by_hand():
    motor = DcMotor(1.4, 57.0 * 2.0 * math.pi / 60.0, "XL430-W250 at 11.1 V")
    robot = quiet_import(BURGER_URDF, motor=motor)
    p = robot.params
    # wheel_*_link collision cylinder radius="0.033"
    assert p.r == 0.033
    # wheel joints at y = +0.08 and -0.080 in base_link
    assert p.b == pytest.approx(0.08, abs=1e-15)
    # chassis = base_link 8.2573504e-01 + caster_back_link 0.005 + base_scan 0.114
    m_c = 0.82573504 + 0.005 + 0.114
    assert p.m_c == pytest.approx(0.94473504, abs=1e-15)
    assert p.m_w == 2.8498940e-02
    # x of the centres of mass (P0 at x = 0): base_link 0, caster -0.081, base_scan -0.032
    x_c = (0.005 * -0.081 + 0.114 * -0.032) / m_c  # = -0.004053 / 0.94473504
    assert p.a == pytest.approx(x_c, abs=1e-15)
    assert p.a == pytest.approx(-0.00429009175, abs=1e-11)
    # zz moments (no link is yawed) + m * (horizontal distance to P_c)^2
    I_c = (
        2.0064271e-03
        + 0.82573504 * x_c**2
        + 0.001
        + 0.005 * (-0.081 - x_c) ** 2
        + 0.001
        + 0.114 * (-0.032 - x_c) ** 2
    )
    assert p.I_c == pytest.approx(I_c, rel=1e-12)
    assert p.I_c == pytest.approx(0.00413858036, rel=1e-9)
    # the joint axis is the wheel link's z axis: I_w = izz
    assert p.I_w == pytest.approx(2.0712558e-05, rel=1e-12)
    # the vertical, seen from the wheel link rotated by rpy=-1.57 about x, is
    # u = (0, sin(-1.57), cos(-1.57)); I_m = u^T I u
    s, c = math.sin(-1.57), math.cos(-1.57)
    I_m = 1.1192413e-05 * s * s + 2.0712558e-05 * c * c + 2.0 * -1.4400107e-11 * s * c
    assert p.I_m == pytest.approx(I_m, rel=1e-12)
    # the URDF has no damping or limits: the XL430's torque-speed line
    assert p.d11 == p.d22 == pytest.approx(1.4 / (57.0 * 2.0 * math.pi / 60.0), rel=1e-12)
    assert p.d11 == pytest.approx(0.23454413, rel=1e-7)
    assert robot.effort == 1.4
    assert robot.wheel_speed_limit == pytest.approx(5.96902604, rel=1e-8)
    assert robot.base_height == pytest.approx(0.0, abs=1e-15)  # footprint on the floor
    assert [s.link for s in robot.supports] == ["caster_back_link"]
    assert sorted(s.link for s in robot.hull) == ["base_link", "base_scan"]
    assert len(robot.skipped_visuals) == 4


def test_burger_without_motor_warns_about_damping_and_limits():
    with pytest.warns(UrdfImportWarning) as record:
        robot = import_diffdrive_urdf(BURGER_URDF)
    text = "\n".join(str(w.message) for w in record)
    assert "wheel 'wheel_right_joint' damping: not in the URDF nor given; using 0.0" in text
    assert "visual mesh not found, skipped: base_scan: package://" in text
    assert robot.params.d11 == 0.0 and robot.effort is None


def test_burger_model_steps_to_the_motor_line():
    """Constant torque tau on both wheels: steady speed v = r tau / d (eq. 5 at rest)."""
    models = ROOT / "models" / "turtlebot3_burger"
    model = mujoco.MjModel.from_xml_path(str(models / "scene.xml"))
    params = params_from_model(model)
    assert_params_close(
        params,
        quiet_import(BURGER_URDF, motor=DcMotor(1.4, 57.0 * 2.0 * math.pi / 60.0, "")).params,
        1e-12,
    )
    np.testing.assert_array_equal(model.actuator_ctrlrange, [[-1.4, 1.4], [-1.4, 1.4]])
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, 0)
    data.ctrl[:] = 0.5
    for _ in range(1000):
        mujoco.mj_step(model, data)
    assert not any(w.number for w in data.warning)
    assert data.qvel[0] == pytest.approx(0.033 * 0.5 / params.d11, rel=1e-3)
    assert abs(data.qvel[1]) < 1e-6


# --- inertia combination against point masses ----------------------------------------


def _rpy(r: float, p: float, y: float) -> np.ndarray:
    """URDF fixed-axis roll, pitch, yaw: Rz(y) Ry(p) Rx(r)."""
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    Rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    Ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    Rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return Rz @ Ry @ Rx


def _points(mass: float, inertia: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Six point masses with this mass, centre at 0 and this inertia tensor:
    second moment S = tr(I)/2 E - I = sum of 2 (m/6) c_k^2 e_k e_k^T."""
    S = 0.5 * np.trace(inertia) * np.eye(3) - inertia
    s, E = np.linalg.eigh(S)
    c = np.sqrt(3.0 * s / mass)
    pts = np.array([sign * c[k] * E[:, k] for k in range(3) for sign in (1.0, -1.0)])
    return np.full(6, mass / 6.0), pts


def _frame(xyz, rpy) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = _rpy(*rpy), xyz
    return T


def test_inertia_combination_equals_point_masses():
    robot = quiet_import(DATA / "rotated_links.urdf")
    root_base = _frame([0, 0, 0.02], [0, 0, 0])
    root_arm = root_base @ _frame([-0.2, 0.05, 0.1], [0.4, 0.1, -0.7])
    root_sensor = root_arm @ _frame([0.1, 0, 0.05], [0, 0.5, 0])
    links = [  # (link frame, inertial origin, mass, inertia) as written in the file
        (
            root_base,
            _frame([0.05, 0.01, 0.12], [0.3, -0.2, 0.5]),
            4.0,
            [[0.2, 0.01, -0.02], [0.01, 0.25, 0.015], [-0.02, 0.015, 0.3]],
        ),
        (
            root_arm,
            _frame([0.03, -0.01, 0.02], [-0.2, 0.3, 0.1]),
            1.5,
            [[0.02, -0.003, 0.002], [-0.003, 0.03, 0.001], [0.002, 0.001, 0.025]],
        ),
        (root_sensor, _frame([0, 0, 0], [0.1, 0.2, 0.3]), 0.3, np.diag([0.001, 0.002, 0.0025])),
    ]
    masses, points = [], []
    for link, origin, mass, inertia in links:
        m, pts = _points(mass, np.array(inertia))
        T = link @ origin
        masses.append(m)
        points.append(pts @ T[:3, :3].T + T[:3, 3])
    m, x = np.concatenate(masses), np.concatenate(points)
    com = m @ x / m.sum()
    d = x - com
    inertia = sum(
        mi * (di @ di * np.eye(3) - np.outer(di, di)) for mi, di in zip(m, d, strict=True)
    )
    p0 = np.array([0.0, 0.0, 0.02 + 0.08])  # wheel joints at z = 0.08 in base_link
    assert robot.chassis.mass == pytest.approx(5.8, abs=1e-14)
    np.testing.assert_allclose(robot.chassis.com, com - p0, rtol=0, atol=1e-14)
    np.testing.assert_allclose(robot.chassis.inertia, inertia, rtol=0, atol=1e-14)
    assert robot.params.I_c == pytest.approx(inertia[2, 2], abs=1e-14)
    assert robot.params.a == pytest.approx(com[0], abs=1e-14)
    # the compiled MJCF keeps the full tensor: its zz moment in the body frame is I_c
    model = build_mjcf(robot).compile()
    assert params_from_model(model).I_c == pytest.approx(inertia[2, 2], abs=1e-12)


def test_rotated_links_wheels_options_and_meshes():
    with pytest.warns(UrdfImportWarning) as record:
        robot = import_diffdrive_urdf(DATA / "rotated_links.urdf", damping=0.5, effort=2.0)
    text = "\n".join(str(w.message) for w in record)
    assert "off the axis of symmetry (lateral)" in text
    assert "wheel 'wheel_l' damping: the URDF gives 0.7; option 0.5 ignored" in text
    assert "skipped: base_link: package://fake_description/meshes/missing.stl" in text
    assert (robot.right.joint, robot.left.joint) == ("wheel_r", "wheel_l")
    assert (robot.params.d11, robot.params.d22) == (0.5, 0.7)
    assert (robot.right.effort_source, robot.left.effort_source) == ("option", "URDF")
    assert robot.effort == 2.0  # the weaker wheel
    assert [m.file.name for m in robot.meshes] == ["tetra.obj"]
    model = build_mjcf(robot).compile()
    assert model.nmesh == 1
    np.testing.assert_array_equal(model.dof_damping[-2:], [0.5, 0.7])


def test_named_wheels_and_asymmetry_warnings():
    with pytest.warns(UrdfImportWarning) as record:
        robot = import_diffdrive_urdf(
            DATA / "three_wheels.urdf",
            left_wheel="left_wheel_joint",
            right_wheel="right_wheel_joint",
        )
    assert robot.params.b == pytest.approx(0.2)
    assert any("treated as rigid" in str(w.message) for w in record)  # the middle wheel
    with pytest.warns(UrdfImportWarning) as record:
        asym = import_diffdrive_urdf(DATA / "asymmetric.urdf")
    assert any(
        str(w.message).endswith(
            "wheels differ in mass m_w [kg]: right 0.5, left 0.6; using the mean 0.55 "
            "(the paper assumes them equal)"
        )
        for w in record
    )
    assert asym.params.m_w == pytest.approx(0.55)
    assert asym.right.axis[1] == pytest.approx(-1.0)  # axis "0 -1 0": still the right wheel


# --- bad files -----------------------------------------------------------------------


@pytest.mark.parametrize(
    ("name", "message"),
    [
        ("not_xml.urdf", "not XML"),
        ("not_a_robot.urdf", "not a URDF: root element is <mujoco>"),
        ("no_wheels.urdf", "no wheel joints"),
        (
            "three_wheels.urdf",
            "3 candidate wheel joints ['left_wheel_joint', "
            "'middle_wheel_joint', 'right_wheel_joint']",
        ),
        ("zero_mass.urdf", "link 'base_link': mass 0.0 kg is not positive"),
        ("negative_mass.urdf", "link 'right_wheel': mass -0.5 kg is not positive"),
        ("wheel_without_inertial.urdf", "wheel link 'right_wheel' has no <inertial>"),
        ("chassis_without_inertial.urdf", "no link of the chassis has an <inertial>"),
        ("inertia_missing.urdf", "link 'base_link': <inertial> lacks <inertia> ixx, iyy, izz"),
        ("absent.urdf", "no such file"),
    ],
)
def test_bad_urdf_gives_one_line_error(name, message):
    with pytest.raises(UrdfImportError) as error:
        quiet_import(DATA / name)
    text = str(error.value)
    assert "\n" not in text
    assert text.startswith(str(DATA / name) + ": ")
    assert message in text


def test_bad_wheel_names_list_the_joints():
    with pytest.raises(UrdfImportError, match=r"no joint 'front'; joints are \["):
        quiet_import(PAPER_URDF, left_wheel="front", right_wheel="right_wheel_joint")
    with pytest.raises(UrdfImportError, match="name both wheel joints"):
        quiet_import(PAPER_URDF, left_wheel="left_wheel_joint")


# --- the import-urdf command ---------------------------------------------------------


def _cli(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(prog="formation-ctrl")
    add_import_urdf_command(parser.add_subparsers(dest="command"))
    args = parser.parse_args(argv)
    return args.handler(args)


def test_import_urdf_command_writes_a_model_folder(tmp_path):
    source = tmp_path / "src" / "rotated_links.urdf"
    (tmp_path / "src" / "meshes").mkdir(parents=True)
    shutil.copyfile(DATA / "rotated_links.urdf", source)
    shutil.copyfile(DATA / "meshes" / "tetra.obj", tmp_path / "src" / "meshes" / "tetra.obj")
    out = tmp_path / "models" / "rotbot"
    assert (
        _cli(
            [
                "import-urdf",
                str(source),
                "-o",
                str(out),
                "--stall-torque",
                "2",
                "--no-load-rpm",
                "60",
                "--motor-source",
                "test sheet",
            ]
        )
        == 0
    )
    names = sorted(p.name for p in out.iterdir())
    assert names == [
        "CHANGELOG.md",
        "README.md",
        "assets",
        "rotated_links.urdf",
        "rotbot.xml",
        "scene.xml",
    ]
    assert (out / "assets" / "chassis_mesh.obj").is_file()
    model = mujoco.MjModel.from_xml_path(str(out / "scene.xml"))
    robot = quiet_import(source, motor=DcMotor(2.0, 2.0 * math.pi, "test sheet"))
    assert_params_close(params_from_model(model), robot.params, 1e-14)
    assert model.geom("floor").conaffinity == 1
    readme = (out / "README.md").read_text()
    assert f"| I_c | {robot.params.I_c!r} | kg m^2 |" in readme
    assert "right wheel damping: motor (test sheet)" in readme
    assert "1. Parse the file" in readme and "8. Checks against" in readme
    assert "--stall-torque 2.0 --no-load-rpm 60.0" in readme


def test_import_urdf_command_errors_are_config_errors(tmp_path):
    with pytest.raises(UrdfImportError, match="3 candidate wheel joints"):
        _cli(["import-urdf", str(DATA / "three_wheels.urdf"), "-o", str(tmp_path / "x")])
    assert not (tmp_path / "x").exists()


def test_centre_of_mass_outside_the_supports_warns(tmp_path):
    text = PAPER_URDF.read_text().replace('<origin xyz="0.9 0 0.05"', '<origin xyz="-0.9 0 0.05"')
    path = tmp_path / "tipping.urdf"
    path.write_text(text)
    with pytest.warns(
        UrdfImportWarning,
        match=r"the centre of mass \(x = 0.28125 m\) is "
        r"outside the wheels and supports \(x in \[-0.9, 0\] m\): it would tip",
    ):
        robot = import_diffdrive_urdf(path)
    assert robot.supports[0].pos[0] == -0.9


def test_paper_urdf_in_the_mujoco_plant_equals_the_hand_written_model(tmp_path):
    """Two robots of each model in the MuJoCo plant, the same torque profile: same states."""
    path = tmp_path / "diffdrive_from_urdf.xml"
    path.write_text(to_xml(build_mjcf(import_diffdrive_urdf(PAPER_URDF))))
    pose0 = np.array([[0.0, 0.0, 0.3], [5.0, 1.0, -1.0]])
    plants = [MujocoPlant(pose0, model_path=p) for p in (path, DEFAULT_MODEL)]
    assert_params_close(plants[0].params, PAPER_ROBOT, 1e-12)
    states = [[], []]
    for k in range(250):
        t = 0.01 * k
        tau = np.array(
            [
                [40.0 * np.sin(2.0 * t) + 30.0, 20.0 * np.cos(3.0 * t) + 25.0],
                [-10.0 + 5.0 * t, 35.0 * np.sin(t)],
            ]
        )
        for plant, out in zip(plants, states, strict=True):
            plant.apply(tau)
            plant.advance(0.01)
            s = plant.read()
            out.append(np.concatenate([s.pose.ravel(), s.vel.ravel(), s.body_vel.ravel()]))
    mine, hand = np.array(states[0]), np.array(states[1])
    assert np.abs(hand[-1, :2]).max() > 0.5
    np.testing.assert_allclose(mine, hand, rtol=0, atol=1e-6)  # measured: 0.0


# --- the generated model folder (menagerie style, as models/diffdrive) ---------------

BURGER_DIR = ROOT / "models" / "turtlebot3_burger"
WARNING_NAMES = [mujoco.mjtWarning(i).name for i in range(mujoco.mjtWarning.mjNWARNING)]


def test_burger_folder_has_its_files_and_style():
    for name in (
        "turtlebot3_burger.xml",
        "scene.xml",
        "README.md",
        "CHANGELOG.md",
        "turtlebot3_burger.urdf",
        "notes.md",
    ):
        assert (BURGER_DIR / name).is_file(), name
    source = BURGER_DIR / "turtlebot3_burger.urdf"
    readme = (BURGER_DIR / "README.md").read_text()
    digest = hashlib.sha256(source.read_bytes()).hexdigest()  # the upstream file, unmodified
    assert digest == "622e08d414ce269e3ecd97505445f8f8cdcca7a6195bddee1d4105bb1e19fb85"
    assert digest in readme
    assert "formation-ctrl import-urdf models/turtlebot3_burger/turtlebot3_burger.urdf" in readme
    assert "| d11 | 0.2345441266617405 | N m s/rad |" in readme
    xml = BURGER_DIR / "turtlebot3_burger.xml"
    spec = mujoco.MjSpec.from_file(str(xml))
    assert spec.compiler.degree == 0 and spec.compiler.autolimits
    for cls in ("visual", "collision", "wheel", "caster", "hull"):
        assert spec.find_default(cls) is not None, cls
    assert all(j.name.endswith("_joint") for j in spec.joints)
    assert [a.name for a in spec.actuators] == ["right_wheel", "left_wheel"]
    for act in spec.actuators:
        assert act.target == act.name + "_joint"
    assert [k.name for k in spec.keys] == ["home"]
    lines = xml.read_text().splitlines()
    assert all((len(line) - len(line.lstrip(" "))) % 2 == 0 for line in lines)
    model = spec.compile()
    for kind, count in (
        (mujoco.mjtObj.mjOBJ_BODY, model.nbody),
        (mujoco.mjtObj.mjOBJ_JOINT, model.njnt),
        (mujoco.mjtObj.mjOBJ_GEOM, model.ngeom),
        (mujoco.mjtObj.mjOBJ_ACTUATOR, model.nu),
        (mujoco.mjtObj.mjOBJ_SENSOR, model.nsensor),
    ):
        names = [mujoco.mj_id2name(model, kind, i) for i in range(count)]
        assert all(names[1:] if kind == mujoco.mjtObj.mjOBJ_BODY else names), (kind, names)
    hull = model.geom("hull")
    assert (hull.contype[0], hull.conaffinity[0]) == (2, 2)
    assert (model.geom("right_wheel").contype[0], model.geom("right_wheel").conaffinity[0]) == (
        1,
        0,
    )


def test_burger_scene_steps_under_spread_out_torques_without_warnings():
    model = mujoco.MjModel.from_xml_path(str(BURGER_DIR / "scene.xml"))
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    rng = np.random.default_rng(0)
    lo, hi = model.actuator_ctrlrange.T
    for _ in range(40):  # 4 s: a new torque pair every 0.1 s over the whole range
        data.ctrl[:] = rng.uniform(lo, hi)
        mujoco.mj_step(model, data, round(0.1 / model.opt.timestep))
        raised = [WARNING_NAMES[k] for k in np.flatnonzero(data.warning.number)]
        assert not raised, f"t = {data.time:.2f} s: {raised}"
        w, x, y, z = data.qpos[3:7]
        assert abs(2.0 * (w * y - z * x)) < np.sin(np.deg2rad(10.0))  # never tips
    assert abs(data.qpos[2]) < 1e-3  # still on the floor


def test_wheel_off_its_axle_and_rotor_inertia(tmp_path):
    # both wheels' centres of mass 0.01 m ahead and 0.02 m above the axle:
    # I_w = 0.005 + 1 kg * (0.01^2 + 0.02^2) + rotor 0.001 = 0.0065
    text = PAPER_URDF.read_text().replace(
        '<origin xyz="0 0 0" rpy="0 0 0"/>\n      <mass value="1"/>',
        '<origin xyz="0.01 0 0.02" rpy="0 0 0"/>\n      <mass value="1"/>',
    )
    path = tmp_path / "off_axle.urdf"
    path.write_text(text)
    with pytest.warns(UrdfImportWarning, match="centre of mass 0.0224 m off the axle"):
        robot = import_diffdrive_urdf(path, rotor_inertia=0.001)
    assert robot.params.I_w == pytest.approx(0.0065, abs=1e-15)
    model = build_mjcf(robot).compile()
    np.testing.assert_array_equal(model.dof_armature[-2:], [0.001, 0.001])
    assert params_from_model(model).I_w == pytest.approx(0.0065, abs=1e-15)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    M = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, M)
    assert M[6, 6] == pytest.approx(0.0065, abs=1e-15)  # the right hinge's own inertia


def test_urdf_limits_and_damping_that_are_not_usable(tmp_path):
    text = PAPER_URDF.read_text()
    zero = tmp_path / "zero_effort.urdf"
    zero.write_text(text.replace('effort="300"', 'effort="0"'))
    with pytest.warns(UrdfImportWarning, match="URDF effort 0 is not positive; ignored"):
        robot = import_diffdrive_urdf(zero, effort=50.0)
    assert robot.effort == 50.0
    garbage = tmp_path / "garbage_damping.urdf"
    garbage.write_text(text.replace('damping="10"', 'damping="ten"'))
    with pytest.raises(UrdfImportError, match="damping 'ten' is not a number"):
        quiet_import(garbage)


def test_non_physical_inertia(tmp_path):
    text = PAPER_URDF.read_text()
    bad = tmp_path / "bad_chassis_inertia.urdf"
    bad.write_text(
        text.replace(
            'ixx="7.9125" ixy="0" ixz="0" iyy="7.9125" iyz="0" izz="15.625"',
            'ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="15.625"',
        )
    )
    with pytest.raises(UrdfImportError, match="the chassis's combined inertia is not physical"):
        quiet_import(bad)


# --- properties of the inertia algebra (hypothesis) ----------------------------------

_num = st.floats(-1.0, 1.0, allow_nan=False)
_part = st.tuples(
    st.floats(0.1, 10.0),
    st.tuples(_num, _num, _num),
    st.tuples(_num, _num, _num),
    st.tuples(*[st.floats(0.1, 1.0)] * 3),
)


def _body(part) -> MassProperties:
    """A body from (mass, position, rpy, principal moments scaled to be physical)."""
    mass, pos, rpy, k = part
    moments = np.array([k[0] + k[1], k[1] + k[2], k[0] + k[2]])  # triangle inequality holds
    return in_frame(mass, _frame(pos, rpy), np.diag(moments))


@settings(max_examples=60, deadline=None)
@given(st.lists(_part, min_size=2, max_size=5), st.tuples(_num, _num, _num))
def test_combination_is_order_free_rotation_equivariant_and_physical(parts, rpy):
    bodies = [_body(p) for p in parts]
    whole = combine(bodies)
    nested = combine([combine(bodies[:1]), combine(bodies[1:])])
    reverse = combine(bodies[::-1])
    for other in (nested, reverse):
        assert other.mass == pytest.approx(whole.mass, rel=1e-12)
        np.testing.assert_allclose(other.com, whole.com, atol=1e-12)
        np.testing.assert_allclose(other.inertia, whole.inertia, atol=1e-10)
    assert is_physical(whole.inertia)
    # the same bodies seen from a frame rotated by R: the combination rotates with them
    T = _frame([0.0, 0.0, 0.0], rpy)
    R = T[:3, :3]
    turned = combine([in_frame(b.mass, T @ _frame(b.com, [0, 0, 0]), b.inertia) for b in bodies])
    np.testing.assert_allclose(turned.inertia, R @ whole.inertia @ R.T, atol=1e-10)
    np.testing.assert_allclose(turned.com, R @ whole.com, atol=1e-12)


@settings(max_examples=60, deadline=None)
@given(_part, st.tuples(_num, _num, _num), st.tuples(_num, _num, _num))
def test_moment_about_line_equals_point_masses(part, point, axis):
    u = np.array(axis)
    if np.linalg.norm(u) < 0.1:
        u = np.array([0.0, 1.0, 0.0])
    body = _body(part)
    m, pts = _points(body.mass, body.inertia)
    x = pts + body.com - np.array(point)
    un = u / np.linalg.norm(u)
    perp = x - np.outer(x @ un, un)
    expected = float(np.sum(m * np.sum(perp * perp, axis=1)))
    assert moment_about_line(body, np.array(point), u) == pytest.approx(expected, rel=1e-10)


IMPORT_REFUSED = {
    "--name with a path": (["--name", "../../escaped"], "a file name"),
    "--name with a control character": (["--name", "a\x1bb"], "a file name"),
    "--rotor-inertia -5": (["--rotor-inertia", "-5"], "--rotor-inertia: found -5.0"),
    "--stall-torque nan": (
        ["--stall-torque", "nan", "--no-load-rpm", "60"],
        "--stall-torque: found nan",
    ),
    "--damping inf": (["--damping", "inf"], "--damping: found inf"),
    "--wheel-radius 0": (["--wheel-radius", "0"], "--wheel-radius: found 0.0"),
    "binary --notes": (["--notes", "BINARY"], "not UTF-8 text"),
    "--notes a FIFO": (["--notes", "FIFO"], "not a regular file"),
}


@pytest.mark.parametrize("case", list(IMPORT_REFUSED))
def test_import_urdf_refuses_bad_options_before_writing(case, tmp_path, capsys):
    import os

    from conftest import one_line_error, run_cli

    extra, needle = IMPORT_REFUSED[case]
    (tmp_path / "bin.md").write_bytes(b"\x7fELF\x02\x01\x01\x00\xd0\xff")
    os.mkfifo(tmp_path / "pipe.md")
    extra = [{"BINARY": tmp_path / "bin.md", "FIFO": tmp_path / "pipe.md"}.get(a, a) for a in extra]
    code, _, err = run_cli(["import-urdf", PAPER_URDF, "-o", tmp_path / "m", *extra], capsys)
    assert needle in one_line_error(code, err)
    assert not (tmp_path / "m").exists() and not (tmp_path.parent / "escaped.xml").exists()


def test_import_urdf_keeps_an_existing_folder_without_force(tmp_path, capsys):
    from conftest import one_line_error, run_cli

    out = tmp_path / "m"
    out.mkdir()
    (out / "README.md").write_text("hand-written")
    code, _, err = run_cli(["import-urdf", PAPER_URDF, "-o", out], capsys)
    assert "README.md: exists; pass --force" in one_line_error(code, err)
    assert sorted(p.name for p in out.iterdir()) == ["README.md"]
    assert run_cli(["import-urdf", PAPER_URDF, "-o", out, "--force"], capsys)[0] == 0
    assert (out / "README.md").read_text().startswith("# m\n")
    assert (out / "CHANGELOG.md").read_text().count("import-urdf") == 1


URDF_REFUSED = {
    "nan inertia": ('ixx="', 'ixx="nan" x="', "inertia ixx is nan"),
    "inf mass": ('<mass value="30', '<mass value="inf" x="', "mass is inf"),
    "negative inertia": ('izz="', 'izz="-1" x="', "inertia izz = -1 kg m^2 is negative"),
    "nan joint origin": ('<origin xyz="0 -0.5', '<origin xyz="nan -0.5', "not finite numbers"),
    "nan box": (
        '<cylinder radius="1.0206207261596576" length="0.2"/>',
        '<box size="nan 1 1"/>',
        "collision box of size (nan, 0.5, 0.5) or its <origin> is not finite",
    ),
    "zero sphere": (
        '<sphere radius="0.05"/>',
        '<sphere radius="0"/>',
        "collision sphere of size (0.0,)",
    ),
}


@pytest.mark.parametrize("command", ["import-urdf", "run --check"])
@pytest.mark.parametrize("case", list(URDF_REFUSED))
def test_non_finite_or_negative_urdf_numbers_are_one_line(case, command, tmp_path, capsys):
    from conftest import one_line_error, run_cli, short_scenario

    old, new, needle = URDF_REFUSED[case]
    text = PAPER_URDF.read_text()
    assert old in text, old
    urdf = tmp_path / "bad.urdf"
    urdf.write_text(text.replace(old, new, 1))
    if command == "import-urdf":
        argv = ["import-urdf", urdf, "-o", tmp_path / "m"]
    else:
        scenario = short_scenario(
            tmp_path,
            **{f"model: {ROOT / 'models' / 'diffdrive' / 'diffdrive.xml'}": f"model: {urdf}"},
        )
        argv = ["run", scenario, "--check"]
    code, _, err = run_cli(argv, capsys)
    assert needle in one_line_error(code, err)


def test_yourdfpy_is_imported_only_to_read_a_urdf():
    """yourdfpy and trimesh (≈ 1 s of imports) are imported where a URDF is read, not by
    a run of an MJCF robot: a sweep's worker (formation_ctrl.sweep.run_job) builds the
    world of smoke.yaml without them, and reading a URDF imports yourdfpy. In a fresh
    interpreter (this one has imported everything)."""
    import json
    import subprocess
    import sys

    code = (
        "import json, sys\n"
        "from formation_ctrl.runner.run import check_runnable\n"
        "from formation_ctrl.scenario import load_scenario\n"
        f"check_runnable(load_scenario({str(ROOT / 'scenarios' / 'smoke.yaml')!r}).resolve())\n"
        "before = sorted(sys.modules)\n"
        "from formation_ctrl.models.urdf_import import import_diffdrive_urdf\n"
        f"import_diffdrive_urdf({str(PAPER_URDF)!r})\n"
        "print(json.dumps([before, sorted(sys.modules)]))\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    before, after = (set(m) for m in json.loads(done.stdout.strip().splitlines()[-1]))
    assert "mujoco" in before  # the world was built
    assert {m.split(".")[0] for m in before} & {"yourdfpy", "trimesh"} == set()
    assert "yourdfpy" in after
