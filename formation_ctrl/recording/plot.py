"""Fig. 4 (a)-(e) of [Do2008], and (f) the estimates Θ̂ against the truth, drawn with
matplotlib from one recording or overlaid from several (``pip install .[plot]``)."""

from __future__ import annotations

import io
import math
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from formation_ctrl.errors import ConfigError
from formation_ctrl.recording import layout
from formation_ctrl.recording.compare import run_labels
from formation_ctrl.safe_write import check_output, write_bytes

if TYPE_CHECKING:
    from formation_ctrl.recording.reader import RecordingData
    from formation_ctrl.world import StaticWorld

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


def _draw_world(ax, world: StaticWorld) -> None:
    """The obstacles of ``world`` in the top view: rectangles and discs, filled."""
    from matplotlib.patches import Circle, Polygon

    from formation_ctrl.world.geometry import box_corners  # not for argument parsing

    style = {"facecolor": "#8c735a", "edgecolor": "#5a4a3a", "alpha": 0.6, "lw": 0.8}
    b, d = world.boxes, world.discs
    if len(b):
        for corners in box_corners(b.center, b.half, b.yaw):
            ax.add_patch(Polygon(corners, closed=True, **style))
    for center, radius in zip(d.center, d.radius, strict=True):
        ax.add_patch(Circle(center, radius, **style))


def plot_fig4(
    data: RecordingData | list[RecordingData],
    out_png: str | Path,
    robot: int | None = None,
    t_max: float | None = DEFAULT_T_MAX_S,
    force: bool = False,
) -> Path:
    """Write ``fig4_figure(data, robot, t_max)`` to the PNG ``out_png`` through
    :mod:`formation_ctrl.safe_write` (an existing file is replaced only with ``force``).
    ``t_max``: None (all) or a finite number of seconds > 0."""
    if t_max is not None and not (math.isfinite(t_max) and t_max > 0.0):
        raise ConfigError(f"plot: --t-max {t_max!r}: a finite number of seconds > 0")
    out = check_output(out_png, force=force, suffix=".png")
    plt = _pyplot()
    fig = fig4_figure(data, robot, t_max)
    image = io.BytesIO()
    fig.savefig(image, format="png", dpi=110)
    plt.close(fig)
    return write_bytes(out, image.getvalue(), force=force)


def _text(text: str) -> str:
    """A name from a recording as literal text for matplotlib (``$`` starts mathtext)."""
    return str(text).replace("$", r"\$")


def fig4_figure(
    data: RecordingData | list[RecordingData],
    robot: int | None = None,
    t_max: float | None = DEFAULT_T_MAX_S,
):
    """Fig. 4 of [Do2008] for ``robot`` (default: each recording's focus robot), as a
    matplotlib figure.

    (a) top view of every trajectory (the robot drawn thick) with the reference q_od;
    (b) its wheel torques tau_1, tau_2 [N m]; (c) x - x_d, y - y_d [m] and phi - phi_od
    [rad, wrapped to [-pi, pi) for display]; (d) its distances to the others with the
    line R_lo_i + R_lo_j; (e) log10 Gap_all, shaded where safety discs overlap (Gap_all
    undefined); (f) one small panel per entry of its Θ̂ (eq. 46), the true value dashed,
    when the recording has estimates. (b)-(f) show t <= ``t_max`` (None: all).

    Several recordings are overlaid: one colour per run, labelled by scenario, controller
    and seed (``compare.run_labels``); within a run, line styles tell the series apart.
    Names from the recordings are drawn as text, never as mathtext.
    """
    runs = data if isinstance(data, list) else [data]
    plt = _pyplot()
    focus = []
    for run in runs:
        k = run.focus_robot if robot is None else int(robot)
        if not 0 <= k < run.n:
            raise ConfigError(f"plot: robot {k} is not in 0..{run.n - 1} ({run.path})")
        focus.append(k)
    labels = [_text(label) for label in run_labels(runs)] if len(runs) > 1 else [None]
    with_theta = any(run.theta_hat is not None for run in runs)

    fig = plt.figure(figsize=(12, 17 if with_theta else 13), layout="constrained")
    grid = fig.add_gridspec(
        4 if with_theta else 3, 2, height_ratios=[1.6, 1, 1, 1.1] if with_theta else [1.6, 1, 1]
    )
    ax_a = fig.add_subplot(grid[0, :])
    _draw_world(ax_a, runs[0].world)
    ax_b, ax_c = fig.add_subplot(grid[1, 0]), fig.add_subplot(grid[1, 1])
    ax_d, ax_e = fig.add_subplot(grid[2, 0]), fig.add_subplot(grid[2, 1])
    theta_axes = []
    if with_theta:
        sub = grid[3, :].subgridspec(2, 4)
        theta_axes = [fig.add_subplot(sub[k // 4, k % 4]) for k in range(layout.THETA_SIZE)]
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for r, (run, i, label) in enumerate(zip(runs, focus, labels, strict=True)):
        colour = None if len(runs) == 1 else colours[r % len(colours)]
        window = run.time <= t_max if t_max is not None else np.ones(run.time.size, dtype=bool)
        _draw_run(run, i, window, label, colour, (ax_a, ax_b, ax_c, ax_d, ax_e), theta_axes)

    names = sorted({_text(run.names[i]) for run, i in zip(runs, focus, strict=True)})
    who = names[0] if len(names) == 1 else "the focus robots"
    ax_a.set(title="(a) trajectories", xlabel="x [m]", ylabel="y [m]")
    ax_a.set_aspect("equal", adjustable="datalim")
    ax_a.legend(loc="best", fontsize=8)
    ax_b.set(title=f"(b) torques of {who}", xlabel="t [s]", ylabel="N m")
    ax_c.set(title=f"(c) tracking errors of {who}", xlabel="t [s]")
    ax_d.set(title=f"(d) distances of {who} to the others", xlabel="t [s]", ylabel="m")
    ax_e.set(title=r"(e) $\log_{10}$ Gap$_{all}$ (pairs $i < j$)", xlabel="t [s]")
    for ax in (ax_b, ax_c):
        ax.legend(fontsize=7)
    if len(runs) > 1 or runs[0].n <= 13:
        ax_d.legend(fontsize=7, ncol=2)
    for k, ax in enumerate(theta_axes):
        ax.set_title(rf"(f) $\hat\Theta_{k + 1}$ = {layout.THETA_SYMBOLS[k]}", fontsize=9)
        ax.tick_params(labelsize=7)
    if theta_axes:
        theta_axes[0].legend(fontsize=6)
    if len(runs) == 1:
        run = runs[0]
        fig.suptitle(_text(f"{run.scenario} — {run.plant} plant, {run.n} robots ({run.status})"))
    else:
        fig.suptitle(f"{len(runs)} runs overlaid")
    return fig


def _draw_run(
    run: RecordingData,
    i: int,
    window: np.ndarray,
    label: str | None,
    colour: str | None,
    axes: tuple,
    theta_axes: list,
) -> None:
    """One run's lines in every panel; ``colour`` None: one colour per series."""
    ax_a, ax_b, ax_c, ax_d, ax_e = axes
    tw = run.time[window]
    name = _text(run.names[i])
    tag = "" if label is None else f"{label}: "
    for j in range(run.n):
        ax_a.plot(
            run.pose[:, j, 0],
            run.pose[:, j, 1],
            lw=2.6 if j == i else 0.9,
            color=colour,
            label=f"{tag}{name}" if j == i else None,
        )
        ax_a.plot(*run.pose[0, j, :2], "o", ms=3, color="grey")
    ax_a.plot(
        run.q_od[:, 0],
        run.q_od[:, 1],
        "--",
        color=colour or "k",
        lw=1.0,
        label=f"{tag}reference $q_{{od}}$",
    )

    ax_b.plot(tw, run.tau[window, i, 0], color=colour, label=rf"{tag}$\tau_1$")
    ax_b.plot(
        tw, run.tau[window, i, 1], color=colour, ls="--" if colour else "-", label=rf"{tag}$\tau_2$"
    )

    err = run.position_error[window, i]
    heading = np.mod(run.heading_error[window, i] + np.pi, 2.0 * np.pi) - np.pi
    for values, text, style in (
        (err[:, 0], r"$x - x_d$ [m]", "-"),
        (err[:, 1], r"$y - y_d$ [m]", "--"),
        (heading, r"$\phi - \phi_{od}$ [rad]", ":"),
    ):
        ax_c.plot(tw, values, color=colour, ls=style if colour else "-", label=tag + text)

    others = [j for j in range(run.n) if j != i]
    for k, j in enumerate(others):
        ax_d.plot(
            tw,
            run.distances[window, i, j],
            lw=0.9,
            color=colour,
            label=(_text(run.names[j]) if colour is None else (label if k == 0 else None)),
        )
    for limit in sorted({float(run.R_lo[i] + run.R_lo[j]) for j in others}):
        ax_d.axhline(limit, color="r", ls="--", lw=1.0)
        ax_d.annotate(
            rf"$\underline{{R}}_i + \underline{{R}}_j$ = {limit:g} m",
            (tw[0] if tw.size else 0.0, limit),
            color="r",
            xytext=(2, 2),
            textcoords="offset points",
            fontsize=8,
        )

    ax_e.plot(tw, run.team[layout.LOG10_GAP_ALL.name][window, 0], color=colour, label=label)
    overlap = run.team[layout.NEGATIVE_GAPS.name][window, 0] > 0
    if np.any(overlap):
        ax_e.fill_between(
            tw,
            0,
            1,
            where=overlap,
            color=colour or "r",
            alpha=0.2,
            step="mid",
            transform=ax_e.get_xaxis_transform(),
            label=f"{tag}safety discs overlap",
        )
    if label is not None or np.any(overlap):
        ax_e.legend(fontsize=7)

    if run.theta_hat is None:
        return
    for k, ax in enumerate(theta_axes):
        ax.plot(tw, run.theta_hat[window, i, k], color=colour, lw=1.2, label=f"{tag}estimate")
        if run.theta_true is not None:
            ax.axhline(
                run.theta_true[i, k], color=colour or "k", ls="--", lw=1.0, label=f"{tag}true"
            )
