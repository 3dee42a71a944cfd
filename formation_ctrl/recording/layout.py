"""Where a run's data lives in a recording: timeline, entity paths, series names.

The writer and the reader both use these names, so a recording written by one is read
by the other without any side file. Conventions (see docs/conventions.md):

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
OBSTACLES = "/world/obstacles"  # static: boxes, cylinders and the arena outline
OBSTACLE_BOXES = "/world/obstacles/boxes"
OBSTACLE_CYLINDERS = "/world/obstacles/cylinders"
OBSTACLE_ARENA = "/world/obstacles/arena"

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

THETA_SYMBOLS = ("b c", "d̄11", "d̄12", "m̄11", "c/b", "d̄21", "d̄22", "m̄22")
"""The paper's names of Θ's entries, in order: Θ = [b c, d̄11, d̄12, m̄11, c/b, d̄21, d̄22,
m̄22] (eq. 46 of [Do2008]; units in docs/recording.md)."""


def robot_name(i: int) -> str:
    """The entity name of robot ``i``: ``robot_00``, ``robot_01``, …"""
    return f"robot_{i:02d}"


def robot_metrics(i: int) -> str:
    """The metrics root of robot ``i``."""
    return f"{METRICS}/{robot_name(i)}"


def theta_hat_path(i: int) -> str:
    """The entity of robot ``i``'s estimates Θ̂_i, the paper's law's controller series
    ``theta_hat`` (the one place that says where they are: the reader and the blueprint
    ask here)."""
    return robot_controller(i, THETA_HAT.name)


def theta_true_path(i: int) -> str:
    """The entity of robot ``i``'s true Θ over time (recorded for the focus robot only, to
    draw beside Θ̂; the numbers of every robot are in ``/meta/theta_true``)."""
    return f"{robot_metrics(i)}/{THETA_TRUE.name}"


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
THETA_HAT = Series("theta_hat", tuple(f"theta_hat_{k}" for k in range(THETA_SIZE)))
THETA_TRUE = Series("theta_true", tuple(f"theta_{k}" for k in range(THETA_SIZE)))
SLIP = Series("slip", ("slip",))
SATURATED = Series("saturated", ("saturated",))

ROBOT_SERIES = (
    POSITION_ERROR,
    HEADING_ERROR,
    TAU,
    TAU_REQUESTED,
    VARPI,
    SLIP,
    SATURATED,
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


SAFETY = "safety"


def safety_series(name: str, width: int) -> Series:
    """The safety filter's series ``name`` of ``width`` values, at ``safety/NAME`` below a
    robot's metrics root; its columns ``NAME`` (one value) or ``NAME_k``."""
    return Series(
        f"{SAFETY}/{name}", (name,) if width == 1 else tuple(f"{name}_{k}" for k in range(width))
    )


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
# window min over robots of the distance from a safety disc to the nearest obstacle (nan
# without obstacles), and window sum of touching [robot, obstacle] pairs per tick
MIN_OBSTACLE_CLEARANCE = Series("min_obstacle_clearance", ("min_obstacle_clearance",))
OBSTACLE_CONTACTS = Series("obstacle_contacts", ("obstacle_contacts",))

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
    MIN_OBSTACLE_CLEARANCE,
    OBSTACLE_CONTACTS,
)

REFERENCE_SERIES = Series("reference", ("x_od", "y_od", "phi_od"))
