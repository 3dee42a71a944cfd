"""Fig. 4 (a)-(e) of [Do2008] drawn with matplotlib from a recording (``pip install .[plot]``)."""

from __future__ import annotations

import argparse
import io
import math
from pathlib import Path

import numpy as np

from formation_ctrl.errors import ConfigError
from formation_ctrl.recording import layout
from formation_ctrl.recording.reader import RecordingData, read_recording
from formation_ctrl.safe_write import check_output, write_bytes

DEFAULT_T_MAX_S = 20.0


def _pyplot():
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError as error:
        raise ConfigError(
            "plotting needs matplotlib: pip install 'formation-ctrl[plot]'"
        ) from error
    return plt


def plot_fig4(
    data: RecordingData,
    out_png: str | Path,
    robot: int | None = None,
    t_max: float | None = DEFAULT_T_MAX_S,
    force: bool = False,
) -> Path:
    """Draw Fig. 4 of [Do2008] for ``robot`` (default: the recording's focus robot).

    (a) top view of every trajectory (the robot drawn thick) with the reference q_od;
    (b) its wheel torques tau_1, tau_2 [N m]; (c) x - x_d, y - y_d [m] and phi - phi_od
    [rad, wrapped to [-pi, pi) for display]; (d) its distances to the others with the
    line R_lo_i + R_lo_j; (e) log10 Gap_all, shaded where safety discs overlap (Gap_all
    undefined). (b)-(e) show t <= ``t_max`` (None: all; else a finite number > 0). Names
    from the recording are drawn as text, never as mathtext. The PNG is written by
    :mod:`formation_ctrl.safe_write` (an existing file is replaced only with ``force``).
    """
    if t_max is not None and not (math.isfinite(t_max) and t_max > 0.0):
        raise ConfigError(f"plot: --t-max {t_max!r}: a finite number of seconds > 0")
    out = check_output(out_png, force=force, suffix=".png")
    plt = _pyplot()
    focus = data.focus_robot if robot is None else int(robot)
    if not 0 <= focus < data.n:
        raise ConfigError(f"plot: robot {focus} is not in 0..{data.n - 1}")
    t = data.time
    window = t <= t_max if t_max is not None else np.ones(t.size, dtype=bool)
    tw = t[window]
    name = _text(data.names[focus])

    fig = plt.figure(figsize=(12, 13), layout="constrained")
    grid = fig.add_gridspec(3, 2, height_ratios=[1.6, 1, 1])
    ax_a = fig.add_subplot(grid[0, :])
    for i in range(data.n):
        width = 2.6 if i == focus else 0.9
        ax_a.plot(data.pose[:, i, 0], data.pose[:, i, 1], lw=width,
                  label=name if i == focus else None)
        ax_a.plot(*data.pose[0, i, :2], "o", ms=3, color="grey")
    ax_a.plot(data.q_od[:, 0], data.q_od[:, 1], "k--", lw=1.0, label="reference $q_{od}$")
    ax_a.set(title="(a) trajectories", xlabel="x [m]", ylabel="y [m]")
    ax_a.set_aspect("equal", adjustable="datalim")
    ax_a.legend(loc="best")

    ax_b = fig.add_subplot(grid[1, 0])
    ax_b.plot(tw, data.tau[window, focus, 0], label=r"$\tau_1$")
    ax_b.plot(tw, data.tau[window, focus, 1], label=r"$\tau_2$")
    ax_b.set(title=f"(b) torques of {name}", xlabel="t [s]", ylabel="N m")
    ax_b.legend()

    ax_c = fig.add_subplot(grid[1, 1])
    err = data.position_error[window, focus]
    heading = np.mod(data.heading_error[window, focus] + np.pi, 2.0 * np.pi) - np.pi
    ax_c.plot(tw, err[:, 0], label=r"$x - x_d$ [m]")
    ax_c.plot(tw, err[:, 1], label=r"$y - y_d$ [m]")
    ax_c.plot(tw, heading, label=r"$\phi - \phi_{od}$ [rad]")
    ax_c.set(title=f"(c) tracking errors of {name}", xlabel="t [s]")
    ax_c.legend()

    ax_d = fig.add_subplot(grid[2, 0])
    others = [j for j in range(data.n) if j != focus]
    for j in others:
        ax_d.plot(tw, data.distances[window, focus, j], lw=0.9, label=_text(data.names[j]))
    for limit in sorted({float(data.R_lo[focus] + data.R_lo[j]) for j in others}):
        ax_d.axhline(limit, color="r", ls="--", lw=1.0)
        ax_d.annotate(rf"$\underline{{R}}_i + \underline{{R}}_j$ = {limit:g} m",
                      (tw[0] if tw.size else 0.0, limit), color="r",
                      xytext=(2, 2), textcoords="offset points", fontsize=8)
    ax_d.set(title=f"(d) distances of {name} to the others", xlabel="t [s]", ylabel="m")
    if len(others) <= 12:
        ax_d.legend(fontsize=7, ncol=2)

    ax_e = fig.add_subplot(grid[2, 1])
    ax_e.plot(tw, data.team[layout.LOG10_GAP_ALL.name][window, 0])
    overlap = data.team[layout.NEGATIVE_GAPS.name][window, 0] > 0
    if np.any(overlap):
        ax_e.fill_between(tw, 0, 1, where=overlap, color="r", alpha=0.2, step="mid",
                          transform=ax_e.get_xaxis_transform(), label="safety discs overlap")
        ax_e.legend()
    ax_e.set(title=r"(e) $\log_{10}$ Gap$_{all}$ (pairs $i < j$)", xlabel="t [s]")

    fig.suptitle(_text(f"{data.scenario} — {data.plant} plant, {data.n} robots "
                       f"({data.status})"))  # fmt: skip
    image = io.BytesIO()
    fig.savefig(image, format="png", dpi=110)
    plt.close(fig)
    return write_bytes(out, image.getvalue(), force=force)


def _text(text: str) -> str:
    """A name from a recording as literal text for matplotlib (``$`` starts mathtext)."""
    return str(text).replace("$", r"\$")


def _plot(args: argparse.Namespace) -> int:
    t_max = None if args.all else args.t_max
    check_output(args.output, force=args.force, suffix=".png")  # before reading the recording
    out = plot_fig4(read_recording(args.recording), args.output, robot=args.robot, t_max=t_max,
                    force=args.force)  # fmt: skip
    print(out)
    return 0


def add_plot_command(subparsers: argparse._SubParsersAction) -> None:
    """``formation-ctrl plot OUT.rrd -o FIG.png [--robot I] [--t-max S | --all]``."""
    parser = subparsers.add_parser("plot", help="draw Fig. 4 (a)-(e) of a recorded run")
    parser.add_argument("recording", help="a .rrd file written by `formation-ctrl run`")
    parser.add_argument("-o", "--output", required=True, help="the PNG to write")
    parser.add_argument("--force", action="store_true", help="overwrite an existing PNG")
    parser.add_argument("--robot", type=int, default=None,
                        help="robot index for (b)-(d) (default: the recording's focus robot)")
    span = parser.add_mutually_exclusive_group()
    span.add_argument("--t-max", type=float, default=DEFAULT_T_MAX_S,
                      help="end of the time axis of (b)-(e) [s] (default: 20, as in the paper)")
    span.add_argument("--all", action="store_true", help="show the whole run in (b)-(e)")
    parser.set_defaults(handler=_plot)
