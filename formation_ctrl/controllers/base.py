"""The controller extension point: what a robot's controller is given and what it returns.

One :class:`Controller` object runs per robot (in this process or in a process of its
own). Every control period the runner builds each robot's :class:`Observation` — its own
state, the common reference, and exactly what the channel delivered from the robots
inside its sensing disc — and calls, for every robot first, :meth:`Controller.broadcast`
(the optional second exchange), then :meth:`Controller.step` with the broadcasts it heard
(:class:`Messages`). ``step`` returns the wheel torques for the next period.

A controller never sees the plant's true mass, inertia or damping: :class:`RobotInfo`
holds only what a robot knows of itself (its dimensions, its sensing radii, its motor
limit, its control period); nominal model values, if a controller wants them, come
through its own ``params``. See docs/controllers.md.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from formation_ctrl.errors import FormationCtrlError
from formation_ctrl.reference import ReferenceSample

if TYPE_CHECKING:
    from formation_ctrl.plants.dop853 import CompiledSystem
    from formation_ctrl.plants.ideal import TeamDynamics
    from formation_ctrl.reference import Reference


def _empty(*shape: int, dtype: type = float) -> np.ndarray:
    return np.zeros((0, *shape), dtype=dtype)


@dataclass(frozen=True)
class RobotInfo:
    """What robot ``index`` knows of itself, fixed for a run.

    ``name`` its name in the scenario; ``offset`` (2,) l_i, its place in the formation
    relative to the reference q_od, world frame [m] (eq. 8 of [Do2008]); ``r`` wheel radius
    and ``b`` half the wheel track [m]; ``R_lo`` its safety radius and ``R_hi`` its sensing
    radius [m]; ``torque_limit`` its motors' bound [N m] (None: unbounded);
    ``control_dt`` its control period [s] (None: continuous-time control).
    """

    index: int
    name: str
    offset: np.ndarray
    r: float
    b: float
    R_lo: float
    R_hi: float
    torque_limit: float | None
    control_dt: float | None


@dataclass(frozen=True)
class NeighbourStates:
    """The state broadcasts a robot received this tick, one row per sender (k of them):
    ``index`` (k,) int the senders, ascending; ``pose`` (k, 3) [x, y, phi]; ``vel`` (k, 2)
    [v, w]; ``offset`` (k, 2) their l_j. Noise, delay and loss are already applied."""

    index: np.ndarray = field(default_factory=lambda: _empty(dtype=int))
    pose: np.ndarray = field(default_factory=lambda: _empty(3))
    vel: np.ndarray = field(default_factory=lambda: _empty(2))
    offset: np.ndarray = field(default_factory=lambda: _empty(2))

    def __len__(self) -> int:
        return int(self.index.shape[0])


@dataclass(frozen=True)
class SensedObstacles:
    """The obstacles whose boundary lies inside a robot's sensing disc, one row each:
    ``index`` (k,) int the obstacle ids, ``point`` (k, 2) the closest boundary point [m],
    ``distance`` (k,) the distance from the robot's position to it [m]."""

    index: np.ndarray = field(default_factory=lambda: _empty(dtype=int))
    point: np.ndarray = field(default_factory=lambda: _empty(2))
    distance: np.ndarray = field(default_factory=lambda: _empty())

    def __len__(self) -> int:
        return int(self.index.shape[0])


@dataclass(frozen=True)
class Observation:
    """What robot i has at time ``t`` [s]: its own ``pose`` (3,) [x, y, phi] (phi
    continuous, from the x axis) and ``vel`` (2,) [v, w]; the common reference ``ref`` at
    t; the ``neighbours`` it heard; the ``obstacles`` in its disc."""

    t: float
    pose: np.ndarray
    vel: np.ndarray
    ref: ReferenceSample
    neighbours: NeighbourStates = field(default_factory=NeighbourStates)
    obstacles: SensedObstacles = field(default_factory=SensedObstacles)


@dataclass(frozen=True)
class Messages:
    """The second exchange as a robot received it: ``index`` (k,) int the senders (the
    robots it heard this tick that broadcast), ``data`` (k, m) float their broadcasts."""

    index: np.ndarray
    data: np.ndarray

    def __len__(self) -> int:
        return int(self.index.shape[0])


class Controller(ABC):
    """One robot's controller. Subclass it, implement :meth:`step`, and register the
    class (see :mod:`formation_ctrl.controllers.registry`).

    ``kind`` is the name a scenario's ``controller.kind`` uses for it. Construction gets
    the robot's :class:`RobotInfo` and the scenario's ``controller.params``; a controller
    refuses bad params by raising :class:`formation_ctrl.errors.ConfigError` (or
    ``ValueError``/``TypeError``) with a one-line message.
    """

    kind: ClassVar[str] = ""
    team: ClassVar[type[TeamController] | None] = None
    """The optional team face (a :class:`TeamController` subclass), used in process."""
    series_columns: ClassVar[dict[str, tuple[str, ...]]] = {}
    """Optional names of the columns of a vector series (default ``NAME_k``)."""

    def __init__(self, robot: RobotInfo, params: dict[str, Any]) -> None:
        self.robot = robot
        self.params = dict(params)

    def broadcast(self, obs: Observation) -> np.ndarray | None:
        """The optional second exchange: a (m,) vector that reaches every robot that heard
        this one this tick, as :class:`Messages` in its :meth:`step`. Called for every
        robot before any ``step``. The default broadcasts nothing (``messages`` is None)."""
        return None

    @abstractmethod
    def step(self, obs: Observation, messages: Messages | None = None) -> np.ndarray:
        """(2,) wheel torques [N m], wheel 1 = right, for the next control period."""

    def series(self) -> dict[str, float | np.ndarray]:
        """What this controller wants recorded after the last :meth:`step`, name -> a float
        or a 1-D array (recorded under ``/metrics/robot_NN/controller/NAME``). Every call
        of a run must return the same names and shapes. The default records nothing."""
        return {}


class VelocityCommand(ABC):
    """The optional velocity face of a :class:`Controller` that computes a velocity
    command [v, w] and turns it into wheel torques by an inner loop of its own (the
    consensus baseline). Its :meth:`Controller.step` must equal
    ``track(obs, velocity_command(obs, messages))``. A run with a level-1 safety filter
    (``safety_filter.level: velocity``, docs/safety.md) calls the two halves instead of
    ``step``, filtering the command between them; ``series`` is read after ``track``."""

    @abstractmethod
    def velocity_command(self, obs: Observation, messages: Messages | None = None) -> np.ndarray:
        """(2,) the command [v, w] [m/s, rad/s] the controller asks for at this tick."""

    @abstractmethod
    def track(self, obs: Observation, vel_cmd: np.ndarray) -> np.ndarray:
        """(2,) wheel torques [N m] (wheel 1 = right) of the inner loop that follows
        ``vel_cmd`` (2,) [v, w] for the next control period, from the same ``obs``."""


class ControllerError(FormationCtrlError):
    """A controller misbehaved during a run: it raised, or returned something that is not
    (2,) finite wheel torques. ``robot`` its robot's name, ``kind`` its kind; the message
    is one line naming both and what happened. The run stops on it (exit 1)."""

    exit_code = 1

    def __init__(self, robot: str, kind: str, what: str) -> None:
        super().__init__(f"{robot} (controller {kind}): {what}")
        self.robot, self.kind, self.what = robot, kind, what


# -- the optional team face ------------------------------------------------------------


@dataclass(frozen=True)
class TeamNeighbours:
    """Every robot's :class:`NeighbourStates` at once, in the padded layout: ``index``
    (N, K) int the senders of receiver i, ascending, -1 on padding; ``pose`` (N, K, 3),
    ``vel`` (N, K, 2), ``offset`` (N, K, 2) (arbitrary finite values on padding)."""

    index: np.ndarray
    pose: np.ndarray
    vel: np.ndarray
    offset: np.ndarray

    @property
    def mask(self) -> np.ndarray:
        """(N, K) bool: True where ``index`` holds a sender."""
        return self.index >= 0


@dataclass(frozen=True)
class TeamObstacles:
    """Every robot's :class:`SensedObstacles` at once, in the padded layout: ``index``
    (N, K) int the obstacle ids robot i sensed, ascending, -1 on padding; ``point``
    (N, K, 2), ``distance`` (N, K) (zeros on padding)."""

    index: np.ndarray
    point: np.ndarray
    distance: np.ndarray

    @classmethod
    def padded(cls, sensed: Sequence[SensedObstacles]) -> TeamObstacles:
        """The padded layout of per-robot ``sensed`` (K = the most any robot sensed)."""
        n, k = len(sensed), max((len(s) for s in sensed), default=0)
        index = np.full((n, k), -1, dtype=int)
        point, distance = np.zeros((n, k, 2)), np.zeros((n, k))
        for i, s in enumerate(sensed):
            c = len(s)
            index[i, :c], point[i, :c], distance[i, :c] = s.index, s.point, s.distance
        return cls(index=index, point=point, distance=distance)

    def robot(self, i: int) -> SensedObstacles:
        """Robot ``i``'s :class:`SensedObstacles` (its slots without the padding)."""
        c = int(np.count_nonzero(self.index[i] >= 0))
        return SensedObstacles(
            index=self.index[i, :c], point=self.point[i, :c], distance=self.distance[i, :c]
        )


@dataclass(frozen=True)
class TeamObservation:
    """Every robot's :class:`Observation` at once, robot on axis 0: ``t`` [s], ``pose``
    (N, 3), ``vel`` (N, 2), the common ``ref``, the ``neighbours`` each heard and the
    ``obstacles`` each sensed (None: the world has none)."""

    t: float
    pose: np.ndarray
    vel: np.ndarray
    ref: ReferenceSample
    neighbours: TeamNeighbours
    obstacles: TeamObstacles | None = None


@dataclass(frozen=True)
class TeamMessages:
    """The second exchange for the whole team, in the slots of the observation's
    neighbours: ``index`` (N, K) as there, ``data`` (N, K, m) robot ``index[i, k]``'s
    broadcast (zeros on padding)."""

    index: np.ndarray
    data: np.ndarray


class TeamController(ABC):
    """The optional team face of a controller kind (``Controller.team``): the same law for
    the N robots at once, robot on axis 0, for speed in process. It must give the numbers of
    the per-robot face (tested). Built from every robot's :class:`RobotInfo` and the
    common ``params``; the runner calls :meth:`broadcast` and :meth:`step` once per tick
    (the exchange between them is the runner's, :mod:`formation_ctrl.controllers.exchange`).
    """

    def __init__(self, robots: Sequence[RobotInfo], params: dict[str, Any]) -> None:
        self.robots = tuple(robots)
        self.params = dict(params)

    def broadcast(self, obs: TeamObservation) -> np.ndarray | None:
        """(N, m) every robot's broadcast, or None (no second exchange)."""
        return None

    @abstractmethod
    def step(self, obs: TeamObservation, messages: TeamMessages | None = None) -> np.ndarray:
        """(N, 2) wheel torques [N m] for the next control period."""

    def series(self) -> dict[str, np.ndarray]:
        """As :meth:`Controller.series`, every value with the robot on axis 0 ((N,) or
        (N, w))."""
        return {}


class TeamVelocityCommand(ABC):
    """The team form of :class:`VelocityCommand`, robot on axis 0: what the runner calls
    for a level-1 safety filter (docs/safety.md) instead of :meth:`TeamController.step`,
    after :meth:`TeamController.broadcast` as ever."""

    @abstractmethod
    def velocity_command(
        self, obs: TeamObservation, messages: TeamMessages | None = None
    ) -> np.ndarray:
        """(N, 2) every robot's command [v, w] [m/s, rad/s]."""

    @abstractmethod
    def track(self, obs: TeamObservation, vel_cmd: np.ndarray) -> np.ndarray:
        """(N, 2) wheel torques [N m] of every robot's inner loop following ``vel_cmd``
        (N, 2)."""


class ContinuousTime(ABC):
    """The continuous-time face of a team controller whose only memory is a state x (N, s)
    it integrates by dx/dt (the paper's law: theta_hat, eq. 46). The ideal plant's
    continuous mode integrates x with the plant's state: before each evaluation it calls
    :meth:`set_state`, after :meth:`TeamController.step` it reads :meth:`state_rate`. A
    controller with this face does not integrate x itself when ``control_dt`` is None."""

    @abstractmethod
    def state(self) -> np.ndarray:
        """(N, s) the current state x."""

    @abstractmethod
    def set_state(self, x: np.ndarray) -> None:
        """Make ``x`` (N, s) the state the next step uses."""

    @abstractmethod
    def state_rate(self) -> np.ndarray:
        """(N, s) dx/dt at the last step."""

    def compiled_closed_loop(
        self, reference: Reference, dynamics: TeamDynamics
    ) -> CompiledSystem | None:
        """Optionally, the whole closed loop with the ideal plant as one compiled
        right-hand side of ``y = [state.ravel(), x.ravel()]`` (state (N, 5) ``[x, y, phi,
        v, w]``, the plant's coefficients ``dynamics``, the common ``reference``), which
        must give what :meth:`set_state`, the team's step and :meth:`state_rate` give
        around eq. (5) (tested). The runner then integrates a whole segment in one
        compiled call. The default: None (the runner evaluates this face step by step)."""
        return None
