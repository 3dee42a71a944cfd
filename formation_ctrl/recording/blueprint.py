"""The default Rerun layout of a run, after Fig. 4 of [Do2008]."""

from __future__ import annotations

import numpy as np
import rerun.blueprint as rrb

from formation_ctrl.recording import layout


def fig4_blueprint(focus_robot: int, offsets: np.ndarray, sensing_radius: float) -> rrb.Blueprint:
    """Fig. 4 of [Do2008] as a Rerun blueprint, for robot ``focus_robot`` in (b)-(d).

    (a) top view of ``/world``; (b) the focus robot's wheel torques; (c) its tracking
    errors x - x_d, y - y_d, phi - phi_od; (d) its distances to the others; (e) log10 Gap_all.

    The top view is a 3-D view looking straight down (z up, y up the screen, as in the
    paper): Rerun's 2-D views put y downwards, which would mirror the formation. The eye
    starts above the formation (offsets, [m]) high enough to see its sensing discs and
    follows the robots.
    """
    focus = layout.robot_metrics(focus_robot)
    name = layout.robot_name(focus_robot)
    centre = np.mean(offsets, axis=0)
    extent = float(np.max(np.ptp(offsets, axis=0))) + 2.0 * sensing_radius
    top_view = rrb.Spatial3DView(
        name="(a) top view",
        origin=layout.WORLD,
        eye_controls=rrb.EyeControls3D(
            kind=rrb.Eye3DKind.Orbital,
            position=(float(centre[0]), float(centre[1]), 1.5 * extent),
            look_target=(float(centre[0]), float(centre[1]), 0.0),
            eye_up=(0.0, 1.0, 0.0),
            tracking_entity=layout.ROBOTS,
        ),
    )
    torques = rrb.TimeSeriesView(
        name=f"(b) torques of {name} [N m]",
        origin=f"{focus}/{layout.TAU.name}",
    )
    errors = rrb.TimeSeriesView(
        name=f"(c) tracking errors of {name} [m, rad]",
        origin=focus,
        contents=[
            f"$origin/{layout.POSITION_ERROR.name}",
            f"$origin/{layout.HEADING_ERROR.name}",
        ],
    )
    distances = rrb.TimeSeriesView(
        name=f"(d) distances of {name} to the others [m]",
        origin=f"{focus}/{layout.DISTANCE}",
    )
    gap_all = rrb.TimeSeriesView(
        name="(e) log10 Gap_all",
        origin=f"{layout.TEAM}/{layout.LOG10_GAP_ALL.name}",
    )
    side = rrb.Tabs(
        rrb.TextDocumentView(name="scenario", origin=layout.SCENARIO_DOC),
        rrb.TextLogView(name="events", origin=layout.EVENTS),
        rrb.TextDocumentView(name="about", origin=layout.META_DOC, contents="$origin"),
    )
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(top_view, side, row_shares=[3, 1]),
            rrb.Vertical(torques, errors, distances, gap_all),
            column_shares=[1, 1],
        ),
        collapse_panels=True,
    )
