"""What both drivers of a run build from a resolved scenario: the observer of each
recorded tick, and the plant (or, for continuous-time control, the check that the
controller has a continuous-time face).

:mod:`formation_ctrl.runner.run` (the sampled tick and how a run ends) and
:mod:`formation_ctrl.runner.continuous` (the continuous-time driver) both import from here,
so neither imports the other.
"""

from __future__ import annotations

import numpy as np

from formation_ctrl.controllers.base import ContinuousTime
from formation_ctrl.controllers.do2008 import TeamLaw
from formation_ctrl.errors import ConfigError
from formation_ctrl.plants.base import Plant
from formation_ctrl.plants.ideal import team_params
from formation_ctrl.plants.registry import make_plant
from formation_ctrl.runner.observe import Observer
from formation_ctrl.scenario.resolve import ResolvedScenario


def observer(sc: ResolvedScenario, **kwargs: object) -> Observer:
    """The run's observer: with the Lyapunov function (44) when the controller is the
    paper's law (its gains and backend), and the controller's series column names."""
    law = None
    if sc.paper_law:
        law = TeamLaw(sc.gains, sc.dims, sc.n, sc.controller.params.get("backend"))
    columns = sc.controller.ref.load().series_columns
    return Observer(sc.params, sc.offsets, sc.R_lo, law, columns=columns, world=sc.world, **kwargs)


def checked_plant(sc: ResolvedScenario, pose0: np.ndarray) -> Plant | None:
    """The sampled run's plant (:func:`~formation_ctrl.plants.registry.make_plant`), or
    None for a continuous-time run (whose robot parameters and controller are checked
    instead); ConfigError if the scenario cannot give it."""
    if sc.control_dt is None:
        team_params(sc)
        team = sc.controller.ref.load().team
        if team is None or not issubclass(team, ContinuousTime):
            raise ConfigError(
                f"{sc.source}: plant.ideal.mode: continuous needs a controller with a "
                f"continuous-time face (its state derivative), which controller.kind "
                f"{sc.controller.ref.kind!r} has not; use plant.ideal.mode: sampled"
            )
        return None
    return make_plant(sc, pose0)
