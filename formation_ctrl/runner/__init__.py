"""The only place that knows the plants, the controllers, sensing and the recorder.

:func:`run_scenario` runs a resolved scenario to a recording and says how it ended.
"""

from formation_ctrl.runner.run import (
    EXIT_CODES,
    RunOutcome,
    check_runnable,
    run_scenario,
    world_note,
)

__all__ = ["EXIT_CODES", "RunOutcome", "check_runnable", "run_scenario", "world_note"]
