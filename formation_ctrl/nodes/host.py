"""What every way of running the per-robot controllers offers: one lock-step protocol.

A host holds N controllers, robot i's built by ``specs[i].build()``, and calls the same
method on each of them with that robot's arguments, returning the N results in robot
order. A control tick of equations.md section 6 is, in order:

1. ``stage_one(own_msgs, heard, ref)``: robot i gets its own state broadcast, the list of
   broadcasts it heard (exchange 1) and the common reference; returns its stage-one
   broadcast;
2. ``stage_two(heard)``: robot i gets the stage-one broadcasts it heard (exchange 2);
   returns its output (torques, adaptation rate, diagnostics);
3. ``advance(dt, per_robot_args)``: robot i integrates its own states (e.g. ``theta_hat``)
   by ``dt`` with its argument.

The hosts do not know what the messages are: any picklable objects pass. Who hears whom,
with noise, delay or loss, is decided by the runner (:mod:`formation_ctrl.sensing`) and
is identical whichever host runs the controllers.
"""

from __future__ import annotations

import itertools
from abc import ABC, abstractmethod
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol, Self

import numpy as np

from formation_ctrl.errors import FormationCtrlError


@dataclass(frozen=True)
class ControllerSpec:
    """How to build one robot's controller: ``factory(*args, **kwargs)``.

    For a host that runs controllers in other processes, ``factory`` must be importable
    by its qualified name (a module-level class or function) and the arguments picklable.
    """

    factory: Callable[..., Any]
    args: tuple[Any, ...] = ()
    kwargs: Mapping[str, Any] = field(default_factory=dict)

    def build(self) -> Any:
        return self.factory(*self.args, **self.kwargs)


class ControllerProcessError(FormationCtrlError):
    """A robot's controller process died, hung, or its controller raised.

    ``robot``: the robot's name; ``request``: the method being served; ``tick``: the
    number of completed ``advance`` calls; ``traceback_text``: the worker's formatted
    traceback when the controller raised, else ``None``. The message is one line.
    """

    def __init__(
        self,
        robot: str,
        request: str,
        tick: int,
        reason: str,
        traceback_text: str | None = None,
    ) -> None:
        super().__init__(f"{robot}: {reason} (during {request} at tick {tick})")
        self.robot = robot
        self.request = request
        self.tick = tick
        self.reason = reason
        self.traceback_text = traceback_text


class ControllerHost(Protocol):
    """The lock-step protocol of the module docstring; a context manager that closes."""

    @property
    def names(self) -> tuple[str, ...]: ...

    def call(self, method: str, per_robot_args: Sequence[tuple[Any, ...]]) -> list[Any]: ...

    def call_vectors(self, method: str, flat: np.ndarray, bounds: np.ndarray) -> np.ndarray: ...

    def attribute(self, name: str) -> list[Any]: ...

    def stage_one(
        self, own_msgs: Sequence[Any], heard: Sequence[Sequence[Any]], ref: Any
    ) -> list[Any]: ...

    def stage_two(self, heard: Sequence[Sequence[Any]]) -> list[Any]: ...

    def advance(self, dt: float, per_robot_args: Sequence[Any]) -> None: ...

    def close(self) -> None: ...

    def __enter__(self) -> Self: ...

    def __exit__(self, *exc: object) -> None: ...


def default_names(n: int) -> tuple[str, ...]:
    """``robot 0`` … ``robot N-1``: the names errors use when the runner gives none."""
    return tuple(f"robot {i}" for i in range(n))


class LockStepHost(ABC):
    """The three stages in terms of :meth:`call`; subclasses provide the transport.

    ``ticks`` counts the completed ``advance`` calls.
    """

    names: tuple[str, ...]
    ticks: int

    @abstractmethod
    def call(self, method: str, per_robot_args: Sequence[tuple[Any, ...]]) -> list[Any]:
        """``controller_i.method(*per_robot_args[i])`` for every robot i, in robot order."""

    def call_vectors(self, method: str, flat: np.ndarray, bounds: np.ndarray) -> np.ndarray:
        """``controller_i.method(flat[bounds[i]:bounds[i + 1]])`` for every robot i, each
        returning a 1-D float64 array of one common length m: the (N, m) array of them.

        ``flat`` (1-D float64, C order) is handed over: robot i's argument may be a view
        of it, so the caller builds a fresh one per call."""
        self._check_count(method, bounds[1:])
        edges = bounds.tolist()
        return np.array(self.call(method, [(flat[a:b],) for a, b in itertools.pairwise(edges)]))

    @abstractmethod
    def attribute(self, name: str) -> list[Any]:
        """``getattr(controller_i, name)`` for every robot i (e.g. ``theta_hat``)."""

    @abstractmethod
    def close(self) -> None:
        """Release the controllers; idempotent."""

    def _check_count(self, what: str, items: Sequence[Any]) -> None:
        if len(items) != len(self.names):
            raise ValueError(f"{what}: expected {len(self.names)} entries, got {len(items)}")

    def stage_one(
        self, own_msgs: Sequence[Any], heard: Sequence[Sequence[Any]], ref: Any
    ) -> list[Any]:
        """Exchange 1 in, stage-one broadcasts out (equations.md section 6)."""
        self._check_count("stage_one own_msgs", own_msgs)
        self._check_count("stage_one heard", heard)
        return self.call(
            "stage_one", [(own, list(h), ref) for own, h in zip(own_msgs, heard, strict=True)]
        )

    def stage_two(self, heard: Sequence[Sequence[Any]]) -> list[Any]:
        """Exchange 2 in, per-robot outputs out (equations.md section 6)."""
        self._check_count("stage_two heard", heard)
        return self.call("stage_two", [(list(h),) for h in heard])

    def advance(self, dt: float, per_robot_args: Sequence[Any]) -> None:
        """Every controller integrates its own states by ``dt`` [s]; ends the tick."""
        self._check_count("advance per_robot_args", per_robot_args)
        self.call("advance", [(dt, x) for x in per_robot_args])
        self.ticks += 1

    def __enter__(self) -> Self:
        return self

    def __exit__(self, exc_type: object, exc: BaseException | None, tb: object) -> None:
        self.close()
