"""The numbers ``formation-ctrl inspect`` reports about a recorded run."""

from __future__ import annotations

import json
import math
from typing import TYPE_CHECKING

import numpy as np

from formation_ctrl.recording import layout
from formation_ctrl.recording.text import escaped

if TYPE_CHECKING:
    from formation_ctrl.recording.reader import RecordingData

SETTLE_RADIUS_M = 0.1

SUMMARY_KEYS = (
    "scenario",
    "robots",
    "plant",
    "status",
    "stop_reason",
    "duration_s",
    "min_gap_m",
    "min_gap_pair",
    "min_gap_time_s",
    "safety_violations",
    "contacts",
    "settle_time_s",
    "final_position_error_m",
    "final_heading_error_rad",
    "peak_torque_nm",
    "peak_requested_torque_nm",
    "saturated_fraction",
    "max_wheel_slip_mps",
    "lyapunov_max_increase",
    "obstacle_contacts",
    "min_obstacle_clearance_m",
    "safety_filter",
    "filter_infeasible",
)


def seconds(t: float) -> float:
    """A recorded time [s] rounded to the nanosecond it was recorded at (so that a time
    prints as tick x dt, ``60.0``, not ``60.00000000000001``)."""
    return round(float(t), 9)


def _finite_or_none(value: float) -> float | None:
    return float(value) if math.isfinite(value) else None


def _min_or_none(values: np.ndarray) -> float | None:
    """The smallest finite value, None if there is none."""
    finite = values[np.isfinite(values)]
    return float(finite.min()) if finite.size else None


def _max_or_none(values: np.ndarray) -> float | None:
    """The largest finite value, None if there is none."""
    finite = values[np.isfinite(values)]
    return float(finite.max()) if finite.size else None


def wrap_to_pi(angle: np.ndarray) -> np.ndarray:
    """|angle| wrapped to [0, pi] [rad], for display (headings are never wrapped in a run)."""
    return np.abs(np.mod(np.asarray(angle) + np.pi, 2.0 * np.pi) - np.pi)


def settle_time(time: np.ndarray, position_error: np.ndarray, radius: float) -> float | None:
    """The first sample time after which every robot's ||q_i - q_id|| stays below ``radius``.

    ``position_error`` is (T, N, 2); None if the last sample is not below ``radius``.
    """
    worst = np.max(np.linalg.norm(position_error, axis=2), axis=1)
    outside = np.flatnonzero(~(worst < radius))
    if outside.size == 0:
        return seconds(time[0])
    last = int(outside[-1])
    return seconds(time[last + 1]) if last + 1 < time.size else None


def lyapunov_max_increase(phi_II: np.ndarray) -> float | None:
    """The largest change of phi_II (eq. 44 of [Do2008]) between consecutive samples.

    Only pairs of finite samples count; None if there is no such pair. A value <= 0
    means phi_II never increased between samples, as eq. (48) predicts on the ideal plant.
    """
    rise = np.diff(phi_II)
    rise = rise[np.isfinite(rise)]
    return float(rise.max()) if rise.size else None


def _filter_kind(meta: str | None) -> str | None:
    """The ``kind`` of the recorded ``safety_filter`` meta (JSON), None if unfiltered."""
    return None if not meta else str(json.loads(meta)["kind"])


def summarize(data: RecordingData) -> dict:
    """The stable summary of a run (``SUMMARY_KEYS``); JSON-ready, None where undefined.

    ``min_gap_m`` is the min over every control tick and pair of
    ||q_ij|| - (R_lo_i + R_lo_j) (negative = overlapping safety discs), found at
    ``min_gap_time_s`` between ``min_gap_pair``; ``safety_violations`` and ``contacts``
    count (pair, control tick) events; ``peak_*`` and ``max_wheel_slip_mps`` are maxima
    over every control tick; ``saturated_fraction`` is the fraction of recorded
    (robot, sample) pairs whose torque was limited; ``obstacle_contacts`` counts
    ([robot, obstacle], control tick) events and ``min_obstacle_clearance_m`` is the min
    over every control tick and robot of the distance from its safety disc (R_lo about
    P0) to the nearest obstacle (negative: overlapping; None without obstacles);
    ``safety_filter`` the filter's kind (None: the run was not filtered) and
    ``filter_infeasible`` its ``filter_infeasible`` events (robot episodes; None without a
    filter).
    """
    team = data.team
    min_gap = team[layout.MIN_GAP.name][:, 0]
    summary: dict = {
        "scenario": data.scenario,
        "robots": data.n,
        "plant": data.plant,
        "status": data.status,
        "stop_reason": data.stop_reason,
        "duration_s": seconds(data.time[-1] - data.time[0]) if data.time.size else 0.0,
        "min_gap_m": None,
        "min_gap_pair": None,
        "min_gap_time_s": None,
    }
    if np.any(np.isfinite(min_gap)):
        k = int(np.nanargmin(min_gap))
        i, j, t = team[layout.MIN_GAP_ARGMIN.name][k]
        summary["min_gap_m"] = float(min_gap[k])
        summary["min_gap_pair"] = [data.names[int(i)], data.names[int(j)]]
        summary["min_gap_time_s"] = seconds(t)
    final_error = np.linalg.norm(data.position_error[-1], axis=1)
    summary.update(
        safety_violations=int(np.nansum(team[layout.SAFETY_VIOLATIONS.name])),
        contacts=int(np.nansum(team[layout.CONTACTS.name])),
        settle_time_s=settle_time(data.time, data.position_error, SETTLE_RADIUS_M),
        final_position_error_m=_finite_or_none(final_error.max()),
        final_heading_error_rad=_finite_or_none(wrap_to_pi(data.heading_error[-1]).max()),
        peak_torque_nm=_max_or_none(team[layout.PEAK_TAU.name][:, 0]),
        peak_requested_torque_nm=_max_or_none(team[layout.PEAK_TAU.name][:, 1]),
        saturated_fraction=float(np.mean(data.saturated)),
        max_wheel_slip_mps=_max_or_none(team[layout.MAX_SLIP.name][:, 0]),
        lyapunov_max_increase=lyapunov_max_increase(team[layout.LYAPUNOV.name][:, 0]),
        obstacle_contacts=int(np.nansum(team[layout.OBSTACLE_CONTACTS.name])),
        min_obstacle_clearance_m=_min_or_none(team[layout.MIN_OBSTACLE_CLEARANCE.name][:, 0]),
        safety_filter=_filter_kind(data.extra.get("safety_filter")),
    )
    infeasible = sum(e.kind == "filter_infeasible" for e in data.events)
    summary["filter_infeasible"] = None if summary["safety_filter"] is None else infeasible
    return {key: summary[key] for key in SUMMARY_KEYS}


def show_value(value: object) -> str:
    """A summary value as a table shows it: ``-`` for None, 6 significant digits."""
    if value is None:
        return "-"
    if isinstance(value, float):
        return f"{value:.6g}"
    if isinstance(value, list):
        return " - ".join(escaped(str(v)) for v in value)
    return escaped(str(value))


def format_summary(summary: dict) -> str:
    """The summary as a two-column text table; texts from the recording escaped
    (:func:`escaped`)."""
    width = max(len(key) for key in summary)
    return "\n".join(f"{key:<{width}}  {show_value(value)}" for key, value in summary.items())
