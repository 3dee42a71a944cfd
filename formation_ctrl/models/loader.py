"""One entry point for a robot model named by a scenario: an MJCF file or a URDF."""

from __future__ import annotations

from pathlib import Path

import mujoco

from formation_ctrl.errors import ModelError
from formation_ctrl.models.mjcf_builder import build_mjcf
from formation_ctrl.models.mjcf_xml import params_from_model
from formation_ctrl.models.urdf_import import import_diffdrive_urdf
from formation_ctrl.params import DiffDriveParams


def load_robot_model(path: str | Path, **import_options) -> tuple[mujoco.MjSpec, DiffDriveParams]:
    """The robot's MjSpec and the parameters of [Do2008] it has.

    ``.urdf``: imported by :func:`import_diffdrive_urdf` (``import_options`` are its
    keyword options) and built by :func:`build_mjcf`. ``.xml``: read with
    ``MjSpec.from_file``; the parameters are read back from the compiled model by
    :func:`params_from_model` (it must have the structure of models/diffdrive).
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix == ".urdf":
        robot = import_diffdrive_urdf(path, **import_options)
        return build_mjcf(robot), robot.params
    if import_options:
        raise ModelError(f"{path}: import options {sorted(import_options)} apply to URDFs only")
    if suffix != ".xml":
        raise ModelError(f"{path}: a robot model is a .xml (MJCF) or .urdf file")
    if not path.is_file():
        raise ModelError(f"{path}: no such file")
    try:
        spec = mujoco.MjSpec.from_file(str(path))
        model = spec.compile()
    except ValueError as error:
        raise ModelError(f"{path}: {str(error).splitlines()[0]}") from None
    return spec, params_from_model(model)
