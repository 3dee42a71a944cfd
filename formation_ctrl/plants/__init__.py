"""The things being controlled: teams of differential-drive robots behind one interface.

- :mod:`formation_ctrl.plants.base`: :class:`TeamState`, :class:`StepReport`, :class:`Plant`;
- :mod:`formation_ctrl.plants.ideal`: eq. (5)-(6) of [Do2008] integrated exactly;
- :mod:`formation_ctrl.plants.mujoco`: the MuJoCo testbed built from ``models/diffdrive``;
- :mod:`formation_ctrl.plants.planar`: the planar velocity-level MuJoCo model of the same
  robot (no floor contacts; the plant of large teams).

Only ``base`` and ``ideal`` are imported here, so that using the ideal plant never loads
MuJoCo.
"""

from formation_ctrl.plants.base import Plant, StepReport, TeamState
from formation_ctrl.plants.ideal import IdealPlant, integrate_closed_loop, vector_field

__all__ = [
    "IdealPlant",
    "Plant",
    "StepReport",
    "TeamState",
    "integrate_closed_loop",
    "vector_field",
]
