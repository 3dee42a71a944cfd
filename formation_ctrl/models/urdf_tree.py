"""Read a URDF with yourdfpy, check what yourdfpy lets through, and place every link.

yourdfpy reads broken XML in "recover" mode and fills a missing ``ixx``/``iyy``/``izz``
with 1.0 and a missing ``<mass value>`` with 0, silently. The checks here run on the
raw XML first, so that a bad file gives one line naming the file and what is wrong.
Link poses are the forward kinematics at the zero configuration, in the root link's frame.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from formation_ctrl.errors import ModelError

if TYPE_CHECKING:  # imported where a URDF is read: ~1 s of yourdfpy and trimesh otherwise
    import yourdfpy


class UrdfImportError(ModelError):
    """A URDF that cannot be turned into a differential-drive robot (message: one line)."""


@dataclass(frozen=True)
class UrdfTree:
    """A parsed URDF: the yourdfpy robot, its root link and every link's pose (4, 4)."""

    path: Path
    robot: yourdfpy.Robot
    root: str
    links: dict[str, yourdfpy.Link]
    joints: dict[str, yourdfpy.Joint]
    parent_joint: dict[str, yourdfpy.Joint]
    link_pose: dict[str, np.ndarray]

    def fail(self, what: str) -> UrdfImportError:
        """An error naming this file."""
        return UrdfImportError(f"{self.path}: {what}")

    def children(self, link: str) -> list[yourdfpy.Joint]:
        """Joints whose parent is ``link``, in file order."""
        return [j for j in self.joints.values() if j.parent == link]

    def subtree(self, link: str) -> list[str]:
        """``link`` and every link below it."""
        out = [link]
        for joint in self.children(link):
            out.extend(self.subtree(joint.child))
        return out

    def joint_pose(self, joint: yourdfpy.Joint) -> np.ndarray:
        """Pose (4, 4) of a joint frame in the root frame (= its child link's pose)."""
        return self.link_pose[joint.child]


def _check_raw(path: Path) -> None:
    """What yourdfpy would accept silently: not XML, not a robot, incomplete inertials."""
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as error:
        raise UrdfImportError(f"{path}: not XML: {error}") from None
    if root.tag != "robot":
        raise UrdfImportError(f"{path}: not a URDF: root element is <{root.tag}>, not <robot>")
    for link in root.iter("link"):
        name = link.get("name", "?")
        inertial = link.find("inertial")
        if inertial is None:
            continue
        mass = inertial.find("mass")
        if mass is None or mass.get("value") is None:
            raise UrdfImportError(f"{path}: link '{name}': <inertial> has no <mass value=...>")
        value = _number(path, name, "mass", mass.get("value"))
        if not value > 0.0:
            raise UrdfImportError(f"{path}: link '{name}': mass {value} kg is not positive")
        inertia = inertial.find("inertia")
        missing = [k for k in ("ixx", "iyy", "izz") if inertia is None or inertia.get(k) is None]
        if missing:
            raise UrdfImportError(
                f"{path}: link '{name}': <inertial> lacks <inertia> {', '.join(missing)}"
            )
        for key in _INERTIA_KEYS:
            if inertia.get(key) is not None:
                _number(path, name, f"inertia {key}", inertia.get(key))
        for key in ("ixx", "iyy", "izz"):
            if _number(path, name, f"inertia {key}", inertia.get(key)) < 0.0:
                raise UrdfImportError(
                    f"{path}: link '{name}': inertia {key} = {inertia.get(key)} kg m^2 is negative"
                )


_INERTIA_KEYS = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")


def _number(path: Path, link: str, what: str, text: str) -> float:
    """A finite number written in the URDF; UrdfImportError naming the link otherwise."""
    try:
        value = float(text)
    except ValueError:
        raise UrdfImportError(f"{path}: link '{link}': {what} '{text}' is not a number") from None
    if not math.isfinite(value):
        raise UrdfImportError(f"{path}: link '{link}': {what} is {text}, not a finite number")
    return value


def _origin(joint: yourdfpy.Joint) -> np.ndarray:
    return np.eye(4) if joint.origin is None else np.asarray(joint.origin, dtype=float)


def load_urdf_tree(path: str | Path) -> UrdfTree:
    """Parse ``path`` and place every link at the zero configuration.

    Raises :class:`UrdfImportError` for: a missing file, not XML, not ``<robot>``, an
    ``<inertial>`` without mass or diagonal inertia, a mass or an inertia that is not a
    finite number, a non-positive mass, a negative diagonal inertia, joints naming
    unknown links, a link with two parents, or not exactly one root link.
    """
    path = Path(path)
    if not path.is_file():
        raise UrdfImportError(f"{path}: no such file")
    _check_raw(path)
    import yourdfpy

    try:
        urdf = yourdfpy.URDF.load(str(path), build_scene_graph=False, load_meshes=False)
    except Exception as error:  # yourdfpy raises bare KeyError/ValueError on bad files
        raise UrdfImportError(f"{path}: yourdfpy cannot read it: {error!r}") from None
    robot = urdf.robot
    links = {link.name: link for link in robot.links}
    joints = {joint.name: joint for joint in robot.joints}
    parent_joint: dict[str, yourdfpy.Joint] = {}
    for joint in robot.joints:
        for end in (joint.parent, joint.child):
            if end not in links:
                raise UrdfImportError(f"{path}: joint '{joint.name}' names unknown link '{end}'")
        if joint.child in parent_joint:
            raise UrdfImportError(f"{path}: link '{joint.child}' has two parent joints")
        parent_joint[joint.child] = joint
    roots = [name for name in links if name not in parent_joint]
    if len(roots) != 1:
        raise UrdfImportError(f"{path}: expected one root link, found {roots}")
    tree = UrdfTree(path, robot, roots[0], links, joints, parent_joint, {roots[0]: np.eye(4)})
    stack = [roots[0]]
    while stack:
        link = stack.pop()
        for joint in tree.children(link):
            if not np.all(np.isfinite(_origin(joint))):
                raise UrdfImportError(
                    f"{path}: joint '{joint.name}': its <origin> is not finite numbers"
                )
            tree.link_pose[joint.child] = tree.link_pose[link] @ _origin(joint)
            stack.append(joint.child)
    return tree
