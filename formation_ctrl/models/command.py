"""``formation-ctrl import-urdf ROBOT.urdf -o models/NAME/``: write a model folder."""

from __future__ import annotations

import argparse
import math
import shlex
import sys
import warnings
from pathlib import Path

from formation_ctrl.errors import ConfigError

RPM = 2.0 * math.pi / 60.0
"""rad/s per rev/min."""


def add_import_urdf_command(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Register ``import-urdf`` on the CLI's subparsers."""
    parser = subparsers.add_parser(
        "import-urdf",
        help="import a differential-drive URDF as an MJCF model folder",
        description="Derive the parameters of [Do2008] from a differential-drive URDF and "
        "write a model folder (robot XML, scene.xml, README.md, CHANGELOG.md).",
    )
    parser.add_argument("urdf", help="the robot's URDF file")
    parser.add_argument("-o", "--output", required=True, help="model folder to write")
    parser.add_argument("--name", help="model name (default: the folder's name)")
    parser.add_argument("--left-wheel", help="name of the left wheel joint")
    parser.add_argument("--right-wheel", help="name of the right wheel joint")
    parser.add_argument("--wheel-radius", type=float, help="[m] if no wheel collision shape")
    parser.add_argument("--damping", type=float, help="wheel damping [N m s/rad] if not in URDF")
    parser.add_argument("--effort", type=float, help="wheel torque limit [N m] if not in URDF")
    parser.add_argument("--wheel-speed-limit", type=float, help="[rad/s] if not in the URDF")
    parser.add_argument("--stall-torque", type=float,
                        help="motor stall torque at the wheel [N m] (with --no-load-rpm)")
    parser.add_argument("--no-load-rpm", type=float, help="motor no-load wheel speed [rev/min]")
    parser.add_argument("--motor-source", default="datasheet", help="where the motor data is from")
    parser.add_argument("--rotor-inertia", type=float, default=0.0,
                        help="rotor inertia reflected to the wheel [kg m^2], default 0")
    parser.add_argument("--notes", help="a Markdown file appended to the README as 'Notes'")
    parser.set_defaults(handler=run_import_urdf)
    return parser


_OPTIONS = ("name", "left_wheel", "right_wheel", "wheel_radius", "damping", "effort",
            "wheel_speed_limit", "stall_torque", "no_load_rpm", "motor_source", "rotor_inertia",
            "notes")


def _command_line(args: argparse.Namespace) -> str:
    """The command that reproduces this import."""
    words = ["formation-ctrl", "import-urdf", args.urdf, "-o", args.output]
    for option in _OPTIONS:
        value = getattr(args, option)
        if value is not None and not (option == "rotor_inertia" and value == 0.0) and not (
            option == "motor_source" and args.stall_torque is None
        ):
            words += [f"--{option.replace('_', '-')}", str(value)]
    return shlex.join(words)


def run_import_urdf(args: argparse.Namespace) -> int:
    """Import ``args.urdf``, write ``args.output``, print the derived parameters."""
    # here, not at the top: argument parsing must not import yourdfpy/trimesh (start-up)
    from formation_ctrl.models.folder_writer import write_model_folder
    from formation_ctrl.models.urdf_import import DcMotor, UrdfImportWarning, import_diffdrive_urdf

    motor = None
    if (args.stall_torque is None) != (args.no_load_rpm is None):
        raise ConfigError("import-urdf: --stall-torque and --no-load-rpm go together")
    if args.stall_torque is not None:
        motor = DcMotor(args.stall_torque, args.no_load_rpm * RPM, args.motor_source)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UrdfImportWarning)
        robot = import_diffdrive_urdf(
            args.urdf, left_wheel=args.left_wheel, right_wheel=args.right_wheel,
            damping=args.damping, effort=args.effort, wheel_speed_limit=args.wheel_speed_limit,
            motor=motor, wheel_radius=args.wheel_radius, rotor_inertia=args.rotor_inertia,
        )
    for note in robot.warnings:
        print(f"warning: {note}", file=sys.stderr)
    notes = ""
    if args.notes is not None:
        try:
            notes = Path(args.notes).read_text()
        except OSError as error:
            raise ConfigError(f"{args.notes}: cannot read the notes: {error.strerror}") from None
    path = write_model_folder(robot, args.output, name=args.name, command=_command_line(args),
                              notes=notes)
    p = robot.params
    print(f"wrote {path}: r={p.r:.6g} b={p.b:.6g} a={p.a:.6g} m_c={p.m_c:.6g} m_w={p.m_w:.6g} "
          f"I_c={p.I_c:.6g} I_w={p.I_w:.6g} I_m={p.I_m:.6g} d11={p.d11:.6g} d22={p.d22:.6g}")
    return 0
