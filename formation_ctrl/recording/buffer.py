"""Preallocated numpy buffers holding the samples between two flushes of a recording.

A sample is packed into three blocks so that taking it costs a handful of numpy calls:
per robot (every per-robot series side by side), the distances of the robots that record
them (``layout.distance_robots``) to all robots, the world (pose and desired position per
robot) and the team (scalars and the reference).
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np

from formation_ctrl.recording import layout
from formation_ctrl.recording.gaps import ClosePairs, distance_matrix
from formation_ctrl.recording.series import TickSeries

# (min_gap, (i, j, t) of it, violations, contacts, peak |tau|, peak |tau_req|, max slip,
#  min obstacle clearance, obstacle contacts)
Window = tuple[float, tuple[float, float, float], int, int, float, float, float, float, int]

_TEAM_COLUMNS = tuple((s.name, s.width) for s in layout.TEAM_SERIES)


def _slices(widths: list[tuple[str, int]]) -> dict[str, slice]:
    slices, start = {}, 0
    for name, width in widths:
        slices[name] = slice(start, start + width)
        start += width
    return slices


class SampleBuffer:
    """Up to ``capacity`` recorded samples of a team of ``n`` whose focus robot is
    ``focus``; time on axis 0."""

    def __init__(
        self, n: int, capacity: int, *, controller: list[layout.Series], focus: int
    ) -> None:
        self.capacity = capacity
        self.rows = 0
        # (TickSeries field, name): controller/NAME and safety/NAME
        self._controller = [s.name.split("/", 1) for s in controller]
        series = [*layout.ROBOT_SERIES, *controller]
        self._robot = _slices([(s.name, s.width) for s in series])
        width = max(c.stop for c in self._robot.values())
        self._team = _slices([*_TEAM_COLUMNS, ("reference", 3)])
        robots = layout.distance_robots(n, focus)
        self._all_distances = len(robots) == n
        self._distance_rows = np.array(robots)
        self._distance_row = {i: k for k, i in enumerate(robots)}
        self.t = np.empty(capacity)
        self.robot = np.empty((capacity, n, width))
        self.distances = np.empty((capacity, len(robots), n))
        self.world = np.empty((capacity, n, 5))  # x, y, phi, x_d, y_d
        self.team = np.empty((capacity, self._team["reference"].stop))

    @property
    def full(self) -> bool:
        return self.rows >= self.capacity

    def append(self, t: float, s: TickSeries, window: Window) -> None:
        """Copy one tick into row ``rows``."""
        k = self.rows
        self.t[k] = t
        parts = [
            s.position_error,
            s.heading_error[:, None],
            s.tau,
            s.tau_requested,
            s.vel,
            s.slip[:, None],
            s.saturated[:, None],
        ]
        parts += [getattr(s, group)[name] for group, name in self._controller]
        np.concatenate(parts, axis=1, out=self.robot[k])
        if isinstance(s.distances, ClosePairs):
            rows = None if self._all_distances else self._distance_rows
            self.distances[k] = distance_matrix(s.pose[:, :2], rows)
        else:
            self.distances[k] = s.distances[self._distance_rows]
        np.concatenate((s.pose, s.q_d), axis=1, out=self.world[k])
        (
            min_gap,
            (i, j, t_min),
            violations,
            contacts,
            peak_tau,
            peak_req,
            max_slip,
            clearance,
            obstacle_contacts,
        ) = window
        q_od = s.ref_q_od
        self.team[k] = (
            min_gap,
            i,
            j,
            t_min,
            s.log10_gap_all,
            s.negative_gaps,
            s.lyapunov,
            np.count_nonzero(s.saturated),
            contacts,
            violations,
            max_slip,
            peak_tau,
            peak_req,
            clearance,
            obstacle_contacts,
            q_od[0],
            q_od[1],
            s.ref_phi_od,
        )
        self.rows = k + 1

    def robot_blocks(self) -> list[tuple[str, np.ndarray]]:
        """Every robot's series as (entity name, (n, rows, width) array): a fresh C-ordered
        copy per series, so that row i is robot i's contiguous block, handed to Rerun
        without another copy (it encodes after the buffer is reused)."""
        k = self.rows
        return [
            (name, np.array(self.robot[:k, :, columns].transpose(1, 0, 2), order="C"))
            for name, columns in self._robot.items()
        ]

    def distance_block(self, i: int, others: np.ndarray) -> np.ndarray | None:
        """Robot ``i``'s distances to the robots ``others``, (rows, len(others)), a fresh
        copy; None if it does not record them."""
        if i not in self._distance_row:
            return None
        return np.array(self.distances[: self.rows, self._distance_row[i], others], order="C")

    def team_columns(self) -> Iterator[tuple[str, np.ndarray]]:
        """The team series as (entity name, (rows, width) fresh copy)."""
        for name, _ in _TEAM_COLUMNS:
            yield name, np.array(self.team[: self.rows, self._team[name]], order="C")

    @property
    def reference(self) -> np.ndarray:
        """(rows, 3): x_od, y_od, phi_od."""
        return self.team[: self.rows, self._team["reference"]]

    @property
    def xy(self) -> np.ndarray:
        return self.world[: self.rows, :, 0:2]

    @property
    def phi(self) -> np.ndarray:
        return self.world[: self.rows, :, 2]

    @property
    def q_d(self) -> np.ndarray:
        return self.world[: self.rows, :, 3:5]

    def clear(self) -> None:
        self.rows = 0
