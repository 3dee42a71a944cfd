"""URDF geometry in the chassis frame: collision primitives (hull, casters) and meshes.

A URDF's collision primitives (box, cylinder, sphere) become MJCF geoms; meshes are
looked up on disk (``package://pkg/rest`` is searched for as ``rest`` next to the URDF
and up to three folders above it, within what :mod:`formation_ctrl.models.access`
allows) and those not found are reported by name.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from formation_ctrl.errors import ModelError
from formation_ctrl.models.access import allowed_roots, check_file
from formation_ctrl.models.urdf_tree import UrdfTree


@dataclass(frozen=True)
class Shape:
    """A collision primitive, placed in a body frame (chassis: origin P0, root axes).

    ``kind``: "box" | "cylinder" | "sphere"; ``size``: MJCF sizes (box half-extents,
    cylinder radius and half-length, sphere radius) [m]; ``quat``: (w, x, y, z);
    ``lowest``: height of its lowest point above the ground [m].
    """

    link: str
    kind: str
    size: tuple[float, ...]
    pos: np.ndarray
    quat: np.ndarray
    lowest: float


@dataclass(frozen=True)
class MeshVisual:
    """A visual mesh found on disk, placed in the chassis frame."""

    link: str
    file: Path
    scale: np.ndarray
    pos: np.ndarray
    quat: np.ndarray
    rgba: np.ndarray | None


def _quat(rotation: np.ndarray) -> np.ndarray:
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, np.ascontiguousarray(rotation).reshape(9))
    return quat


def _lowest(kind: str, size: tuple[float, ...], pose: np.ndarray, ground_z: float) -> float:
    """Lowest point of a primitive above the ground plane z = ground_z."""
    R, z = pose[:3, :3], pose[2, 3]
    if kind == "sphere":
        depth = size[0]
    elif kind == "box":
        depth = float(np.abs(R[2, :]) @ np.asarray(size))
    else:  # cylinder: half-length along its z axis, radius across it
        cz = abs(R[2, 2])
        depth = size[1] * cz + size[0] * np.sqrt(max(0.0, 1.0 - cz * cz))
    return float(z - depth - ground_z)


def _primitive(geometry) -> tuple[str, tuple[float, ...]] | None:
    if geometry.box is not None:
        return "box", tuple(0.5 * float(s) for s in geometry.box.size)
    if geometry.cylinder is not None:
        return "cylinder", (float(geometry.cylinder.radius), 0.5 * float(geometry.cylinder.length))
    if geometry.sphere is not None:
        return "sphere", (float(geometry.sphere.radius),)
    return None


def collision_shapes(
    tree: UrdfTree, links: list[str], frame: np.ndarray, ground_z: float
) -> tuple[tuple[Shape, ...], tuple[str, ...]]:
    """Collision primitives of ``links`` in the body frame whose pose in the root frame is
    ``frame`` (4, 4); ground at z = ``ground_z`` in that frame. Also the names of
    collision meshes left out (MuJoCo would need the file and a convex hull)."""
    to_body = np.linalg.inv(frame)
    shapes, skipped = [], []
    for name in links:
        for collision in tree.links[name].collisions:
            origin = np.eye(4) if collision.origin is None else collision.origin
            pose = to_body @ tree.link_pose[name] @ origin
            primitive = _primitive(collision.geometry)
            if primitive is None:
                mesh = collision.geometry.mesh
                skipped.append(f"{name}: collision {mesh.filename if mesh else '?'}")
                continue
            kind, size = primitive
            if not all(np.isfinite(v) and v > 0.0 for v in size) or not np.all(np.isfinite(pose)):
                raise tree.fail(
                    f"link '{name}': collision {kind} of size {size} or its "
                    "<origin> is not finite and positive"
                )
            shapes.append(
                Shape(
                    name,
                    kind,
                    size,
                    pose[:3, 3].copy(),
                    _quat(pose[:3, :3]),
                    _lowest(kind, size, pose, ground_z),
                )
            )
    return tuple(shapes), tuple(skipped)


def resolve_mesh(urdf_path: Path, filename: str) -> Path | None:
    """The file a URDF mesh reference points to (absolute), or None if it is not on disk
    or may not be opened (outside the model's folder and models/, not a regular file:
    :mod:`formation_ctrl.models.access`)."""
    urdf_path = urdf_path.resolve()
    roots = allowed_roots(urdf_path)
    if filename.startswith("file://"):
        candidates = [Path(filename[len("file://") :])]
    elif filename.startswith("package://"):
        rest = Path(*Path(filename[len("package://") :]).parts[1:])
        candidates = [f / rest for f in [urdf_path.parent, *list(urdf_path.parent.parents)[:3]]]
    else:
        candidates = [urdf_path.parent / filename]
    for candidate in candidates:
        try:
            found = check_file(candidate, roots, str(urdf_path), "mesh")
        except ModelError:
            continue
        if found is not None:
            return found
    return None


def _color(tree: UrdfTree, material) -> np.ndarray | None:
    """A visual's rgba: its own colour, else that of the robot-level material it names."""
    if material is None:
        return None
    if material.color is not None:
        return np.asarray(material.color.rgba, dtype=float)
    named = {m.name: m for m in tree.robot.materials}.get(material.name)
    return None if named is None or named.color is None else np.asarray(named.color.rgba)


def mesh_visuals(
    tree: UrdfTree, links: list[str], frame: np.ndarray
) -> tuple[tuple[MeshVisual, ...], tuple[str, ...]]:
    """Visual meshes of ``links`` found on disk, in the body frame placed at ``frame``,
    and the names of those not found (``link: filename``)."""
    to_body = np.linalg.inv(frame)
    found, missing = [], []
    for name in links:
        for visual in tree.links[name].visuals:
            mesh = None if visual.geometry is None else visual.geometry.mesh
            if mesh is None:
                continue
            path = resolve_mesh(tree.path, mesh.filename)
            if path is None:
                missing.append(f"{name}: {mesh.filename}")
                continue
            origin = np.eye(4) if visual.origin is None else visual.origin
            pose = to_body @ tree.link_pose[name] @ origin
            scale = np.ones(3) if mesh.scale is None else np.broadcast_to(mesh.scale, 3)
            color = _color(tree, visual.material)
            found.append(
                MeshVisual(
                    name,
                    path,
                    np.array(scale, dtype=float),
                    pose[:3, 3].copy(),
                    _quat(pose[:3, :3]),
                    color,
                )
            )
    return tuple(found), tuple(missing)
