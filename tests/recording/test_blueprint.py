"""The viewer's default layout (formation_ctrl.recording.blueprint): the Θ̂ views (one per
entry, the paper's symbols, the estimate at ``layout.theta_hat_path`` beside the truth) and
the Lyapunov view appear only when the recording has those series; the whole-world top
view when the run's extent is known; a written recording holds the layout."""

from __future__ import annotations

import numpy as np
import rerun.blueprint as rrb
from rerun.chunk import RrdReader

from formation_ctrl.recording import layout
from formation_ctrl.recording.blueprint import Contents, fig4_blueprint
from formation_ctrl.recording.style import distance_colors, series_colors

OFFSETS = np.array([[0.0, 0.0], [10.0, 0.0], [0.0, 10.0], [10.0, 10.0], [5.0, 5.0]])
WORLD = (np.array([-20.0, -5.0]), np.array([80.0, 30.0]))


def _views(item) -> list[rrb.View]:
    """Every view below a blueprint, container or view, in order."""
    if isinstance(item, rrb.Blueprint):
        return _views(item.root_container)
    if isinstance(item, rrb.View):
        return [item]
    return [view for child in item.contents for view in _views(child)]


def _names(blueprint: rrb.Blueprint) -> list[str]:
    return [str(view.name) for view in _views(blueprint)]


def test_theta_views_name_the_paper_symbols_and_show_estimate_and_truth() -> None:
    views = {str(v.name): v for v in _views(fig4_blueprint(3, OFFSETS, 5.0, bounds=WORLD))}
    theta = [views[f"Θ{k + 1} = {s}"] for k, s in enumerate(layout.THETA_SYMBOLS)]
    assert [str(v.name) for v in theta][:5] == [
        "Θ1 = b c",
        "Θ2 = d̄11",
        "Θ3 = d̄12",
        "Θ4 = m̄11",
        "Θ5 = c/b",
    ]
    for view in theta:
        assert list(view.contents) == [layout.theta_hat_path(3), layout.theta_true_path(3)]
    assert {"(a) top view", "(a) whole world", "Lyapunov function phi_II, eq. (44)"} <= set(views)


def test_views_only_for_what_the_recording_has() -> None:
    names = _names(fig4_blueprint(3, OFFSETS, 5.0, contents=Contents(False, False, False)))
    assert not [name for name in names if name.startswith("Θ") or "Lyapunov" in name]
    assert "(a) whole world" not in names  # no extent given
    assert {"(a) top view", "(b) torques of robot_03 [N m]", "(e) log10 Gap_all"} <= set(names)
    no_truth = _views(fig4_blueprint(3, OFFSETS, 5.0, contents=Contents(theta_true=False)))
    theta = [v for v in no_truth if str(v.name).startswith("Θ")]
    assert len(theta) == 8 and all(list(v.contents) == [layout.theta_hat_path(3)] for v in theta)


def test_series_colours_are_distinct() -> None:
    assert len({tuple(c) for c in series_colors(8)}) == 8
    colors = distance_colors(2, 12)  # robot j keeps colour j whoever's distances these are
    assert len({tuple(c) for c in colors}) == 11
    np.testing.assert_array_equal(colors[2], distance_colors(0, 12)[2])  # robot_03 both times


def test_the_written_recording_holds_the_new_layout(smoke_recordings) -> None:
    reader = RrdReader(smoke_recordings[0])
    (blueprint,) = reader.blueprints()
    names = set()
    for chunk in reader.stream(store=blueprint):
        batch = chunk.to_record_batch()
        if "ViewBlueprint:display_name" in batch.schema.names:
            names.update(v[0] for v in batch.column("ViewBlueprint:display_name").to_pylist() if v)
    expected = {"Θ1 = b c", "Θ8 = m̄22", "(a) whole world", "Lyapunov function phi_II, eq. (44)"}
    assert expected <= names


def test_the_laws_estimates_are_named_and_coloured_like_their_truth(smoke_recordings) -> None:
    """The do2008 controller's Θ̂ series (``/metrics/robot_NN/controller/theta_hat``) carry
    the paper's symbols and the same fixed colours as the true Θ drawn beside them."""
    from formation_ctrl.recording import layout

    reader = RrdReader(smoke_recordings[0])
    (recording,) = reader.recordings()
    found: dict[str, dict[str, list]] = {}
    for chunk in reader.stream(store=recording).filter(content="/metrics/**"):
        if not chunk.is_static:
            continue
        batch = chunk.to_record_batch()
        style = {
            k: batch.column(k).to_pylist()[0]
            for k in batch.schema.names
            if k.startswith("SeriesLines:") or k.startswith("SeriesPoints:")
        }
        found[chunk.entity_path] = style
    focus = 2  # smoke.yaml: three robots, the last is the focus robot
    hat = found[layout.theta_hat_path(focus)]
    true = found[layout.theta_true_path(focus)]
    assert hat["SeriesLines:names"][0] == "Θ̂1 = b c"
    assert hat["SeriesLines:colors"] == true["SeriesPoints:colors"]
