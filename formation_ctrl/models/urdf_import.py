"""Derive the parameters of [Do2008]'s robot (Fig. 1, eq. 3) from a differential-drive URDF.

Steps (each one documented where it is done, and repeated in a generated model's README):

1. Parse the file (:mod:`formation_ctrl.models.urdf_tree`), place every link at the zero
   configuration in the root link's frame (x forward, y left, z up).
2. Wheel joints: the two named ones, or else every ``continuous`` joint hanging from a
   link rigidly attached to the root whose axis, in the root frame, lies within
   :data:`AXLE_TOLERANCE_RAD` of the lateral (y) axis. Exactly two must qualify; the
   one at negative y is wheel 1 (right).
3. P0 = midpoint of the two wheel joint origins; b = half their lateral distance.
4. Wheel radius r: the wheel link's collision cylinder coaxial with the joint, or sphere.
5. Wheels: every link below a wheel joint, combined rigidly. m_w = their mass,
   I_w = moment about the axle line (+ ``rotor_inertia``), I_m = moment about the
   vertical line through the wheel's centre of mass.
6. Chassis: every other link, combined rigidly (inertias rotated into the root frame,
   parallel-axis theorem, full tensors): m_c, P_c, a = forward offset of P_c from P0,
   I_c = zz moment about the vertical line through P_c.
7. Damping, effort and speed limits per wheel: the URDF's ``<dynamics damping>`` /
   ``<limit effort velocity>`` where present, else the user's options, else a DC motor's
   torque-speed line (``DcMotor``), else damping 0 and no limits (with a warning).
8. Checks against the paper's assumptions (identical wheels, P_c on the axis of
   symmetry): each departure is a warning with the numbers; averages are used.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from formation_ctrl.models.geometry import MeshVisual, Shape, collision_shapes, mesh_visuals
from formation_ctrl.models.inertia import (
    MassProperties,
    combine,
    in_frame,
    is_physical,
    moment_about_line,
)
from formation_ctrl.models.urdf_tree import UrdfTree, load_urdf_tree
from formation_ctrl.params import DiffDriveParams

if TYPE_CHECKING:  # only annotations here; urdf_tree imports it to read a URDF
    import yourdfpy

AXLE_TOLERANCE_RAD = np.deg2rad(2.0)
"""How far a wheel joint's axis may lean from the lateral axis (the Burger's wheels lean
8e-4 rad: its file rotates them by rpy=-1.57, not -pi/2)."""

SYMMETRY_RTOL = 1e-6
"""Relative difference between the two wheels' r, m_w, I_w, I_m above which we warn."""

LATERAL_TOL_M = 1e-9
"""|y| of the chassis centre of mass above which we warn [m]."""

SUPPORT_BAND_M = 2e-3
"""Chassis collision shapes whose lowest point is within this of the lowest one are the
supports (casters) [m]."""


class UrdfImportWarning(UserWarning):
    """The URDF departs from the paper's assumptions, or lacks something we had to assume."""


@dataclass(frozen=True)
class DcMotor:
    """A voltage-driven DC gear motor at the wheel, from its datasheet.

    Torque-speed line tau = stall_torque - (stall_torque / no_load_speed) * omega: a
    torque source in [-stall_torque, stall_torque] plus viscous damping
    stall_torque / no_load_speed, which is the paper's d_jj (eq. 2).
    """

    stall_torque: float
    no_load_speed: float
    source: str

    @property
    def damping(self) -> float:
        """Back-EMF damping at the wheel [N m s/rad]."""
        return self.stall_torque / self.no_load_speed


@dataclass(frozen=True)
class WheelImport:
    """One wheel as found in the URDF; positions in the chassis frame (origin P0)."""

    joint: str
    link: str
    position: np.ndarray
    axis: np.ndarray
    radius: float
    body: MassProperties
    I_w: float
    I_m: float
    damping: float
    damping_source: str
    effort: float | None
    effort_source: str
    speed_limit: float | None
    speed_limit_source: str
    shapes: tuple[Shape, ...]
    meshes: tuple[MeshVisual, ...]


@dataclass(frozen=True)
class ImportedRobot:
    """A URDF robot mapped onto [Do2008]'s model.

    Frames: the chassis frame has its origin at P0 and the root link's axes; ``chassis``
    is expressed in it. ``base_height`` is the root link origin's height above the
    ground; the ground is at z = -r in the chassis frame. ``hull`` and ``supports`` are
    chassis collision shapes (``supports``: the lowest ones, the casters).
    """

    name: str
    source: Path
    params: DiffDriveParams
    right: WheelImport
    left: WheelImport
    chassis: MassProperties
    p0_in_root: np.ndarray
    base_height: float
    hull: tuple[Shape, ...]
    supports: tuple[Shape, ...]
    meshes: tuple[MeshVisual, ...]
    skipped_visuals: tuple[str, ...]
    rotor_inertia: float
    warnings: tuple[str, ...]

    @property
    def effort(self) -> float | None:
        """Torque limit of the weaker wheel [N m], None if unlimited."""
        limits = [w.effort for w in (self.right, self.left) if w.effort is not None]
        return min(limits) if limits else None

    @property
    def wheel_speed_limit(self) -> float | None:
        """Speed limit of the slower wheel [rad/s], None if unknown."""
        limits = [w.speed_limit for w in (self.right, self.left) if w.speed_limit is not None]
        return min(limits) if limits else None


def _rigid_group(tree: UrdfTree, start: str, stop: set[str]) -> tuple[list[str], list[str]]:
    """Links reachable from ``start`` without crossing a joint in ``stop``, and the movable
    joints crossed on the way (lumped rigidly at their zero position)."""
    links, movable, stack = [], [], [start]
    while stack:
        link = stack.pop()
        links.append(link)
        for joint in tree.children(link):
            if joint.name in stop:
                continue
            if joint.type != "fixed":
                movable.append(joint.name)
            stack.append(joint.child)
    return links, movable


def _axis_in_root(tree: UrdfTree, joint: yourdfpy.Joint) -> np.ndarray:
    axis = tree.joint_pose(joint)[:3, :3] @ np.asarray(joint.axis, dtype=float)
    return axis / np.linalg.norm(axis)


def _find_wheels(
    tree: UrdfTree, left: str | None, right: str | None
) -> tuple[yourdfpy.Joint, yourdfpy.Joint]:
    """Step 2: (right, left) wheel joints."""
    if (left is None) != (right is None):
        raise tree.fail("name both wheel joints (left_wheel and right_wheel) or neither")
    if left is not None and right is not None:
        for name in (left, right):
            if name not in tree.joints:
                raise tree.fail(f"no joint '{name}'; joints are {sorted(tree.joints)}")
            if tree.joints[name].type not in ("continuous", "revolute"):
                raise tree.fail(f"joint '{name}' is {tree.joints[name].type}, not a wheel")
        pair = [tree.joints[right], tree.joints[left]]
    else:
        movable = {j.name for j in tree.joints.values() if j.type != "fixed"}
        base, _ = _rigid_group(tree, tree.root, stop=movable)
        cos_tol = np.cos(AXLE_TOLERANCE_RAD)
        pair = [
            j
            for j in tree.joints.values()
            if j.type == "continuous"
            and j.parent in base
            and abs(_axis_in_root(tree, j)[1]) >= cos_tol
        ]
        if len(pair) != 2:
            continuous = sorted(j.name for j in tree.joints.values() if j.type == "continuous")
            what = (
                "no wheel joints"
                if not pair
                else f"{len(pair)} candidate wheel joints {sorted(j.name for j in pair)}"
            )
            raise tree.fail(
                f"{what} (continuous joints on the base with a lateral axis; continuous "
                f"joints: {continuous}); name them with left_wheel/right_wheel "
                "(--left-wheel/--right-wheel)"
            )
        pair.sort(key=lambda j: tree.joint_pose(j)[1, 3])
    y_right, y_left = (tree.joint_pose(j)[1, 3] for j in pair)
    if not y_right < 0.0 < y_left:
        raise tree.fail(
            f"wheel joints '{pair[0].name}' (y={y_right:.6g} m) and '{pair[1].name}' "
            f"(y={y_left:.6g} m) are not on either side of the root link's x axis"
        )
    return pair[0], pair[1]


def _link_mass(tree: UrdfTree, links: list[str], notes: list[str]) -> list[MassProperties]:
    """The inertials of ``links`` in the root frame; a tensor that no rigid body can have
    (a principal moment <= 0 or above the sum of the other two) is noted."""
    parts = []
    for name in links:
        inertial = tree.links[name].inertial
        if inertial is None:
            continue
        if not is_physical(inertial.inertia):
            notes.append(
                f"link '{name}': its inertia tensor is not physical "
                f"(principal moments {np.linalg.eigvalsh(inertial.inertia)})"
            )
        origin = np.eye(4) if inertial.origin is None else inertial.origin
        if not np.all(np.isfinite(origin)):
            raise tree.fail(f"link '{name}': its <inertial> <origin> is not finite numbers")
        parts.append(in_frame(inertial.mass, tree.link_pose[name] @ origin, inertial.inertia))
    return parts


def _combined(tree: UrdfTree, parts: list[MassProperties], what: str) -> MassProperties:
    """Rigid combination of ``parts``; an error if MuJoCo could not accept the result."""
    body = combine(parts)
    if not is_physical(body.inertia):
        raise tree.fail(
            f"the {what}'s combined inertia is not physical (principal moments "
            f"{np.linalg.eigvalsh(body.inertia)} kg m^2)"
        )
    return body


def _wheel_radius(tree: UrdfTree, joint: yourdfpy.Joint, given: float | None) -> float:
    """Step 4."""
    if given is not None:
        return float(given)
    link = tree.links[joint.child]
    axis = np.asarray(joint.axis, dtype=float) / np.linalg.norm(joint.axis)
    radii = []
    for collision in link.collisions:
        geometry = collision.geometry
        rotation = np.eye(3) if collision.origin is None else collision.origin[:3, :3]
        if geometry.sphere is not None:
            radii.append(geometry.sphere.radius)
        elif geometry.cylinder is not None and abs(rotation[:, 2] @ axis) >= np.cos(
            AXLE_TOLERANCE_RAD
        ):
            radii.append(geometry.cylinder.radius)
    if not radii:
        raise tree.fail(
            f"wheel link '{link.name}' has no sphere or axle-aligned cylinder collision: "
            "cannot derive the wheel radius (give wheel_radius)"
        )
    return float(max(radii))


def _pick(
    name: str,
    urdf_value: float | None,
    option: float | None,
    motor_value: float | None,
    motor: DcMotor | None,
    fallback: float | None,
    notes: list[str],
) -> tuple[float | None, str]:
    """Step 7: the URDF's value, else the option, else the motor's, else the fallback."""
    if urdf_value is not None:
        if option is not None and option != urdf_value:
            notes.append(f"{name}: the URDF gives {urdf_value:g}; option {option:g} ignored")
        return float(urdf_value), "URDF"
    if option is not None:
        return float(option), "option"
    if motor is not None and motor_value is not None:
        return float(motor_value), f"motor ({motor.source})"
    notes.append(f"{name}: not in the URDF nor given; using {fallback}")
    return fallback, "default"


def _urdf_number(
    tree: UrdfTree, label: str, what: str, raw, notes: list[str], positive: bool = True
) -> float | None:
    """A joint's ``damping``/``effort``/``velocity`` as a number; a limit <= 0 (some files
    write 0 for "none") is ignored with a note, a damping < 0 or a non-number is an error."""
    if raw is None:
        return None
    try:
        value = float(raw)
    except ValueError:
        raise tree.fail(f"{label}: {what} '{raw}' is not a number") from None
    if positive and not value > 0.0:
        notes.append(f"{label}: URDF {what} {value:g} is not positive; ignored")
        return None
    if value < 0.0 or not np.isfinite(value):
        raise tree.fail(f"{label}: {what} {value:g} is negative or not finite")
    return value


def _wheel(tree, joint, p0, radius, opts, notes) -> WheelImport:
    """Steps 5 and 7 for one wheel."""
    links, movable = _rigid_group(tree, joint.child, stop=set())
    if movable:
        notes.append(f"joints {movable} below wheel '{joint.name}' treated as rigid")
    parts = _link_mass(tree, links, notes)
    if not parts:
        raise tree.fail(f"wheel link '{joint.child}' has no <inertial> (missing inertials)")
    body = _combined(tree, parts, f"wheel '{joint.child}'")
    body = MassProperties(body.mass, body.com - p0, body.inertia)
    origin = tree.joint_pose(joint)[:3, 3] - p0
    axis = _axis_in_root(tree, joint)
    off_axle = np.linalg.norm(np.cross(body.com - origin, axis))
    if off_axle > 1e-9:
        notes.append(f"wheel '{joint.child}': centre of mass {off_axle:.3g} m off the axle")
    I_w = moment_about_line(body, origin, axis) + opts["rotor_inertia"]
    I_m = moment_about_line(body, body.com, np.array([0.0, 0.0, 1.0]))
    dyn, lim, motor = joint.dynamics, joint.limit, opts["motor"]
    label = f"wheel '{joint.name}'"
    urdf_damping = _urdf_number(
        tree, label, "damping", None if dyn is None else dyn.damping, notes, positive=False
    )
    urdf_effort = _urdf_number(tree, label, "effort", None if lim is None else lim.effort, notes)
    urdf_speed = _urdf_number(tree, label, "velocity", None if lim is None else lim.velocity, notes)
    damping, damping_src = _pick(
        f"{label} damping",
        urdf_damping,
        opts["damping"],
        None if motor is None else motor.damping,
        motor,
        0.0,
        notes,
    )
    effort, effort_src = _pick(
        f"{label} effort",
        urdf_effort,
        opts["effort"],
        None if motor is None else motor.stall_torque,
        motor,
        None,
        notes,
    )
    speed, speed_src = _pick(
        f"{label} velocity limit",
        urdf_speed,
        opts["wheel_speed_limit"],
        None if motor is None else motor.no_load_speed,
        motor,
        None,
        notes,
    )
    frame = _translation(origin + p0)
    shapes, _ = collision_shapes(tree, links, frame, ground_z=-radius)
    meshes, missing = mesh_visuals(tree, links, frame)
    notes.extend(f"visual mesh not found, skipped: {m}" for m in missing)
    return WheelImport(
        joint.name,
        joint.child,
        origin,
        axis,
        radius,
        body,
        I_w,
        I_m,
        float(damping),
        damping_src,
        effort,
        effort_src,
        speed,
        speed_src,
        shapes,
        meshes,
    )


def _translation(p: np.ndarray) -> np.ndarray:
    pose = np.eye(4)
    pose[:3, 3] = p
    return pose


def _mean_if_equal(label: str, right: float, left: float, notes: list[str]) -> float:
    """Step 8: the paper's wheels are identical."""
    if abs(right - left) > SYMMETRY_RTOL * max(abs(right), abs(left)):
        notes.append(
            f"wheels differ in {label}: right {right:.9g}, left {left:.9g}; "
            f"using the mean {0.5 * (right + left):.9g} (the paper assumes them equal)"
        )
    return 0.5 * (right + left)


def import_diffdrive_urdf(
    path: str | Path,
    *,
    left_wheel: str | None = None,
    right_wheel: str | None = None,
    damping: float | None = None,
    effort: float | None = None,
    wheel_speed_limit: float | None = None,
    motor: DcMotor | None = None,
    wheel_radius: float | None = None,
    rotor_inertia: float = 0.0,
) -> ImportedRobot:
    """Map a differential-drive URDF onto the parameters of eq. (3) of [Do2008].

    See the module docstring for the steps. ``damping`` [N m s/rad], ``effort`` [N m]
    and ``wheel_speed_limit`` [rad/s] apply to wheels whose URDF joint lacks them;
    ``motor`` derives all three from a datasheet; with none of these: damping 0, no
    limits. ``rotor_inertia`` [kg m^2] (the motor's rotor inertia reflected through the
    gear, which a URDF does not hold) is added to I_w and becomes the joint's armature.
    Departures from the paper's assumptions are :class:`UrdfImportWarning` s, also kept
    in ``ImportedRobot.warnings``. Raises ``UrdfImportError`` (one line) on a bad file.
    """
    tree = load_urdf_tree(path)
    notes: list[str] = []
    right_joint, left_joint = _find_wheels(tree, left_wheel, right_wheel)
    o_right, o_left = (tree.joint_pose(j)[:3, 3] for j in (right_joint, left_joint))
    p0 = 0.5 * (o_right + o_left)
    if abs(o_right[0] - o_left[0]) > 1e-9 or abs(o_right[2] - o_left[2]) > 1e-9:
        notes.append(f"wheel origins differ in x or z: right {o_right}, left {o_left}")
    radii = [_wheel_radius(tree, j, wheel_radius) for j in (right_joint, left_joint)]
    opts = {
        "damping": damping,
        "effort": effort,
        "wheel_speed_limit": wheel_speed_limit,
        "motor": motor,
        "rotor_inertia": float(rotor_inertia),
    }
    right, left = (
        _wheel(tree, j, p0, r, opts, notes)
        for j, r in zip((right_joint, left_joint), radii, strict=True)
    )

    chassis_links, movable = _rigid_group(tree, tree.root, stop={right.joint, left.joint})
    if movable:
        notes.append(f"joints {sorted(movable)} are not wheels: treated as rigid at zero")
    parts = _link_mass(tree, chassis_links, notes)
    if not parts:
        raise tree.fail("no link of the chassis has an <inertial> (missing inertials)")
    chassis = _combined(tree, parts, "chassis")
    chassis = MassProperties(chassis.mass, chassis.com - p0, chassis.inertia)
    if abs(chassis.com[1]) > LATERAL_TOL_M:
        notes.append(
            f"chassis centre of mass is {chassis.com[1]:.6g} m off the axis of "
            "symmetry (lateral); the paper assumes 0"
        )

    r = _mean_if_equal("radius r [m]", right.radius, left.radius, notes)
    params = DiffDriveParams(
        r=r,
        b=0.5 * float(o_left[1] - o_right[1]),
        a=float(chassis.com[0]),
        m_c=chassis.mass,
        m_w=_mean_if_equal("mass m_w [kg]", right.body.mass, left.body.mass, notes),
        I_c=float(chassis.inertia[2, 2]),
        I_w=_mean_if_equal("I_w [kg m^2]", right.I_w, left.I_w, notes),
        I_m=_mean_if_equal("I_m [kg m^2]", right.I_m, left.I_m, notes),
        d11=right.damping,
        d22=left.damping,
    )
    shapes, skipped_collisions = collision_shapes(tree, chassis_links, _translation(p0), -r)
    notes.extend(f"collision mesh not used: {m}" for m in skipped_collisions)
    meshes, missing = mesh_visuals(tree, chassis_links, _translation(p0))
    notes.extend(f"visual mesh not found, skipped: {m}" for m in missing)
    supports, hull = _split_supports(tree, shapes, r)
    _check_tipping(chassis, (right, left), supports, notes)
    for note in notes:
        warnings.warn(f"{tree.path}: {note}", UrdfImportWarning, stacklevel=2)
    return ImportedRobot(
        name=tree.robot.name,
        source=tree.path,
        params=params,
        right=right,
        left=left,
        chassis=chassis,
        p0_in_root=p0,
        base_height=r - float(p0[2]),
        hull=hull,
        supports=supports,
        meshes=meshes,
        skipped_visuals=tuple(n.split(": ", 1)[1] for n in notes if n.startswith("visual mesh")),
        rotor_inertia=float(rotor_inertia),
        warnings=tuple(notes),
    )


def _check_tipping(
    chassis: MassProperties, wheels, supports: tuple[Shape, ...], notes: list[str]
) -> None:
    """Warn if the whole robot's centre of mass lies outside the span, along x, of the
    wheel contacts (x of the wheels) and the supports: it would tip over."""
    robot = combine([chassis, *(w.body for w in wheels)])
    xs = [w.position[0] for w in wheels] + [s.pos[0] for s in supports]
    if not min(xs) <= robot.com[0] <= max(xs):
        notes.append(
            f"the centre of mass (x = {robot.com[0]:.6g} m) is outside the wheels "
            f"and supports (x in [{min(xs):.6g}, {max(xs):.6g}] m): it would tip"
        )


def _split_supports(
    tree: UrdfTree, shapes: tuple[Shape, ...], r: float
) -> tuple[tuple[Shape, ...], tuple[Shape, ...]]:
    """The lowest chassis shapes are the supports (casters); they must reach below the
    axle. The rest is the hull."""
    if not shapes:
        raise tree.fail("the chassis has no primitive collision geometry: no caster/support")
    lowest = min(s.lowest for s in shapes)
    if lowest >= r:
        raise tree.fail(
            f"no chassis collision geometry reaches below the axle "
            f"(lowest point {lowest:.4g} m above the ground, r = {r:.4g} m)"
        )
    supports = tuple(s for s in shapes if s.lowest <= lowest + SUPPORT_BAND_M)
    hull = tuple(s for s in shapes if s.lowest > lowest + SUPPORT_BAND_M)
    return supports, hull
