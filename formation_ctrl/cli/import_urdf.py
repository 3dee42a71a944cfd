"""``formation-ctrl import-urdf ROBOT.urdf -o models/NAME/``: write a model folder."""

from __future__ import annotations

import argparse
import math
import os
import shlex
import stat
import sys
import warnings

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
    parser.add_argument(
        "--stall-torque",
        type=float,
        help="motor stall torque at the wheel [N m] (with --no-load-rpm)",
    )
    parser.add_argument("--no-load-rpm", type=float, help="motor no-load wheel speed [rev/min]")
    parser.add_argument("--motor-source", default="datasheet", help="where the motor data is from")
    parser.add_argument(
        "--rotor-inertia",
        type=float,
        default=0.0,
        help="rotor inertia reflected to the wheel [kg m^2], default 0",
    )
    parser.add_argument("--notes", help="a Markdown file appended to the README as 'Notes'")
    parser.add_argument(
        "--force", action="store_true", help="replace the files of an existing model folder"
    )
    parser.set_defaults(handler=run_import_urdf)
    return parser


_OPTIONS = (
    "name",
    "left_wheel",
    "right_wheel",
    "wheel_radius",
    "damping",
    "effort",
    "wheel_speed_limit",
    "stall_torque",
    "no_load_rpm",
    "motor_source",
    "rotor_inertia",
    "notes",
)


def _command_line(args: argparse.Namespace) -> str:
    """The command that reproduces this import."""
    words = ["formation-ctrl", "import-urdf", args.urdf, "-o", args.output]
    for option in _OPTIONS:
        value = getattr(args, option)
        if (
            value is not None
            and not (option == "rotor_inertia" and value == 0.0)
            and not (option == "motor_source" and args.stall_torque is None)
        ):
            words += [f"--{option.replace('_', '-')}", str(value)]
    return shlex.join(words)


_POSITIVE = ("wheel_radius", "effort", "wheel_speed_limit", "stall_torque", "no_load_rpm")
_NON_NEGATIVE = ("damping", "rotor_inertia")
MAX_NOTES_BYTES = 1_000_000


def check_options(args: argparse.Namespace) -> None:
    """The numeric options are finite, lengths, limits and motor data positive, damping and
    rotor inertia >= 0; ConfigError naming the first that is not."""
    for option in (*_POSITIVE, *_NON_NEGATIVE):
        value = getattr(args, option)
        if value is None:
            continue
        low = 0.0 if option in _NON_NEGATIVE else math.nextafter(0.0, 1.0)
        if not (math.isfinite(value) and value >= low):
            allowed = ">= 0" if option in _NON_NEGATIVE else "> 0"
            raise ConfigError(
                f"import-urdf: --{option.replace('_', '-')}: found {value!r}; "
                f"a finite number {allowed}"
            )


def read_notes(path: str) -> str:
    """The ``--notes`` file: a regular UTF-8 text file of at most MAX_NOTES_BYTES."""
    try:
        with open(path, "rb", opener=lambda p, flags: os.open(p, flags | os.O_NONBLOCK)) as f:
            if not stat.S_ISREG(os.fstat(f.fileno()).st_mode):
                raise ConfigError(f"{path}: --notes: not a regular file")
            data = f.read(MAX_NOTES_BYTES + 1)
    except OSError as error:
        raise ConfigError(f"{path}: --notes: cannot read it ({error.strerror})") from None
    if len(data) > MAX_NOTES_BYTES:
        raise ConfigError(f"{path}: --notes: over {MAX_NOTES_BYTES} bytes; a short Markdown file")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError:
        raise ConfigError(f"{path}: --notes: not UTF-8 text; a Markdown file") from None
    if any(not (ch.isprintable() or ch in "\n\t") for ch in text):
        raise ConfigError(f"{path}: --notes: holds control characters; Markdown text")
    return text


def run_import_urdf(args: argparse.Namespace) -> int:
    """Import ``args.urdf``, write ``args.output``, print the derived parameters."""
    # here, not at the top: argument parsing must not import yourdfpy/trimesh (start-up)
    from formation_ctrl.models.folder_writer import model_name, write_model_folder
    from formation_ctrl.models.urdf_import import DcMotor, UrdfImportWarning, import_diffdrive_urdf

    check_options(args)
    if args.name is not None:
        model_name(args.name)
    motor = None
    if (args.stall_torque is None) != (args.no_load_rpm is None):
        raise ConfigError("import-urdf: --stall-torque and --no-load-rpm go together")
    if args.stall_torque is not None:
        motor = DcMotor(args.stall_torque, args.no_load_rpm * RPM, args.motor_source)
    notes = "" if args.notes is None else read_notes(args.notes)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UrdfImportWarning)
        robot = import_diffdrive_urdf(
            args.urdf,
            left_wheel=args.left_wheel,
            right_wheel=args.right_wheel,
            damping=args.damping,
            effort=args.effort,
            wheel_speed_limit=args.wheel_speed_limit,
            motor=motor,
            wheel_radius=args.wheel_radius,
            rotor_inertia=args.rotor_inertia,
        )
    for note in robot.warnings:
        print(f"warning: {note}", file=sys.stderr)
    path = write_model_folder(
        robot,
        args.output,
        name=args.name,
        command=_command_line(args),
        notes=notes,
        force=args.force,
    )
    p = robot.params
    print(
        f"wrote {path}: r={p.r:.6g} b={p.b:.6g} a={p.a:.6g} m_c={p.m_c:.6g} m_w={p.m_w:.6g} "
        f"I_c={p.I_c:.6g} I_w={p.I_w:.6g} I_m={p.I_m:.6g} d11={p.d11:.6g} d22={p.d22:.6g}"
    )
    return 0
