"""The default Rerun layout of a run, after Fig. 4 of [Do2008] (docs/recording.md, "The
viewer's layout")."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from formation_ctrl.recording import layout


@dataclass(frozen=True)
class Contents:
    """What a recording holds that some views need: Θ̂ (an adaptive controller's
    estimates, with the truth beside them when known) and the Lyapunov function."""

    theta_hat: bool = True
    theta_true: bool = True
    lyapunov: bool = True


def _top_view(name: str, centre: np.ndarray, height: float, follow: bool) -> rrb.Spatial3DView:
    """A 3-D view of ``/world`` looking straight down from ``height`` [m] above ``centre``
    (z up, y up the screen, as in the paper: Rerun's 2-D views put y downwards, which
    would mirror the formation); ``follow``: the eye follows the robots."""
    return rrb.Spatial3DView(
        name=name,
        origin=layout.WORLD,
        eye_controls=rrb.EyeControls3D(
            kind=rrb.Eye3DKind.Orbital,
            position=(float(centre[0]), float(centre[1]), float(height)),
            look_target=(float(centre[0]), float(centre[1]), 0.0),
            eye_up=(0.0, 1.0, 0.0),
            tracking_entity=layout.ROBOTS if follow else None,
        ),
    )


def _one_hot(k: int) -> list[bool]:
    return [j == k for j in range(layout.THETA_SIZE)]


def theta_views(focus_robot: int, with_truth: bool) -> list[rrb.TimeSeriesView]:
    """One view per entry k of Θ̂ of robot ``focus_robot`` (eq. 46 of [Do2008]), named
    ``Θk = symbol`` with the paper's symbol (the viewer's font draws no combining hat); the
    true value as a dotted line (Rerun 0.41 draws no dashed line: markers once per second)
    when ``with_truth``. Each view shows series k of the entities
    at ``layout.theta_hat_path`` and ``layout.theta_true_path`` (``visible_series``)."""
    hat, true = layout.theta_hat_path(focus_robot), layout.theta_true_path(focus_robot)
    views = []
    for k, symbol in enumerate(layout.THETA_SYMBOLS):
        overrides: dict = {hat: rr.SeriesLines.from_fields(visible_series=_one_hot(k))}
        contents = [hat]
        if with_truth:
            overrides[true] = rr.SeriesPoints.from_fields(visible_series=_one_hot(k))
            contents.append(true)
        views.append(
            rrb.TimeSeriesView(
                name=f"Θ{k + 1} = {symbol}",
                origin="/",
                contents=contents,
                overrides=overrides,
                plot_legend=rrb.PlotLegend(visible=False),
            )
        )
    return views


def fig4_blueprint(
    focus_robot: int,
    offsets: np.ndarray,
    sensing_radius: float,
    bounds: tuple[np.ndarray, np.ndarray] | None = None,
    contents: Contents = Contents(),
) -> rrb.Blueprint:
    """Fig. 4 of [Do2008] as a Rerun blueprint, for robot ``focus_robot`` in (b)-(d).

    Left: (a) the top view of ``/world`` following the team, and a tab with the whole world
    (``bounds``: its (min, max) corners [m], e.g. the reference's path and the formation),
    above the Θ̂ estimates (when ``contents.theta_hat``) and the scenario, events, about.
    Right: (b) the focus robot's wheel torques, with tabs for its saturation and wheel
    slip; (c) its tracking errors x - x_d, y - y_d, phi - phi_od, with a tab for the
    Lyapunov function phi_II of eq. (44) (when ``contents.lyapunov``); (d) its distances to
    the others (legend in the right top corner, one colour per robot, see ``style``); (e)
    log10 Gap_all. The eye of the team view starts above the formation (``offsets``, [m])
    high enough to see its sensing discs.
    """
    focus = layout.robot_metrics(focus_robot)
    name = layout.robot_name(focus_robot)
    centre = np.mean(offsets, axis=0)
    extent = float(np.max(np.ptp(offsets, axis=0))) + 2.0 * sensing_radius
    top_views = [_top_view("(a) top view", centre, 1.5 * extent, follow=True)]
    if bounds is not None:
        low, high = np.asarray(bounds[0], dtype=float), np.asarray(bounds[1], dtype=float)
        span = float(np.max(high - low)) + 2.0 * sensing_radius
        top_views.append(_top_view("(a) whole world", (low + high) / 2.0, 1.2 * span, follow=False))

    def series_view(title: str, path: str, *more: str, legend: bool = True) -> rrb.TimeSeriesView:
        """The series at ``path`` (its origin), and those at ``more`` beside them."""
        contents = [path, *more] if more else "$origin/**"
        return rrb.TimeSeriesView(
            name=title,
            origin=path if not more else "/",
            contents=contents,
            plot_legend=rrb.PlotLegend(corner=rrb.Corner2D.RightTop, visible=legend),
        )

    torques = rrb.Tabs(
        series_view(f"(b) torques of {name} [N m]", f"{focus}/{layout.TAU.name}"),
        series_view(
            f"saturation of {name} (1 = limited), team count",
            f"{focus}/{layout.SATURATED.name}",
            f"{layout.TEAM}/{layout.SATURATED_COUNT.name}",
        ),
        series_view(
            f"wheel slip of {name}, team max [m/s]",
            f"{focus}/{layout.SLIP.name}",
            f"{layout.TEAM}/{layout.MAX_SLIP.name}",
        ),
    )
    errors = [
        series_view(
            f"(c) tracking errors of {name} [m, rad]",
            f"{focus}/{layout.POSITION_ERROR.name}",
            f"{focus}/{layout.HEADING_ERROR.name}",
        )
    ]
    if contents.lyapunov:
        errors.append(
            series_view(
                "Lyapunov function phi_II, eq. (44)",
                f"{layout.TEAM}/{layout.LYAPUNOV.name}",
                legend=False,
            )
        )
    distances = series_view(
        f"(d) distances of {name} to the others [m]", f"{focus}/{layout.DISTANCE}"
    )
    gap_all = series_view(
        "(e) log10 Gap_all", f"{layout.TEAM}/{layout.LOG10_GAP_ALL.name}", legend=False
    )
    documents = [
        rrb.TextDocumentView(name="scenario", origin=layout.SCENARIO_DOC),
        rrb.TextLogView(name="events", origin=layout.EVENTS),
        rrb.TextDocumentView(name="about", origin=layout.META_DOC, contents="$origin"),
    ]
    if contents.theta_hat:
        truth = ", true Θ (dots)" if contents.theta_true else ""
        theta = rrb.Grid(
            *theta_views(focus_robot, contents.theta_true),
            grid_columns=4,
            name=f"(f) estimates of Θ, {name} (lines){truth}",
        )
        documents.insert(0, theta)
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(rrb.Tabs(*top_views), rrb.Tabs(*documents), row_shares=[3, 2]),
            rrb.Vertical(
                torques, rrb.Tabs(*errors), distances, gap_all, row_shares=[1, 1, 1.9, 0.8]
            ),  # (d): a legend line per robot
            column_shares=[1, 1],
        ),
        collapse_panels=True,
    )
