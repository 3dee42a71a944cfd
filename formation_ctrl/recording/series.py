"""What the runner hands the recorder at every control tick."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from formation_ctrl.recording.gaps import ClosePairs
from formation_ctrl.recording.layout import THETA_SIZE, Series, controller_series, safety_series


@dataclass(frozen=True)
class TickSeries:
    """One control tick of a run, the whole team at once (robot on axis 0).

    The recorder may keep a reference to the last series it was given (to record the
    final state at ``close``): do not mutate these arrays after passing them.

    - ``pose`` (N, 3): x, y of P0 [m], heading phi [rad], continuous;
    - ``vel`` (N, 2): varpi = [v, w] [m/s, rad/s];
    - ``tau`` (N, 2): torques applied to the wheels, after any actuator limit [N m];
    - ``tau_requested`` (N, 2): what the control law asked for [N m];
    - ``ref_q_od`` (2,), ``ref_phi_od``: the common reference q_od [m], phi_od [rad];
    - ``q_d`` (N, 2): desired positions q_id = q_od + l_i (eq. 8) [m];
    - ``position_error`` (N, 2): q_i - q_id [m];
    - ``heading_error`` (N,): phi_i - phi_od [rad], continuous (never wrapped);
    - ``controller`` name -> (N, w): the controller's series (``Controller.series()``),
      columns named by ``controller_columns`` (name -> column names, optional);
      ``theta_true`` (N, 8): the true Theta, recorded once (static) from the first tick
      that carries it;
    - ``distances`` (N, N): ||q_i - q_j|| [m], or pairs i < j holding every overlapping
      pair and the min gap's (:class:`~formation_ctrl.recording.gaps.ClosePairs`: the
      close pairs, or every pair; then the recorder computes the rows of the (N, N) it
      records from ``pose``); ``min_gap``: min over pairs of
      ||q_ij|| - (R_lo_i + R_lo_j) [m]; ``log10_gap_all``: log10 of Gap_all (Fig. 4e), nan
      when any gap <= 0; ``negative_gaps``: the number of pairs with a negative gap
      (``formation_ctrl.recording.gaps.team_gaps`` computes all four); ``min_gap_pair``:
      (i, j), i < j, of ``min_gap``, optional (else found from the (N, N) distances);
    - ``lyapunov``: phi_II of eq. (44) of [Do2008], nan when not computed;
    - ``saturated`` (N,) bool: a robot's torque was limited this tick;
    - ``slip`` (N,): |wheel-odometry speed - chassis speed| [m/s];
    - ``safety_violations``: pairs closer than R_lo_i + R_lo_j this tick;
    - ``contacts``: pairs whose hulls touch this tick;
    - ``obstacle_clearance``: min over robots of the distance from its safety disc to the
      nearest obstacle [m] (negative: overlapping), nan without obstacles;
    - ``obstacle_contacts``: [robot, obstacle] pairs touching this tick;
    - ``safety`` name -> (N, w): the safety filter's series (empty without a filter;
      :class:`~formation_ctrl.runner.safety.FilteredTick`).
    """

    pose: np.ndarray
    vel: np.ndarray
    tau: np.ndarray
    tau_requested: np.ndarray
    ref_q_od: np.ndarray
    ref_phi_od: float
    q_d: np.ndarray
    position_error: np.ndarray
    heading_error: np.ndarray
    distances: np.ndarray | ClosePairs
    min_gap: float
    log10_gap_all: float
    negative_gaps: int
    lyapunov: float
    saturated: np.ndarray
    slip: np.ndarray
    safety_violations: int
    contacts: int
    theta_true: np.ndarray | None = None
    min_gap_pair: tuple[int, int] | None = None
    controller: dict[str, np.ndarray] = field(default_factory=dict)
    controller_columns: dict[str, tuple[str, ...]] = field(default_factory=dict)
    obstacle_clearance: float = float("nan")
    obstacle_contacts: int = 0
    safety: dict[str, np.ndarray] = field(default_factory=dict)

    def controller_layout(self) -> list[Series]:
        """The recorded form of ``controller``: one :class:`Series` per name."""
        return [
            controller_series(name, value.shape[1], self.controller_columns.get(name))
            for name, value in self.controller.items()
        ]

    def safety_layout(self) -> list[Series]:
        """The recorded form of ``safety`` (the filter's series): one :class:`Series` per
        name, at ``safety/NAME`` below a robot's metrics root."""
        return [safety_series(name, value.shape[1]) for name, value in self.safety.items()]

    def check_shapes(self, n: int) -> None:
        """Raise ``ValueError`` naming the first field whose shape does not fit a team of ``n``."""
        expected: dict[str, tuple[int, ...]] = {
            "pose": (n, 3),
            "vel": (n, 2),
            "tau": (n, 2),
            "tau_requested": (n, 2),
            "ref_q_od": (2,),
            "q_d": (n, 2),
            "position_error": (n, 2),
            "heading_error": (n,),
            "saturated": (n,),
            "slip": (n,),
        }
        if not isinstance(self.distances, ClosePairs):
            expected["distances"] = (n, n)
        if self.theta_true is not None:
            expected["theta_true"] = (n, THETA_SIZE)
        for name, value in (*self.controller.items(), *self.safety.items()):
            if not isinstance(value, np.ndarray) or value.ndim != 2 or value.shape[0] != n:
                raise ValueError(
                    f"TickSeries.controller[{name!r}]: expected ({n}, w), got "
                    f"{getattr(value, 'shape', type(value).__name__)}"
                )
        for name, shape in expected.items():
            value = getattr(self, name)
            if not isinstance(value, np.ndarray):
                raise ValueError(
                    f"TickSeries.{name}: expected a numpy array, got {type(value).__name__}"
                )
            got = value.shape
            if got != shape:
                raise ValueError(f"TickSeries.{name}: expected shape {shape}, got {got}")


@dataclass(frozen=True)
class UnrecordedTicks:
    """What ``ticks`` consecutive control ticks that are not samples add to the window
    series (:meth:`formation_ctrl.recording.writer.Recorder.log_window`): the time of the
    last ``t_last`` [s], the smallest gap ``min_gap`` [m] at ``min_gap_t`` [s] of the pair
    ``min_gap_pair`` (i < j), the peaks of |tau| and |tau requested| [N m] and the largest
    slip [m/s]; none of them had a contact, an overlap or an obstacle."""

    ticks: int
    t_last: float
    min_gap: float
    min_gap_t: float
    min_gap_pair: tuple[int, int]
    peak_tau: float
    peak_tau_requested: float
    max_slip: float
