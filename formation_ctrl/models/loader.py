"""One entry point for a robot model named by a scenario: an MJCF file or a URDF."""

from __future__ import annotations

from pathlib import Path

import mujoco

from formation_ctrl.errors import ModelError
from formation_ctrl.models.access import check_mjcf_references
from formation_ctrl.models.mjcf_builder import build_mjcf
from formation_ctrl.models.urdf_import import import_diffdrive_urdf

MJCF_SUFFIXES = (".xml", ".mjcf")


def read_robot_spec(path: str | Path, **import_options) -> mujoco.MjSpec:
    """The robot's MjSpec: ``.urdf`` imported by :func:`import_diffdrive_urdf`
    (``import_options`` are its keyword options) and built by :func:`build_mjcf`;
    ``.xml``/``.mjcf`` read with ``MjSpec.from_file`` once every file it names is allowed
    (:mod:`formation_ctrl.models.access`)."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix == ".urdf":
        return build_mjcf(import_diffdrive_urdf(path, **import_options))
    if import_options:
        raise ModelError(f"{path}: import options {sorted(import_options)} apply to URDFs only")
    if suffix not in MJCF_SUFFIXES:
        raise ModelError(f"{path}: a robot model is a .xml/.mjcf (MJCF) or .urdf file")
    if not path.is_file():
        raise ModelError(f"{path}: no such file")
    check_mjcf_references(path)  # before MuJoCo opens what it names
    try:
        return mujoco.MjSpec.from_file(str(path))
    except ValueError as error:
        raise ModelError(f"{path}: {str(error).splitlines()[0]}") from None


def compile_robot(spec: mujoco.MjSpec, source: str) -> mujoco.MjModel:
    """``spec.compile()``; a MuJoCo compiler error becomes a one-line ModelError."""
    try:
        return spec.compile()
    except ValueError as error:
        raise ModelError(f"MuJoCo cannot compile {source}: {str(error).splitlines()[0]}") from None
