"""The interface every plant offers: read the team state, apply wheel torques, advance time.

State layout (robot on axis 0), shared by all plants:
- ``pose`` (N, 3): x, y of P0 [m] and heading phi [rad], continuous (unwrapped) in time;
- ``vel`` (N, 2): varpi = [v, w] from the wheel speeds by eq. (4) of [Do2008] [m/s, rad/s];
- ``omega`` (N, 2): wheel angular speeds [omega_1 (right), omega_2 (left)] [rad/s];
- ``body_vel`` (N, 3): the chassis' own velocity at P0 in its heading frame:
  forward, lateral [m/s] and yaw rate [rad/s]. On the ideal plant it is [v, 0, w];
  on a physical plant its difference from ``vel`` is the wheel slip.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Protocol, runtime_checkable

import numpy as np

if TYPE_CHECKING:
    from formation_ctrl.scenario.resolve import ResolvedScenario
    from formation_ctrl.world import StaticWorld


@dataclass(frozen=True)
class TeamState:
    """A snapshot of the whole team at time ``t`` [s]."""

    t: float
    pose: np.ndarray
    vel: np.ndarray
    omega: np.ndarray
    body_vel: np.ndarray

    @property
    def n(self) -> int:
        return self.pose.shape[0]


@dataclass(frozen=True)
class StepReport:
    """What happened while a plant advanced by one control period.

    ``contacts``: (K, 2) int array of robot index pairs (i < j) whose hulls touched at the
    end of the period; ``obstacle_contacts``: (K, 2) int array of [robot, obstacle id]
    pairs, sorted, whose hull touched an obstacle of the world then
    (:mod:`formation_ctrl.world`); ``warnings``: human-readable simulator warnings raised
    during it (e.g. MuJoCo's ``mjWARN_BADQACC``), empty if none.
    """

    contacts: np.ndarray = field(default_factory=lambda: np.zeros((0, 2), dtype=int))
    obstacle_contacts: np.ndarray = field(default_factory=lambda: np.zeros((0, 2), dtype=int))
    warnings: tuple[str, ...] = ()


@runtime_checkable
class Plant(Protocol):
    """A team of N differential-drive robots driven by wheel torques [N m]: the base of
    every plant kind of :mod:`formation_ctrl.plants.registry`."""

    @classmethod
    def from_scenario(cls, sc: ResolvedScenario, pose0: np.ndarray) -> Plant:
        """The plant of the resolved scenario ``sc`` at the poses ``pose0`` (N, 3), its
        wheels at ``sc.omega0``; ConfigError if the scenario cannot give it."""
        ...

    @property
    def n(self) -> int: ...

    @property
    def t(self) -> float: ...

    def read(self) -> TeamState:
        """The current team state."""
        ...

    def apply(self, tau: np.ndarray) -> None:
        """Set wheel torques (N, 2) [tau_1 (right), tau_2 (left)], held until the next call."""
        ...

    def advance(self, dt: float) -> StepReport:
        """Advance the plant by ``dt`` seconds with the torques last applied (zero-order hold)."""
        ...


def scenario_world(sc: ResolvedScenario) -> StaticWorld | None:
    """The static world a plant of ``sc`` is built with: None when it has neither
    obstacles nor a floor friction of its own."""
    return sc.world if (sc.world.n_obstacles or sc.world.friction is not None) else None
