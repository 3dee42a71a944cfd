"""Where a run's data lives in a recording: timeline, entity paths, series names.

The writer and the reader both use these names, so a recording written by one is read
by the other without any side file. Conventions (see design/conventions.md):

- one timeline, ``sim_time`` (a duration, seconds);
- spatial data under ``/world`` (robots, heading arrows, desired positions, the common
  reference, trails, safety and sensing discs);
- time series under ``/metrics``, one child per robot (``/metrics/robot_03/tau``) and
  ``/metrics/team/...`` for team-wide numbers; ``/metrics/reference`` holds q_od, phi_od.

Several series of one quantity share one entity (e.g. ``tau`` holds tau_1 and tau_2, named
in a static ``SeriesLines``): every entity costs one Rerun chunk per flush, ≈ 50-100 µs
each, so one entity per scalar would cost ≈ 4x more per control tick (measured).
"""

from __future__ import annotations

from dataclasses import dataclass

TIMELINE = "sim_time"

WORLD = "/world"
ROBOTS = "/world/robots"
HEADINGS = "/world/robots/heading"
DESIRED = "/world/desired"
REFERENCE_TRAIL = "/world/reference"
TRAILS = "/world/trails"
SAFETY_DISCS = "/world/discs/safety"
SENSING_DISCS = "/world/discs/sensing"

METRICS = "/metrics"
TEAM = "/metrics/team"
REFERENCE = "/metrics/reference"
EVENTS = "/events"

SCENARIO_DOC = "/scenario"
META_DOC = "/meta"
META_INFO = "/meta/info"
META_STATUS = "/meta/status"
META_THETA_TRUE = "/meta/theta_true"

FORMAT_NAME = "formation_ctrl.recording"
FORMAT_VERSION = 1

THETA_SIZE = 8


def robot_name(i: int) -> str:
    """The entity name of robot ``i``: ``robot_00``, ``robot_01``, …"""
    return f"robot_{i:02d}"


def robot_metrics(i: int) -> str:
    """The metrics root of robot ``i``."""
    return f"{METRICS}/{robot_name(i)}"


@dataclass(frozen=True)
class Series:
    """One recorded entity of scalars: its path below its root and its series names."""

    name: str
    columns: tuple[str, ...]

    @property
    def width(self) -> int:
        return len(self.columns)


# Per-robot series below /metrics/robot_XX. ``distance`` depends on the team and is built
# by ``distance_series``; the controller's own (the paper's law: ``theta_hat``, ``alpha``)
# below ``controller/``, by ``controller_series``.
POSITION_ERROR = Series("position_error", ("x", "y"))
HEADING_ERROR = Series("heading_error", ("phi",))
TAU = Series("tau", ("tau_1", "tau_2"))
TAU_REQUESTED = Series("tau_requested", ("tau_1", "tau_2"))
VARPI = Series("varpi", ("v", "w"))
SLIP = Series("slip", ("slip",))
SATURATED = Series("saturated", ("saturated",))

ROBOT_SERIES = (
    POSITION_ERROR, HEADING_ERROR, TAU, TAU_REQUESTED, VARPI, SLIP, SATURATED,
)

CONTROLLER = "controller"
"""Below a robot's metrics: the series its controller gives (``Controller.series()``)."""


def controller_series(name: str, width: int, columns: tuple[str, ...] | None = None) -> Series:
    """A controller series ``name`` of ``width`` values, at ``controller/NAME`` below a
    robot's metrics root; its columns ``columns`` if the controller names them, else
    ``NAME`` (one value) or ``NAME_k``."""
    if columns is None or len(columns) != width:
        columns = (name,) if width == 1 else tuple(f"{name}_{k}" for k in range(width))
    return Series(f"{CONTROLLER}/{name}", tuple(columns))


def robot_controller(i: int, name: str) -> str:
    """The entity path of robot ``i``'s controller series ``name``:
    ``/metrics/robot_NN/controller/NAME``."""
    return f"{robot_metrics(i)}/{CONTROLLER}/{name}"


DISTANCE = "distance"


ALL_DISTANCES_MAX = 50
"""Teams up to this size record every robot's distances to all others (N^2 per sample);
larger ones only the focus robot's (Fig. 4d), N per sample."""


def distance_robots(n: int, focus: int) -> tuple[int, ...]:
    """The robots whose ``distance`` series a team of ``n`` records (focus robot ``focus``)."""
    return tuple(range(n)) if n <= ALL_DISTANCES_MAX else (focus,)


def distance_series(i: int, n: int) -> Series:
    """Distances ||q_i - q_j|| [m] from robot ``i`` to every other robot j, named by j."""
    return Series(DISTANCE, tuple(robot_name(j) for j in range(n) if j != i))


# Team series below /metrics/team. Numbers marked "window" cover every control tick since
# the previous recorded sample, so decimation to ``rate_hz`` never hides a peak or a contact.
MIN_GAP = Series("min_gap", ("min_gap",))  # window min of ||q_ij|| - (R_lo_i + R_lo_j)
MIN_GAP_ARGMIN = Series("min_gap_argmin", ("robot_i", "robot_j", "time"))  # where/when
LOG10_GAP_ALL = Series("log10_gap_all", ("log10_gap_all",))
NEGATIVE_GAPS = Series("negative_gaps", ("negative_gaps",))
LYAPUNOV = Series("lyapunov", ("phi_II",))
SATURATED_COUNT = Series("saturated_count", ("saturated_count",))
CONTACTS = Series("contacts", ("contacts",))  # window sum of touching pairs per tick
SAFETY_VIOLATIONS = Series("safety_violations", ("safety_violations",))  # window sum
MAX_SLIP = Series("max_slip", ("max_slip",))  # window max over robots
PEAK_TAU = Series("peak_tau", ("commanded", "requested"))  # window max |tau| over robots

TEAM_SERIES = (
    MIN_GAP,
    MIN_GAP_ARGMIN,
    LOG10_GAP_ALL,
    NEGATIVE_GAPS,
    LYAPUNOV,
    SATURATED_COUNT,
    CONTACTS,
    SAFETY_VIOLATIONS,
    MAX_SLIP,
    PEAK_TAU,
)

REFERENCE_SERIES = Series("reference", ("x_od", "y_od", "phi_od"))
