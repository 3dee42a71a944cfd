"""Build the MJCF robot of an :class:`ImportedRobot` with ``mujoco.MjSpec``.

The structure is the one of the hand-written paper robot ``models/diffdrive/diffdrive.xml``
(same body, joint, geom, actuator, sensor and class names, same option and contact
settings), so that one plant, controller and testbed run on either:

- body ``chassis`` (free joint ``root_joint``), frame at P0 projected on the floor,
  inertial = the combined chassis (mass m_c at P_c, full inertia tensor);
- bodies ``right_wheel`` (wheel 1) and ``left_wheel`` at (0, -/+b, r), inertia
  (I_x, I_w, I_m) about their centre of mass, hinges ``*_wheel_joint`` about +y with
  damping d_jj (positive rotation drives the robot forward, whatever the URDF's sign);
- contact: sphere wheels of radius r (class ``wheel``: contype 1, conaffinity 0),
  frictionless sphere casters (class ``caster``) touching the floor under each support
  shape, hull geoms (class ``hull``: contype 2, conaffinity 2) from the other collision
  primitives; every collision shape is also drawn (class ``visual``);
- motors ``right_wheel``/``left_wheel`` with gear 1 (ctrl = torque [N m]), ctrlrange
  = +/- effort when the effort is known; ``jointvel`` sensors; keyframe ``home``.
"""

from __future__ import annotations

import mujoco
import numpy as np

from formation_ctrl.models.geometry import MeshVisual, Shape
from formation_ctrl.models.urdf_import import ImportedRobot, WheelImport

TIMESTEP = 0.002
"""[s]; with ``integrator="discrete"`` and elliptic cones (platform-notes.md)."""

CONTACT = {
    "wheel": {"condim": 3, "friction": (1.0, 0.005, 0.0001), "solref": (0.004, 1.0)},
    "caster": {"condim": 1, "friction": (0.0, 0.0, 0.0), "solref": (0.004, 1.0)},
    "hull": {"condim": 3, "friction": (0.5, 0.005, 0.0001)},
}
"""Contact settings of the collision classes, as in models/diffdrive/diffdrive.xml."""

_TYPES = {
    "box": mujoco.mjtGeom.mjGEOM_BOX,
    "cylinder": mujoco.mjtGeom.mjGEOM_CYLINDER,
    "sphere": mujoco.mjtGeom.mjGEOM_SPHERE,
}
_GREY = np.array([0.5, 0.5, 0.5, 1.0])


def _defaults(spec: mujoco.MjSpec, name: str, robot: ImportedRobot) -> None:
    main = spec.add_default(name, spec.default)
    main.joint.damping = [robot.params.d11, 0.0, 0.0]
    main.joint.armature = robot.rotor_inertia
    main.actuator.gear[0] = 1.0
    if robot.effort is not None:
        main.actuator.ctrlrange = [-robot.effort, robot.effort]
    visual = spec.add_default("visual", main)
    visual.geom.contype, visual.geom.conaffinity, visual.geom.group = 0, 0, 2
    visual.geom.density = 0.0
    collision = spec.add_default("collision", main)
    collision.geom.group, collision.geom.density, collision.geom.priority = 3, 0.0, 1
    bits = {"wheel": (1, 0), "caster": (1, 0), "hull": (2, 2)}
    for cls, settings in CONTACT.items():
        geom = spec.add_default(cls, collision).geom
        geom.contype, geom.conaffinity = bits[cls]
        geom.condim = settings["condim"]
        geom.friction = settings["friction"]
        if "solref" in settings:
            geom.solref = settings["solref"]
    spec.find_default("wheel").geom.type = _TYPES["sphere"]
    spec.find_default("wheel").geom.size = [robot.params.r, 0.0, 0.0]
    spec.find_default("caster").geom.type = _TYPES["sphere"]


def _place(geom, shape: Shape, lift: float) -> None:
    geom.type = _TYPES[shape.kind]
    geom.size = [*shape.size, 0.0, 0.0][:3]
    geom.pos = shape.pos + np.array([0.0, 0.0, lift])
    geom.quat = shape.quat


def _named(base: str, index: int) -> str:
    return base if index == 0 else f"{base}_{index}"


def _add_mesh(spec: mujoco.MjSpec, body, mesh: MeshVisual, name: str, lift: float) -> None:
    asset = spec.add_mesh(name=name, file=str(mesh.file))
    asset.scale = mesh.scale
    geom = body.add_geom(name=f"{name}_visual", default=spec.find_default("visual"))
    geom.type, geom.meshname = mujoco.mjtGeom.mjGEOM_MESH, name
    geom.pos, geom.quat = mesh.pos + np.array([0.0, 0.0, lift]), mesh.quat
    geom.rgba = _GREY if mesh.rgba is None else mesh.rgba


def _wheel_body(spec: mujoco.MjSpec, chassis, side: str, wheel: WheelImport, robot) -> None:
    r = robot.params.r
    body = chassis.add_body(name=f"{side}_wheel", pos=wheel.position + np.array([0.0, 0.0, r]))
    body.explicitinertial = True
    body.mass = wheel.body.mass
    body.ipos = wheel.body.com - wheel.position
    body.iquat = [1.0, 0.0, 0.0, 0.0]
    # about the centre of mass: MuJoCo adds m (dx^2 + dz^2) for the hinge at the body origin
    dx, _, dz = body.ipos
    I_y = wheel.I_w - robot.rotor_inertia - wheel.body.mass * (dx * dx + dz * dz)
    body.inertia = [float(wheel.body.inertia[0, 0]), I_y, wheel.I_m]
    joint = body.add_joint(
        name=f"{side}_wheel_joint", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0.0, 1.0, 0.0]
    )
    if wheel.damping != robot.params.d11:
        joint.damping = [wheel.damping, 0.0, 0.0]
    body.add_geom(name=f"{side}_wheel", default=spec.find_default("wheel"))
    visuals = wheel.shapes or (
        Shape(
            wheel.link,
            "cylinder",
            (r, 0.1 * r),
            np.zeros(3),
            np.array([0.7071067811865476, -0.7071067811865476, 0, 0]),
            0.0,
        ),
    )
    for i, shape in enumerate(visuals):
        geom = body.add_geom(
            name=_named(f"{side}_wheel_visual", i), default=spec.find_default("visual")
        )
        _place(geom, shape, 0.0)
        geom.rgba = [0.1, 0.1, 0.1, 1.0]
    for i, mesh in enumerate(wheel.meshes):
        _add_mesh(spec, body, mesh, _named(f"{side}_wheel_mesh", i), 0.0)


def _chassis_inertia(body, robot: ImportedRobot) -> None:
    """The combined chassis tensor; ``diaginertia`` when it is diagonal (as written by hand)."""
    tensor = robot.chassis.inertia
    body.explicitinertial = True
    body.mass = robot.chassis.mass
    body.ipos = robot.chassis.com + np.array([0.0, 0.0, robot.params.r])
    body.iquat = [1.0, 0.0, 0.0, 0.0]
    if np.count_nonzero(tensor - np.diag(np.diag(tensor))) == 0:
        body.inertia = np.diag(tensor)
    else:
        body.fullinertia = [
            tensor[0, 0],
            tensor[1, 1],
            tensor[2, 2],
            tensor[0, 1],
            tensor[0, 2],
            tensor[1, 2],
        ]


def build_mjcf(robot: ImportedRobot, model_name: str | None = None) -> mujoco.MjSpec:
    """The MJCF robot of ``robot`` (see the module docstring for its structure)."""
    name = model_name or robot.name
    r = robot.params.r
    spec = mujoco.MjSpec()
    spec.modelname = name
    spec.compiler.degree = False
    spec.compiler.autolimits = True
    spec.option.timestep = TIMESTEP
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_DISCRETE
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    _defaults(spec, name, robot)

    chassis = spec.worldbody.add_body(name="chassis", childclass=name)
    chassis.add_freejoint(name="root_joint")
    _chassis_inertia(chassis, robot)
    for i, shape in enumerate(robot.hull):
        geom = chassis.add_geom(name=_named("hull", i), default=spec.find_default("hull"))
        _place(geom, shape, r)
    for i, shape in enumerate(robot.supports):
        rho = min(shape.pos[2] + r - shape.lowest, r)  # vertical half-extent of the shape
        geom = chassis.add_geom(name=_named("caster", i), default=spec.find_default("caster"))
        geom.size = [rho, 0.0, 0.0]
        geom.pos = [shape.pos[0], shape.pos[1], rho]
        shown = chassis.add_geom(
            name=_named("caster_visual", i), default=spec.find_default("visual")
        )
        _place(shown, shape, r)
        shown.rgba = [0.2, 0.2, 0.2, 1.0]
    for i, shape in enumerate(robot.hull):
        shown = chassis.add_geom(name=_named("hull_visual", i), default=spec.find_default("visual"))
        _place(shown, shape, r)
        shown.rgba = [0.30, 0.45, 0.70, 0.6]
    for i, mesh in enumerate(robot.meshes):
        _add_mesh(spec, chassis, mesh, _named("chassis_mesh", i), r)
    _wheel_body(spec, chassis, "right", robot.right, robot)
    _wheel_body(spec, chassis, "left", robot.left, robot)

    for side in ("right", "left"):
        motor = spec.add_actuator(
            name=f"{side}_wheel",
            default=spec.find_default(name),
            target=f"{side}_wheel_joint",
            trntype=mujoco.mjtTrn.mjTRN_JOINT,
        )
        motor.set_to_motor()
        spec.add_sensor(
            name=f"{side}_wheel_vel",
            type=mujoco.mjtSensor.mjSENS_JOINTVEL,
            objtype=mujoco.mjtObj.mjOBJ_JOINT,
            objname=f"{side}_wheel_joint",
        )
    spec.add_key(name="home", qpos=[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    return spec
