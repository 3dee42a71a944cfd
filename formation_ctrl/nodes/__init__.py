"""How the per-robot controllers run: in this process or one OS process per robot.

Both hosts implement :class:`ControllerHost` and exchange the same messages; see
:mod:`formation_ctrl.nodes.host` for the lock-step protocol of a control tick.
"""

from formation_ctrl.nodes.host import (
    ControllerHost,
    ControllerProcessError,
    ControllerSpec,
    LockStepHost,
)
from formation_ctrl.nodes.inprocess import InProcessHost
from formation_ctrl.nodes.processes import ProcessHost

__all__ = [
    "ControllerHost",
    "ControllerProcessError",
    "ControllerSpec",
    "InProcessHost",
    "LockStepHost",
    "ProcessHost",
]
