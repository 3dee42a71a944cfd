"""Named deviations from the paper's ideal setting, each off unless a scenario asks for it.

The law of [Do2008] (``formation_ctrl.control``) stays untouched underneath; these act on
what it outputs, the same way whether the controllers run vectorised in one process or one
per OS process. One base (:class:`~formation_ctrl.deviations.base.Deviation`), one file
per kind (:mod:`.torque_limit`; :mod:`.adaptation`: adaptation off, anti-windup,
projection), and the registry that composes them in a fixed order (:mod:`.registry`).
"""

from formation_ctrl.deviations.adaptation import AdaptationOptions
from formation_ctrl.deviations.base import Deviation
from formation_ctrl.deviations.registry import DEVIATIONS, ORDER, Deviations, compose
from formation_ctrl.deviations.torque_limit import TorqueLimit, limit_torque

__all__ = [
    "DEVIATIONS",
    "ORDER",
    "AdaptationOptions",
    "Deviation",
    "Deviations",
    "TorqueLimit",
    "compose",
    "limit_torque",
]
