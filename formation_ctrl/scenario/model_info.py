"""What a scenario needs to know about a robot model: its kind, true parameters, torque limit.

The true parameters (:class:`~formation_ctrl.params.DiffDriveParams`) give the true Theta
from which ``theta_hat0`` fractions are taken, and the dimensions ``r, b`` the controller
may know (Assumption 1.3). The model's actuator limits give the default torque limit.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np

import formation_ctrl
from formation_ctrl.errors import ModelError
from formation_ctrl.params import DiffDriveParams

MODEL_SUFFIXES = {".xml": "mjcf", ".mjcf": "mjcf", ".urdf": "urdf"}
ROOT_TAGS = {"mjcf": "mujoco", "urdf": "robot"}


def models_dirs() -> list[Path]:
    """Where bare model names are looked up: the package's ``models/`` (next to the package
    in a source checkout, or inside it when installed)."""
    pkg = Path(formation_ctrl.__file__).resolve().parent
    return [pkg / "models", pkg.parent / "models"]


def resolve_model_path(name: str, base_dir: Path) -> Path:
    """A model path as written in a scenario: absolute, relative to the YAML file's
    directory, or relative to the package's models directory (in that order)."""
    raw = Path(name).expanduser()
    candidates = [raw] if raw.is_absolute() else [base_dir / raw, *(d / raw for d in models_dirs())]
    for candidate in candidates:
        if candidate.is_file():
            return candidate.resolve()
    tried = ", ".join(str(c) for c in candidates)
    raise ModelError(f"no model file '{name}' (looked in {tried})")


def model_kind(path: Path) -> str:
    """``mjcf`` or ``urdf`` from the suffix and the XML root element; ModelError otherwise."""
    kind = MODEL_SUFFIXES.get(path.suffix.lower())
    if kind is None:
        raise ModelError(f"'{path.name}' has suffix '{path.suffix}', not .xml/.mjcf or .urdf")
    try:
        tag = ET.parse(path).getroot().tag
    except (ET.ParseError, OSError, ValueError) as err:
        raise ModelError(f"'{path.name}' is not readable XML ({err})") from None
    if tag != ROOT_TAGS[kind]:
        raise ModelError(f"'{path.name}' has root <{tag}>, expected <{ROOT_TAGS[kind]}>")
    return kind


@dataclass(frozen=True)
class ModelInfo:
    """``params``: true physical parameters; ``torque_limit``: the actuators' limit on the
    wheel torque [N m] (None if the model sets none)."""

    kind: str
    params: DiffDriveParams
    torque_limit: float | None


def read_model(path: Path) -> ModelInfo:
    """Compile a robot model with MuJoCo and read its parameters.

    The parameters are measured from the compiled bodies (for the package's
    ``diffdrive/diffdrive.xml`` they are the paper's, :data:`~formation_ctrl.params.PAPER_ROBOT`).
    """
    import mujoco  # the scenario module needs MuJoCo only for reading robot models

    kind = model_kind(path)
    try:
        spec = mujoco.MjSpec.from_file(str(path))
        root = spec.worldbody.first_body()
        if kind == "urdf" and root is not None and root.first_joint() is None:
            root.add_freejoint()  # otherwise MuJoCo welds the root link to the world
        model = spec.compile()
    except Exception as err:  # mujoco raises ValueError, but the message is the point
        raise ModelError(
            f"MuJoCo cannot compile '{path.name}': {str(err).splitlines()[0]}"
        ) from None
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    wheels = _wheel_joints(model, path)
    params = _measure(model, data, wheels, path)
    return ModelInfo(kind=kind, params=params, torque_limit=_torque_limit(model))


def _wheel_joints(model, path: Path) -> list[int]:
    """The two wheel hinges: the actuated hinge joints, or the only two hinges."""
    hinge = 3  # mjJNT_HINGE
    actuated = [
        int(model.actuator_trnid[a, 0])
        for a in range(model.nu)
        if model.actuator_trntype[a] == 0 and model.jnt_type[model.actuator_trnid[a, 0]] == hinge
    ]
    joints = actuated or [j for j in range(model.njnt) if model.jnt_type[j] == hinge]
    if len(joints) != 2:
        raise ModelError(f"'{path.name}' has {len(joints)} wheel hinge joints, expected 2")
    return joints


def _measure(model, data, wheels: list[int], path: Path) -> DiffDriveParams:
    """Eq. (1)-(3) inputs from a compiled model: P0 is the midpoint of the wheel anchors,
    forward is the chassis' x axis, the chassis is everything of the robot but the wheels."""
    anchors = np.array([data.xanchor[j] for j in wheels])
    p0 = anchors.mean(axis=0)
    wheel_bodies = [int(model.jnt_bodyid[j]) for j in wheels]
    chassis = int(model.body_parentid[wheel_bodies[0]])
    if chassis != int(model.body_parentid[wheel_bodies[1]]) or chassis == 0:
        raise ModelError(f"'{path.name}': the two wheels do not hang from one chassis body")
    forward = data.xmat[chassis].reshape(3, 3)[:, 0].copy()
    forward[2] = 0.0
    forward /= np.linalg.norm(forward)
    left = np.array([-forward[1], forward[0], 0.0])
    order = np.argsort([(a - p0) @ left for a in anchors])  # right wheel (negative y) first
    wheels = [wheels[k] for k in order]
    wheel_bodies = [wheel_bodies[k] for k in order]

    def subtree(body: int) -> list[int]:
        return [b for b in range(model.nbody) if _ancestor(model, b, body)]

    top = chassis
    while int(model.body_parentid[top]) != 0:
        top = int(model.body_parentid[top])
    wheel_set = {b for w in wheel_bodies for b in subtree(w)}
    body_set = [b for b in subtree(top) if b not in wheel_set]
    masses = model.body_mass[body_set]
    m_c = float(masses.sum())
    if not m_c > 0.0:
        raise ModelError(f"'{path.name}': the chassis has no mass")
    com = (masses[:, None] * data.xipos[body_set]).sum(axis=0) / m_c
    z = np.array([0.0, 0.0, 1.0])
    I_c = 0.0
    for b, m in zip(body_set, masses, strict=True):
        d = data.xipos[b] - com
        I_c += _inertia_about(model, data, b, z) + m * (d[0] ** 2 + d[1] ** 2)
    r = min(_wheel_radius(model, w, path) for w in wheel_bodies)
    m_w = float(np.mean([model.body_subtreemass[w] for w in wheel_bodies]))
    axis = data.xaxis[wheels[0]]
    I_w = float(
        np.mean(
            [
                _inertia_about(model, data, w, axis) + model.dof_armature[model.jnt_dofadr[j]]
                for w, j in zip(wheel_bodies, wheels, strict=True)
            ]
        )
    )
    I_m = float(np.mean([_inertia_about(model, data, w, z) for w in wheel_bodies]))
    return DiffDriveParams(
        r=r,
        b=float(np.linalg.norm(anchors[0] - anchors[1]) / 2.0),
        a=float((com - p0) @ forward),
        m_c=m_c,
        m_w=m_w,
        I_c=float(I_c),
        I_w=I_w,
        I_m=I_m,
        d11=float(model.dof_damping[model.jnt_dofadr[wheels[0]]]),
        d22=float(model.dof_damping[model.jnt_dofadr[wheels[1]]]),
    )


def _ancestor(model, body: int, of: int) -> bool:
    while body != 0:
        if body == of:
            return True
        body = int(model.body_parentid[body])
    return of == 0


def _inertia_about(model, data, body: int, axis: np.ndarray) -> float:
    """Moment of inertia of one body about ``axis`` (world) through its centre of mass."""
    rot = data.ximat[body].reshape(3, 3)
    inertia = rot @ np.diag(model.body_inertia[body]) @ rot.T
    return float(axis @ inertia @ axis)


def _wheel_radius(model, body: int, path: Path) -> float:
    """The largest sphere / cylinder / ellipsoid radius among the wheel body's geoms."""
    round_types = {2, 4, 5}  # sphere, ellipsoid, cylinder
    radii = [
        float(model.geom_size[g, 0])
        for g in range(model.ngeom)
        if model.geom_bodyid[g] == body and model.geom_type[g] in round_types
    ]
    if not radii:
        raise ModelError(f"'{path.name}': wheel body {body} has no round geom to give its radius")
    return max(radii)


def _torque_limit(model) -> float | None:
    """The smallest wheel-torque bound of the motors: |ctrlrange| x gear and forcerange."""
    limits: list[float] = []
    for a in range(model.nu):
        gear = abs(float(model.actuator_gear[a, 0]))
        if model.actuator_ctrllimited[a]:
            limits.append(gear * float(np.max(np.abs(model.actuator_ctrlrange[a]))))
        if model.actuator_forcelimited[a]:
            limits.append(float(np.max(np.abs(model.actuator_forcerange[a]))))
    return min(limits) if limits else None
