"""``python -m formation_ctrl.cli``: the ``formation-ctrl`` command."""

import sys

from formation_ctrl.cli.main import main

sys.exit(main())
