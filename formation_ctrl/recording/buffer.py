"""Preallocated numpy buffers holding the samples between two flushes of a recording."""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np

from formation_ctrl.recording import layout
from formation_ctrl.recording.series import TickSeries

# (min_gap, (i, j, t) of it, violations, contacts, peak |tau|, peak |tau_req|, max slip)
Window = tuple[float, tuple[float, float, float], int, int, float, float, float]


class SampleBuffer:
    """Up to ``capacity`` recorded samples of a team of ``n``; arrays have time on axis 0."""

    def __init__(self, n: int, capacity: int, *, with_alpha: bool) -> None:
        self.capacity = capacity
        self.rows = 0
        self.with_alpha = with_alpha
        c = capacity
        self.t = np.empty(c)
        self.xy = np.empty((c, n, 2))
        self.phi = np.empty((c, n))
        self.q_d = np.empty((c, n, 2))
        self.reference = np.empty((c, 3))
        self.robot = {
            layout.POSITION_ERROR.name: np.empty((c, n, 2)),
            layout.HEADING_ERROR.name: np.empty((c, n, 1)),
            layout.TAU.name: np.empty((c, n, 2)),
            layout.TAU_REQUESTED.name: np.empty((c, n, 2)),
            layout.VARPI.name: np.empty((c, n, 2)),
            layout.THETA_HAT.name: np.empty((c, n, layout.THETA_SIZE)),
            layout.SLIP.name: np.empty((c, n, 1)),
            layout.SATURATED.name: np.empty((c, n, 1)),
        }
        if with_alpha:
            self.robot[layout.ALPHA.name] = np.empty((c, n, 3))
        self.distances = np.empty((c, n, n))
        self.team = {series.name: np.empty((c, series.width)) for series in layout.TEAM_SERIES}

    @property
    def full(self) -> bool:
        return self.rows >= self.capacity

    def append(self, t: float, s: TickSeries, window: Window) -> None:
        """Copy one tick into row ``rows``."""
        k = self.rows
        self.t[k] = t
        self.xy[k] = s.pose[:, :2]
        self.phi[k] = s.pose[:, 2]
        self.q_d[k] = s.q_d
        self.reference[k, :2] = s.ref_q_od
        self.reference[k, 2] = s.ref_phi_od
        robot = self.robot
        robot[layout.POSITION_ERROR.name][k] = s.position_error
        robot[layout.HEADING_ERROR.name][k, :, 0] = s.heading_error
        robot[layout.TAU.name][k] = s.tau
        robot[layout.TAU_REQUESTED.name][k] = s.tau_requested
        robot[layout.VARPI.name][k] = s.vel
        robot[layout.THETA_HAT.name][k] = s.theta_hat
        robot[layout.SLIP.name][k, :, 0] = s.slip
        robot[layout.SATURATED.name][k, :, 0] = s.saturated
        if self.with_alpha:
            alpha = robot[layout.ALPHA.name]
            if s.has_alpha:
                alpha[k, :, 0] = s.alpha_phi
                alpha[k, :, 1] = s.alpha_v
                alpha[k, :, 2] = s.alpha_w
            else:
                alpha[k] = np.nan
        self.distances[k] = s.distances
        min_gap, argmin, violations, contacts, peak_tau, peak_req, max_slip = window
        team = self.team
        team[layout.MIN_GAP.name][k, 0] = min_gap
        team[layout.MIN_GAP_ARGMIN.name][k] = argmin
        team[layout.LOG10_GAP_ALL.name][k, 0] = s.log10_gap_all
        team[layout.NEGATIVE_GAPS.name][k, 0] = s.negative_gaps
        team[layout.LYAPUNOV.name][k, 0] = s.lyapunov
        team[layout.SATURATED_COUNT.name][k, 0] = np.count_nonzero(s.saturated)
        team[layout.CONTACTS.name][k, 0] = contacts
        team[layout.SAFETY_VIOLATIONS.name][k, 0] = violations
        team[layout.MAX_SLIP.name][k, 0] = max_slip
        team[layout.PEAK_TAU.name][k] = (peak_tau, peak_req)
        self.rows = k + 1

    def robot_columns(self, i: int, others: np.ndarray) -> Iterator[tuple[str, np.ndarray]]:
        """Robot ``i``'s series as (entity name, (rows, width) view of the buffer)."""
        k = self.rows
        for name, values in self.robot.items():
            yield name, values[:k, i]
        yield layout.DISTANCE, self.distances[:k, i][:, others]

    def team_columns(self) -> Iterator[tuple[str, np.ndarray]]:
        """The team series as (entity name, (rows, width) view of the buffer)."""
        k = self.rows
        for name, values in self.team.items():
            yield name, values[:k]

    def clear(self) -> None:
        self.rows = 0
