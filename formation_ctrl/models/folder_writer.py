"""Write an imported robot as a menagerie-style model folder.

``<name>.xml`` (the robot), ``scene.xml`` (robot + floor + light), ``README.md`` (where
every number came from and the numbered steps), ``CHANGELOG.md``, the source URDF, and
``assets/`` with the visual meshes that were found.
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from datetime import UTC, datetime
from pathlib import Path

import mujoco
import numpy as np

from formation_ctrl import __version__
from formation_ctrl.errors import ConfigError, ModelError
from formation_ctrl.models import urdf_import
from formation_ctrl.models.loader import compile_robot
from formation_ctrl.models.mjcf_builder import CONTACT, TIMESTEP, build_mjcf
from formation_ctrl.models.mjcf_xml import to_xml
from formation_ctrl.models.urdf_import import AXLE_TOLERANCE_RAD, ImportedRobot, WheelImport
from formation_ctrl.safe_write import check_output, write_bytes

MIN_MUJOCO = "4.0.1"

_SCENE = """<mujoco model="{name} scene">
  <include file="{name}.xml"/>

  <statistic center="{cx!r} 0 {cz!r}" extent="{extent!r}"/>

  <visual>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>
    <global azimuth="120" elevation="-25"/>
  </visual>

  <asset>
    <texture type="skybox" builtin="gradient" rgb1="0.3 0.5 0.7" rgb2="0 0 0" width="512"
      height="3072"/>
    <texture type="2d" name="groundplane" builtin="checker" mark="edge" rgb1="0.2 0.3 0.4"
      rgb2="0.1 0.2 0.3" markrgb="0.8 0.8 0.8" width="300" height="300"/>
    <material name="groundplane" texture="groundplane" texuniform="true" texrepeat="5 5"
      reflectance="0.2"/>
  </asset>

  <worldbody>
    <light pos="0 0 10" dir="0 0 -1" directional="true"/>
    <geom name="floor" size="0 0 0.05" type="plane" material="groundplane" contype="0"
      conaffinity="1"/>
  </worldbody>
</mujoco>
"""


def _robot_xml(robot: ImportedRobot, spec: mujoco.MjSpec, name: str) -> tuple[str, dict]:
    """Full-precision MJCF with mesh files moved to ``assets/``, and those files (their
    name in ``assets/`` -> the source mesh)."""
    try:
        root = ET.fromstring(to_xml(spec))
    except ValueError as error:
        raise ModelError(
            f"{robot.source}: MuJoCo refuses the model built from it: {str(error).splitlines()[0]}"
        ) from None
    meshes = root.findall("./asset/mesh")
    if meshes:
        root.find("compiler").set("meshdir", "assets")
    copies = {}
    for mesh in meshes:
        source = Path(mesh.get("file"))
        target = f"{mesh.get('name')}{source.suffix}"
        copies[target] = source
        mesh.set("file", target)
    ET.indent(root, space="  ")
    header = (
        f"<!-- {name}: generated from {robot.source.name} by formation-ctrl "
        f"{__version__} import-urdf; provenance and derivation: README.md. -->\n"
    )
    return header + ET.tostring(root, encoding="unicode") + "\n", copies


def _source(wheel: WheelImport, field: str) -> str:
    return getattr(wheel, f"{field}_source")


def _readme(robot: ImportedRobot, name: str, command: str, notes: str) -> str:
    p = robot.params
    right, left = robot.right, robot.left
    speed = robot.wheel_speed_limit
    effort = robot.effort
    rows = [
        ("r", p.r, "m", "wheel collision cylinder/sphere radius (step 4)"),
        ("b", p.b, "m", f"half the lateral distance of `{right.joint}` and `{left.joint}`"),
        ("a", p.a, "m", "forward offset of the chassis centre of mass from P0 (step 6)"),
        ("m_c", p.m_c, "kg", "sum of the chassis links' masses (step 6)"),
        ("m_w", p.m_w, "kg", "mass of the links below one wheel joint (step 5)"),
        ("I_c", p.I_c, "kg m^2", "chassis zz moment about the vertical through P_c (step 6)"),
        (
            "I_w",
            p.I_w,
            "kg m^2",
            "wheel moment about the axle line (step 5)"
            + (f" + rotor {robot.rotor_inertia!r}" if robot.rotor_inertia else ""),
        ),
        ("I_m", p.I_m, "kg m^2", "wheel moment about its vertical diameter (step 5)"),
        ("d11", p.d11, "N m s/rad", f"right wheel damping: {_source(right, 'damping')}"),
        ("d22", p.d22, "N m s/rad", f"left wheel damping: {_source(left, 'damping')}"),
        ("effort", effort, "N m", f"motor torque limit: {_source(right, 'effort')}"),
        ("wheel speed", speed, "rad/s", f"wheel speed limit: {_source(right, 'speed_limit')}"),
    ]
    table = "\n".join(
        f"| {s} | {'none' if v is None else repr(float(v))} | {u} | {w} |" for s, v, u, w in rows
    )
    derived = (
        f"| m (eq. 3) | {p.m!r} | kg |\n| I (eq. 3) | {p.I!r} | kg m^2 |\n"
        f"| c (eq. 3) | {p.c!r} | |\n| m11 | {p.m11!r} | |\n| m12 | {p.m12!r} | |\n"
        f"| Theta | {[float(t) for t in p.Theta]} | |"
    )
    steps = (urdf_import.__doc__ or "").split("\n\n", 2)[2].split("\n\n")[0]
    steps = re.sub(r":\w+:`([^`]+)`", r"`\1`", steps).replace("``", "`")
    steps = steps.replace("`AXLE_TOLERANCE_RAD`", f"{np.rad2deg(AXLE_TOLERANCE_RAD):g} degrees")
    warnings = "\n".join(f"- {w}" for w in robot.warnings) or "- none"
    supports = "\n".join(
        f"  - `{s.link}` {s.kind}: lowest point {s.lowest:.6g} m above the ground, replaced by "
        f"a frictionless sphere of radius {min(s.pos[2] + p.r - s.lowest, p.r):.6g} m "
        f"touching the floor under its centre ({s.pos[0]:.6g}, {s.pos[1]:.6g})"
        for s in robot.supports
    )
    hull = (
        "\n".join(
            f"  - `{s.link}` {s.kind} {tuple(round(x, 6) for x in s.size)}" for s in robot.hull
        )
        or "  - none"
    )
    speed_note = (
        ""
        if speed is None or effort is None
        else f" With d = {p.d11:.6g} and |tau| <= {effort:.6g} N m the steady wheel "
        f"speed is at most effort/d = {effort / p.d11:.6g} rad/s."
        if p.d11 > 0
        else ""
    )
    return f"""# {name}

Generated from `{robot.source.name}` (robot `{robot.name}`) by
`formation-ctrl import-urdf` (formation_ctrl {__version__}); regenerate with

```
{command}
```

Minimum MuJoCo version: {MIN_MUJOCO}. Files: `{name}.xml` (the robot), `scene.xml`
(robot, floor, light), `{robot.source.name}` (the unmodified source).

## Parameters of [Do2008] (eq. 3) derived from the URDF

| symbol | value | unit | from |
|---|---|---|---|
{table}

| implied | value | unit |
|---|---|---|
{derived}

## Steps

{steps}

## Modelling choices (the same as models/diffdrive, see its README)

- Chassis body frame at P0 projected on the floor; wheels at (0, -/+b, r); hinges about
  +y, so positive torque drives forward whatever the URDF's axis sign; free joint
  `root_joint`; motors with gear 1 (ctrl = wheel torque [N m]).{speed_note}
- Wheel contact: spheres of radius r (cylinders scrub when turning), condim 3,
  friction {CONTACT["wheel"]["friction"]}, solref {CONTACT["wheel"]["solref"]};
  `integrator="discrete"`, timestep {TIMESTEP} s, elliptic cones.
- Supports (the lowest chassis collision shapes):
{supports}
- Hull geoms (contype 2, conaffinity 2: they touch only other hulls):
{hull}
- The URDF's collision primitives are drawn (class `visual`); visual meshes not found
  were skipped (listed below). The chassis keeps its full 3-D inertia tensor; the
  wheels get (I_x, I_w, I_m) about their centre of mass on the chassis axes.

## Warnings of the import (departures from the paper's assumptions)

{warnings}
{notes}"""


def model_name(name: str) -> str:
    """``name`` if it can name a model (a file name: no folder, no control character);
    ConfigError otherwise."""
    if (
        not name
        or name in (".", "..")
        or "/" in name
        or "\\" in name
        or not name.isprintable()
        or len(name.encode()) > 200
    ):
        raise ConfigError(
            f"import-urdf: --name {name!r}: a file name (no '/', no control "
            "characters, at most 200 bytes)"
        )
    return name


def write_model_folder(
    robot: ImportedRobot,
    out_dir: str | Path,
    *,
    name: str | None = None,
    command: str = "",
    notes: str = "",
    force: bool = False,
) -> Path:
    """Write the model folder of ``robot`` into ``out_dir``; returns the robot XML path.

    ``command``: the command line that regenerates it; ``notes``: Markdown appended to the
    README (what the URDF does not say: datasheets, known weak points). Every file is
    built and MuJoCo compiles the robot before anything is written; a file that exists
    is refused unless ``force`` (then replaced, the CHANGELOG extended); each is written
    by :mod:`formation_ctrl.safe_write`.
    """
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise ConfigError(f"{out}: -o: exists and is not a folder")
    name = model_name(name or out.resolve().name)
    spec = build_mjcf(robot, model_name=name)
    compile_robot(spec, f"the model built from {robot.source}")
    xml, copies = _robot_xml(robot, spec, name)
    p = robot.params
    section = f"\n## Notes\n\n{notes.strip()}\n" if notes.strip() else ""
    files: dict[Path, bytes | Path] = {
        out / f"{name}.xml": xml.encode(),
        out / "scene.xml": _SCENE.format(
            name=name, cx=round(p.a, 6), cz=round(2 * p.r, 6), extent=round(8 * p.b, 6)
        ).encode(),
        out / "README.md": _readme(robot, name, command, section).encode(),
    }
    changelog = out / "CHANGELOG.md"
    old = changelog.read_text(encoding="utf-8") if force and changelog.is_file() else ""
    stamp = datetime.now(UTC).strftime("%Y-%m-%d")
    entry = (
        f"- {stamp}: generated from `{robot.source.name}` by formation_ctrl "
        f"{__version__} import-urdf.\n"
    )
    text = old or f"# Changelog of {name}\n\n"
    files[changelog] = (text if entry in text else text + entry).encode()
    if robot.source.resolve() != (out / robot.source.name).resolve():
        files[out / robot.source.name] = robot.source
    files.update({out / "assets" / target: source for target, source in copies.items()})
    folders = [out, out / "assets"] if copies else [out]
    created = [folder for folder in folders if not folder.exists()]
    for folder in folders:
        folder.mkdir(parents=True, exist_ok=True)
    try:
        for path in files:
            check_output(path, force=force)
    except ConfigError:
        for folder in reversed(created):  # nothing was written in them
            folder.rmdir()
        raise
    for path, content in files.items():
        data = content if isinstance(content, bytes) else content.read_bytes()
        write_bytes(path, data, force=force)
    return out / f"{name}.xml"
