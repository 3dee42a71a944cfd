"""Fixed series colours of a recording, so that two series of one view never share one
(Rerun would otherwise pick colours from the entity path: τ1 and τ2 came out in the same
green, and so did robot_03 and robot_04 among the distances)."""

from __future__ import annotations

import numpy as np
import rerun as rr

from formation_ctrl.recording import layout

PALETTE = np.array([
    [31, 119, 180], [255, 127, 14], [44, 160, 44], [214, 39, 40], [148, 103, 189],
    [140, 86, 75], [227, 119, 194], [127, 127, 127], [188, 189, 34], [23, 190, 207],
    [174, 199, 232], [255, 187, 120], [152, 223, 138], [255, 152, 150], [197, 176, 213],
    [196, 156, 148], [247, 182, 210], [199, 199, 199], [219, 219, 141], [158, 218, 229],
], dtype=np.uint8)  # fmt: skip
"""Matplotlib's tab10 then the light halves of tab20: 20 distinct colours (RGB)."""


def series_colors(width: int, first: int = 0) -> np.ndarray:
    """(width, 3) colours for the series ``first``, ``first + 1``, … of one entity; they
    repeat only past 20 series."""
    return PALETTE[(first + np.arange(width)) % len(PALETTE)]


def distance_colors(i: int, n: int) -> np.ndarray:
    """Colours of robot ``i``'s distances to the others: robot j always in colour j, so a
    robot keeps its colour whichever robot's distances are shown."""
    return PALETTE[np.array([j for j in range(n) if j != i]) % len(PALETTE)]


_FIRST_COLOR = {layout.HEADING_ERROR.name: 2}
"""phi - phi_od shares view (c) with x - x_d, y - y_d: it takes the third colour."""


def display_names(series: layout.Series) -> list[str]:
    """The legend names of ``series``: its column names, Θ̂'s with the paper's symbols."""
    if series.name in (layout.THETA_HAT.name, layout.THETA_TRUE.name):
        mark = "Θ̂" if series.name == layout.THETA_HAT.name else "Θ"
        return [f"{mark}{k + 1} = {symbol}" for k, symbol in enumerate(layout.THETA_SYMBOLS)]
    return list(series.columns)


def series_lines(series: layout.Series) -> rr.SeriesLines:
    """The static style of ``series``: names and fixed, distinct colours."""
    first = _FIRST_COLOR.get(series.name, 0)
    return rr.SeriesLines(names=display_names(series), colors=series_colors(series.width, first))
