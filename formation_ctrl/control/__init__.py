"""The mathematics of the control law of [Do2008] (eq. 15-46), robot on axis 0.

:mod:`.stage_one` and :mod:`.stage_two` are the law's two stages in numpy (the readable
reference), :mod:`.compiled` the same stages compiled (numba); :mod:`.lyapunov` holds eq.
(44), (48). The controller that runs them, orchestrating the two exchanges of
derivation.md §6 once, is the ``do2008`` plug-in (:mod:`formation_ctrl.controllers.do2008`).
This package never imports a simulator, a recorder or the CLI.
"""

from formation_ctrl.control.gains import Gains, RobotDims
from formation_ctrl.control.lyapunov import phi_II, phi_II_rate

__all__ = ["Gains", "RobotDims", "phi_II", "phi_II_rate"]
