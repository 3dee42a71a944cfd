"""MJCF text of an MjSpec at full precision, and the paper's parameters read back from MJCF.

``MjSpec.to_xml`` (MuJoCo 4.0.1) prints numbers with 6 significant digits, so a derived
inertia such as 1.1192419060003235e-05 would come back as 1.11924e-05. :func:`to_xml`
rewrites every number the robot's physics depends on from the spec itself.
:func:`params_from_model` reads ``r, b, a, m_c, m_w, I_c, I_w, I_m, d11, d22`` from a
compiled robot of the structure of ``models/diffdrive/diffdrive.xml``.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET

import mujoco
import numpy as np

from formation_ctrl.errors import ModelError
from formation_ctrl.params import DiffDriveParams


def _text(values) -> str:
    return " ".join(repr(float(v)) for v in np.atleast_1d(values))


def _fix_inertial(element: ET.Element, body: mujoco.MjsBody) -> None:
    inertial = element.find("inertial")
    if inertial is None:
        return
    for key in ("quat", "diaginertia", "fullinertia"):
        inertial.attrib.pop(key, None)
    inertial.set("pos", _text(body.ipos))
    inertial.set("mass", _text(body.mass))
    if np.all(np.isfinite(body.fullinertia)):
        inertial.set("fullinertia", _text(body.fullinertia))
    else:
        inertial.set("quat", _text(body.iquat))
        inertial.set("diaginertia", _text(body.inertia))


def _fix_default(element: ET.Element, default: mujoco.MjsDefault) -> None:
    for child in element:
        if child.tag == "geom":
            for key in ("size", "friction", "solref"):
                if key in child.attrib:
                    child.set(key, _text(getattr(default.geom, key)))
        elif child.tag == "joint":
            for key in ("damping", "armature"):
                if key in child.attrib:
                    value = getattr(default.joint, key)
                    child.set(key, _text(value[0] if key == "damping" else value))
        elif child.tag == "general" and "ctrlrange" in child.attrib:
            child.set("ctrlrange", _text(default.actuator.ctrlrange))


def to_xml(spec: mujoco.MjSpec) -> str:
    """``spec.to_xml()`` with bodies, inertials, geoms, joints, defaults and meshes at
    full (repr) precision."""
    root = ET.fromstring(spec.to_xml())
    for element in root.iter("default"):
        name = element.get("class")
        if name is not None:
            _fix_default(element, spec.find_default(name))
    for element in root.iter("body"):
        body = spec.body(element.get("name"))
        for key in ("pos", "quat"):
            if key in element.attrib:
                element.set(key, _text(getattr(body, key)))
        _fix_inertial(element, body)
    for element in root.iter("geom"):
        if element.get("name") is None:
            continue
        geom = spec.geom(element.get("name"))
        for key in ("size", "pos", "quat"):
            if key in element.attrib:
                element.set(key, _text(getattr(geom, key)))
    for element in root.iter("joint"):
        if element.get("name") is None:
            continue
        joint = spec.joint(element.get("name"))
        if "damping" in element.attrib:
            element.set("damping", _text(joint.damping[0]))
        if "armature" in element.attrib:
            element.set("armature", _text(joint.armature))
    for element in root.iter("mesh"):
        if "scale" in element.attrib:
            element.set("scale", _text(spec.mesh(element.get("name")).scale))
    ET.indent(root, space="  ")
    return ET.tostring(root, encoding="unicode") + "\n"


def _body_tensor(model: mujoco.MjModel, body: int) -> np.ndarray:
    """Inertia tensor about the body's centre of mass, in the body frame."""
    R = np.zeros(9)
    mujoco.mju_quat2Mat(R, model.body_iquat[body])
    R = R.reshape(3, 3)
    return R @ np.diag(model.body_inertia[body]) @ R.T


def _axle_moment(model: mujoco.MjModel, body: int, tensor: np.ndarray) -> float:
    """Moment about the hinge line (the body's y axis through its origin)."""
    dx, _, dz = model.body_ipos[body]
    return float(tensor[1, 1] + model.body_mass[body] * (dx * dx + dz * dz))


def params_from_model(model: mujoco.MjModel, prefix: str = "") -> DiffDriveParams:
    """The paper's parameters of the robot named ``prefix`` in a compiled model.

    Expects bodies ``chassis``, ``right_wheel``, ``left_wheel``, hinges
    ``right_wheel_joint``/``left_wheel_joint`` about the wheel body's y axis, sphere
    geoms ``right_wheel``/``left_wheel`` (radius r). I_w is the moment about the hinge
    line plus the joint armature.
    """
    def ident(kind: mujoco.mjtObj, name: str) -> int:
        i = mujoco.mj_name2id(model, kind, prefix + name)
        if i < 0:
            raise ModelError(f"model has no {kind.name[6:].lower()} '{prefix + name}'")
        return i

    chassis = ident(mujoco.mjtObj.mjOBJ_BODY, "chassis")
    wheels = [ident(mujoco.mjtObj.mjOBJ_BODY, f"{s}_wheel") for s in ("right", "left")]
    joints = [ident(mujoco.mjtObj.mjOBJ_JOINT, f"{s}_wheel_joint") for s in ("right", "left")]
    geoms = [ident(mujoco.mjtObj.mjOBJ_GEOM, f"{s}_wheel") for s in ("right", "left")]
    dofs = [model.jnt_dofadr[j] for j in joints]
    tensors = [_body_tensor(model, w) for w in wheels]
    I_c = _body_tensor(model, chassis)[2, 2]
    return DiffDriveParams(
        r=float(np.mean([model.geom_size[g, 0] for g in geoms])),
        b=0.5 * float(model.body_pos[wheels[1], 1] - model.body_pos[wheels[0], 1]),
        a=float(model.body_ipos[chassis, 0] - 0.5 * (model.body_pos[wheels[0], 0]
                                                       + model.body_pos[wheels[1], 0])),
        m_c=float(model.body_mass[chassis]),
        m_w=float(np.mean(model.body_mass[wheels])),
        I_c=float(I_c),
        I_w=float(np.mean([_axle_moment(model, w, t) + model.dof_armature[d]
                           for w, t, d in zip(wheels, tensors, dofs, strict=True)])),
        I_m=float(np.mean([t[2, 2] for t in tensors])),
        d11=float(model.dof_damping[dofs[0]]),
        d22=float(model.dof_damping[dofs[1]]),
    )
