"""All controllers in this process, called one after the other: the per-robot path."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from formation_ctrl.nodes.host import ControllerSpec, LockStepHost, default_names


class InProcessHost(LockStepHost):
    """N controller objects built here from their specs, served in robot order.

    An exception a controller raises propagates unchanged, with a note naming the robot,
    the request and the tick.
    """

    def __init__(self, specs: Sequence[ControllerSpec], names: Sequence[str] | None = None):
        self.names = tuple(names) if names is not None else default_names(len(specs))
        if len(self.names) != len(specs):
            raise ValueError(f"{len(specs)} specs but {len(self.names)} names")
        self.ticks = 0
        self.controllers: list[Any] = [spec.build() for spec in specs]
        self._closed = False

    def call(self, method: str, per_robot_args: Sequence[tuple[Any, ...]]) -> list[Any]:
        if self._closed:
            raise RuntimeError("InProcessHost is closed")
        self._check_count(method, per_robot_args)
        results = []
        for name, controller, args in zip(
            self.names, self.controllers, per_robot_args, strict=True
        ):
            try:
                results.append(getattr(controller, method)(*args))
            except Exception as exc:
                exc.add_note(f"in the controller of {name} during {method} at tick {self.ticks}")
                raise
        return results

    def attribute(self, name: str) -> list[Any]:
        """``getattr(controller, name)`` of every robot (e.g. ``theta_hat``)."""
        return [getattr(controller, name) for controller in self.controllers]

    def close(self) -> None:
        self._closed = True
