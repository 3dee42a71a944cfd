"""``formation-ctrl plot RUN.rrd [MORE.rrd ...] -o FIG.png``: Fig. 4 of [Do2008] from
recorded runs (:mod:`formation_ctrl.recording.plot`)."""

from __future__ import annotations

import argparse

from formation_ctrl.recording.plot import DEFAULT_T_MAX_S


def _plot(args: argparse.Namespace) -> int:
    from formation_ctrl.recording.plot import plot_fig4
    from formation_ctrl.recording.reader import read_recording
    from formation_ctrl.safe_write import check_output

    t_max = None if args.all else args.t_max
    check_output(args.output, force=args.force, suffix=".png")  # before reading the recordings
    runs = [read_recording(path) for path in args.recordings]
    out = plot_fig4(runs, args.output, robot=args.robot, t_max=t_max, force=args.force)
    print(out)
    return 0


def add_plot_command(subparsers: argparse._SubParsersAction) -> None:
    """``formation-ctrl plot RUN.rrd [MORE.rrd ...] -o FIG.png [--robot I] [--t-max S | --all]``."""
    parser = subparsers.add_parser(
        "plot", help="draw Fig. 4 (a)-(e) and (f) Θ̂ of a recorded run, or overlay several"
    )
    parser.add_argument(
        "recordings",
        nargs="+",
        metavar="RUN.rrd",
        help="one or more .rrd files written by `formation-ctrl run` "
        "(several are overlaid, one colour per run)",
    )
    parser.add_argument("-o", "--output", required=True, help="the PNG to write")
    parser.add_argument("--force", action="store_true", help="overwrite an existing PNG")
    parser.add_argument(
        "--robot",
        type=int,
        default=None,
        help="robot index for (b)-(d), (f) (default: each recording's focus robot)",
    )
    span = parser.add_mutually_exclusive_group()
    span.add_argument(
        "--t-max",
        type=float,
        default=DEFAULT_T_MAX_S,
        help="end of the time axis of (b)-(f) [s] (default: 20, as in the paper)",
    )
    span.add_argument("--all", action="store_true", help="show the whole run in (b)-(f)")
    parser.set_defaults(handler=_plot)
