"""The things being controlled: teams of differential-drive robots behind one interface.

- :mod:`formation_ctrl.plants.base`: :class:`TeamState`, :class:`StepReport`, :class:`Plant`;
- :mod:`formation_ctrl.plants.registry`: the plant kinds by name and :func:`make_plant`;
- :mod:`formation_ctrl.plants.ideal`: eq. (5)-(6) of [Do2008] integrated exactly;
- :mod:`formation_ctrl.plants.mujoco`: the MuJoCo testbed built from ``models/diffdrive``;
- :mod:`formation_ctrl.plants.planar`: the planar velocity-level MuJoCo model of the same
  robot (no floor contacts; the plant of large teams).

Only ``base`` is imported here, so that reading the registry's kinds (the scenario
schema) loads neither scipy nor numba nor MuJoCo.
"""

from formation_ctrl.plants.base import Plant, StepReport, TeamState

__all__ = ["Plant", "StepReport", "TeamState"]
