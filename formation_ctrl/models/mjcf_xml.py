"""MJCF text of an MjSpec at full precision, and the paper's parameters read back from MJCF.

``MjSpec.to_xml`` (MuJoCo 4.0.1) prints numbers with 6 significant digits, so a derived
inertia such as 1.1192419060003235e-05 would come back as 1.11924e-05. :func:`to_xml`
rewrites every number the robot's physics depends on from the spec itself.
:func:`params_from_model` reads ``r, b, a, m_c, m_w, I_c, I_w, I_m, d11, d22`` from any
compiled differential-drive robot (found by its two wheel hinges, not by names): the one
reader of the paper's parameters, used by the model loader, the scenario and the plant.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass

import mujoco
import numpy as np

from formation_ctrl.errors import ModelError
from formation_ctrl.params import DiffDriveParams

COAXIAL_COS = float(np.cos(np.deg2rad(2.0)))
"""A wheel's cylinder counts for its radius if its axis is within 2 degrees of the hinge's."""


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


def _quat_mat(quat: np.ndarray) -> np.ndarray:
    R = np.zeros(9)
    mujoco.mju_quat2Mat(R, quat)
    return R.reshape(3, 3)


def _wheel_joints(model: mujoco.MjModel, prefix: str, source: str) -> list[int]:
    """The two wheel hinges named ``prefix…``: the actuated hinges, or the only two hinges."""
    hinge = mujoco.mjtJoint.mjJNT_HINGE
    ours = {
        j
        for j in range(model.njnt)
        if model.jnt_type[j] == hinge
        and (mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j) or "").startswith(prefix)
    }
    actuated = [
        int(model.actuator_trnid[a, 0])
        for a in range(model.nu)
        if model.actuator_trntype[a] == mujoco.mjtTrn.mjTRN_JOINT
        and int(model.actuator_trnid[a, 0]) in ours
    ]
    joints = actuated or sorted(ours)
    if len(joints) != 2:
        named = f" named '{prefix}…'" if prefix else ""
        raise ModelError(f"{source} has {len(joints)} wheel hinge joints{named}, expected 2")
    return joints


def _rest_frames(model: mujoco.MjModel, top: int) -> dict[int, tuple[np.ndarray, np.ndarray]]:
    """(rotation, position) of every body of the tree under ``top`` in ``top``'s frame, at the
    model's reference configuration (bodies are numbered parents first)."""
    frames = {top: (np.eye(3), np.zeros(3))}
    for b in np.flatnonzero(model.body_rootid == model.body_rootid[top]):
        parent = int(model.body_parentid[b])
        if b != top and parent in frames:
            R, p = frames[parent]
            frames[int(b)] = (R @ _quat_mat(model.body_quat[b]), p + R @ model.body_pos[b])
    return frames


@dataclass(frozen=True)
class _Mass:
    """One body's mass, centre of mass and inertia tensor about it, in the chassis frame."""

    m: float
    com: np.ndarray
    tensor: np.ndarray


def _masses(model: mujoco.MjModel, frames: dict, chassis: int) -> dict[int, _Mass]:
    Rc, pc = frames[chassis]
    out = {}
    for b, (R, p) in frames.items():
        R, p = Rc.T @ R, Rc.T @ (p - pc)
        Ri = R @ _quat_mat(model.body_iquat[b])
        out[b] = _Mass(
            float(model.body_mass[b]),
            p + R @ model.body_ipos[b],
            Ri @ np.diag(model.body_inertia[b]) @ Ri.T,
        )
    return out


def _moment(parts: list[_Mass], point: np.ndarray, axis: np.ndarray) -> float:
    """Moment of inertia of ``parts`` about the line through ``point`` along unit ``axis``."""
    total = 0.0
    for part in parts:
        arm = np.cross(part.com - point, axis)
        total += float(axis @ part.tensor @ axis) + part.m * float(arm @ arm)
    return total


def _centre(parts: list[_Mass]) -> tuple[float, np.ndarray]:
    m = sum(part.m for part in parts)
    if len(parts) == 1:
        return m, parts[0].com
    return m, sum(part.m * part.com for part in parts) / m


def _wheel_radius(model: mujoco.MjModel, body: int, axis: np.ndarray, source: str) -> float:
    """The largest colliding sphere, or cylinder coaxial with the hinge, of the wheel body."""
    radii = []
    for g in np.flatnonzero(model.geom_bodyid == body):
        if not (model.geom_contype[g] or model.geom_conaffinity[g]):
            continue
        kind = model.geom_type[g]
        coaxial = abs(_quat_mat(model.geom_quat[g])[:, 2] @ axis) >= COAXIAL_COS
        if kind == mujoco.mjtGeom.mjGEOM_SPHERE or (
            kind == mujoco.mjtGeom.mjGEOM_CYLINDER and coaxial
        ):
            radii.append(float(model.geom_size[g, 0]))
    if not radii:
        raise ModelError(
            f"{source}: wheel body {body} has no colliding sphere or coaxial "
            "cylinder to give its radius"
        )
    return max(radii)


def params_from_model(
    model: mujoco.MjModel, prefix: str = "", source: str = "the model"
) -> DiffDriveParams:
    """The parameters of eq. (1)-(3) of [Do2008] of one robot in a compiled model.

    The robot (``prefix``: its name prefix in a world of several) is found by structure,
    not by name: its wheels are its two actuated hinge joints (else its only two hinges);
    the chassis is the body they hang from, whose frame gives forward (x) and vertical (z);
    P0 is the midpoint of the two hinge anchors and the wheel at negative y is wheel 1
    (right). Everything of the robot's body tree but the wheels' subtrees is the chassis
    (m_c, P_c, I_c about the vertical through P_c, by the parallel-axis theorem; inertia
    tensors need not be diagonal in the body frame). Per wheel (subtree): m_w, I_w about
    the hinge line plus the joint armature, I_m about the vertical through its centre of
    mass (the paper's "about a wheel diameter": any diameter of a symmetric wheel), r the
    largest colliding sphere or coaxial cylinder; the two wheels' values are averaged.
    Measured at the model's reference configuration, in the chassis frame.
    """
    joints = _wheel_joints(model, prefix, source)
    wheels = [int(model.jnt_bodyid[j]) for j in joints]
    chassis = int(model.body_parentid[wheels[0]])
    if chassis != int(model.body_parentid[wheels[1]]) or chassis == 0:
        raise ModelError(f"{source}: the two wheels do not hang from one chassis body")
    frames = _rest_frames(model, int(model.body_rootid[chassis]))
    Rc, pc = frames[chassis]
    anchors, axes = [], []
    for j, w in zip(joints, wheels, strict=True):
        R, p = frames[w]
        anchors.append(Rc.T @ (p + R @ model.jnt_pos[j] - pc))
        axes.append(Rc.T @ R @ model.jnt_axis[j])
    if anchors[0][1] > anchors[1][1]:  # right wheel (negative y) first
        joints, wheels, anchors, axes = joints[::-1], wheels[::-1], anchors[::-1], axes[::-1]
    p0 = 0.5 * (anchors[0] + anchors[1])
    parts = _masses(model, frames, chassis)

    def subtree(body: int) -> list[int]:
        def below(b: int) -> bool:
            while b not in (body, 0):
                b = int(model.body_parentid[b])
            return b == body

        return [b for b in parts if below(b)]

    wheel_bodies = [subtree(w) for w in wheels]
    in_wheels = {b for bodies in wheel_bodies for b in bodies}
    m_c, P_c = _centre([parts[b] for b in parts if b not in in_wheels])
    if not m_c > 0.0:
        raise ModelError(f"{source}: the chassis has no mass")
    z = np.array([0.0, 0.0, 1.0])
    I_c = _moment([parts[b] for b in parts if b not in in_wheels], P_c, z)
    m_w, I_w, I_m, r = [], [], [], []
    for j, w, bodies, anchor, axis in zip(joints, wheels, wheel_bodies, anchors, axes, strict=True):
        mass, com = _centre([parts[b] for b in bodies])
        m_w.append(mass)
        I_w.append(
            _moment([parts[b] for b in bodies], anchor, axis)
            + float(model.dof_armature[model.jnt_dofadr[j]])
        )
        I_m.append(_moment([parts[b] for b in bodies], com, z))
        r.append(_wheel_radius(model, w, model.jnt_axis[j], source))
    return DiffDriveParams(
        r=float(np.mean(r)),
        b=0.5 * float(np.linalg.norm(anchors[1] - anchors[0])),
        a=float(P_c[0] - p0[0]),
        m_c=float(m_c),
        m_w=float(np.mean(m_w)),
        I_c=I_c,
        I_w=float(np.mean(I_w)),
        I_m=float(np.mean(I_m)),
        d11=float(model.dof_damping[model.jnt_dofadr[joints[0]]]),
        d22=float(model.dof_damping[model.jnt_dofadr[joints[1]]]),
    )
