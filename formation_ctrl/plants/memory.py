"""A MuJoCo world's data, refused with one line when it cannot fit in memory.

MuJoCo sizes the arena of ``MjData`` (contacts and constraints) from the model; for a
team of N robots it grows as N²: measured on the paper's robot, 3.0 GB at N = 1000 and
11.1 GB at N = 2000 (``MjModel.narena``), ≈ 280 GB at 10 000. Compiling a world already
allocates one ``MjData``, and asking for more than the machine has ends in an allocation
error or the out-of-memory killer. So a large world's need is predicted first, from the
same world compiled at three small sizes (a quadratic through them), and refused when it
exceeds the available memory — by ``run --check`` too (scenarios/README.md, "limits");
``new_data`` checks the compiled model's exact need again.
"""

from __future__ import annotations

import os
from collections.abc import Callable

import mujoco
import numpy as np

from formation_ctrl.errors import ConfigError


def available_bytes() -> int | None:
    """``MemAvailable`` of /proc/meminfo [bytes], else free physical pages, else None."""
    try:
        with open("/proc/meminfo") as meminfo:
            for line in meminfo:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (OSError, ValueError):
        return None


PROBE_ABOVE = 500
"""Teams larger than this are probed before they are compiled (below it the need is at
most ≈ 0.8 GB)."""
_PROBES = (16, 32, 64)


def reserved_bytes(model: mujoco.MjModel) -> int:
    """What an MjData of ``model`` reserves [bytes]: its arena and its buffer."""
    return int(model.narena) + int(model.nbuffer)


def _check(need: float, what: str) -> None:
    have = available_bytes()
    if have is not None and need > have:
        raise ConfigError(
            f"{what}: MuJoCo would reserve {need / 1e9:.1f} GB for its data "
            f"(it grows as the square of the team size); {have / 1e9:.1f} GB "
            "of memory is available: use fewer robots or the ideal plant"
        )


def compile_world(
    spec: mujoco.MjSpec, n: int, build: Callable[[int], mujoco.MjSpec], what: str
) -> mujoco.MjModel:
    """``spec.compile()`` of a world of ``n`` robots that ``build(k)`` makes for any k;
    ConfigError (before compiling it) if its data would not fit in the available memory
    (module docstring)."""
    if n > PROBE_ABOVE:
        sizes = [reserved_bytes(build(k).compile()) for k in _PROBES]
        _check(float(np.polyval(np.polyfit(_PROBES, sizes, 2), n)), what)
    return spec.compile()


def new_data(model: mujoco.MjModel, what: str) -> mujoco.MjData:
    """``mujoco.MjData(model)``; ConfigError if it needs more memory than is available."""
    _check(reserved_bytes(model), what)
    return mujoco.MjData(model)
