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

from formation_ctrl.errors import ModelError
from formation_ctrl.models.access import models_dirs
from formation_ctrl.params import DiffDriveParams

MODEL_SUFFIXES = {".xml": "mjcf", ".mjcf": "mjcf", ".urdf": "urdf"}
ROOT_TAGS = {"mjcf": "mujoco", "urdf": "robot"}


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
    wheel torque [N m] (None if the model sets none); ``hull``: (k, 3) [x, y, radius]
    discs covering the hull in the chassis frame [m]
    (:func:`~formation_ctrl.world.footprint.hull_discs`)."""

    kind: str
    params: DiffDriveParams
    torque_limit: float | None
    hull: np.ndarray


def read_model(path: Path) -> ModelInfo:
    """Build a robot model as the MuJoCo plant does (a URDF through the importer,
    :func:`~formation_ctrl.models.loader.read_robot_spec`), compile it and measure its
    parameters with :func:`~formation_ctrl.models.mjcf_xml.params_from_model`.

    For the package's ``diffdrive/diffdrive.xml`` they are the paper's,
    :data:`~formation_ctrl.params.PAPER_ROBOT`.
    """
    # the scenario module needs MuJoCo (and the importer) only for reading robot models
    from formation_ctrl.models.loader import compile_robot, read_robot_spec
    from formation_ctrl.models.mjcf_xml import params_from_model
    from formation_ctrl.world.footprint import hull_discs

    kind = model_kind(path)
    source = f"'{path.name}'"
    model = compile_robot(read_robot_spec(path), source)
    params = params_from_model(model, source=source)
    return ModelInfo(
        kind=kind, params=params, torque_limit=_torque_limit(model), hull=hull_discs(model)
    )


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
