"""What the robots sense of each other.

- :mod:`.pairs`: the one pair search (the pairs of a team closer than a radius), used by
  sensing, the Lyapunov function's beta support, the law's default neighbours and the
  recorder's gaps; :mod:`.cells` its grid of cells;
- :mod:`.heard`: who hears whom (Assumption 1 of [Do2008]) in a padded layout, and the
  gathering of the senders' values;
- :mod:`.channel`: the state broadcasts through noise, delay and message loss.
"""

from formation_ctrl.sensing.channel import Channel, HeardStates, SensingOptions
from formation_ctrl.sensing.heard import Heard, gather, select, who_hears
from formation_ctrl.sensing.pairs import Pairs, close_pairs

__all__ = [
    "Channel",
    "Heard",
    "HeardStates",
    "Pairs",
    "SensingOptions",
    "close_pairs",
    "gather",
    "select",
    "who_hears",
]
