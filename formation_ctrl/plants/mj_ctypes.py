"""libmujoco's ``mj_step`` as a function pointer that compiled code calls.

The Python binding ``mujoco.mj_step(m, d, nstep)`` loops over the C function
``void mj_step(const mjModel* m, mjData* d)`` of the library the binding itself loaded
(``libmujoco.so.<version>`` beside the ``mujoco`` package). :data:`MJ_STEP` is that C
function typed for numba (``ExternalFunctionPointer``, passed as an argument, so that a
compiled caller stays in numba's on-disk cache: the address is not baked into the code);
:func:`addresses` gives the ``mjModel*`` and ``mjData*`` of a model and its data
(``_address``). One call of ``MJ_STEP(m, d)`` steps the same data as ``mujoco.mj_step(m,
d)``, to the bit (tests/plants/test_mj_ctypes.py); ``d.qpos``, ``d.qvel``, ``d.ctrl`` and
``d.warning.number`` stay numpy views of that data.
"""

from __future__ import annotations

import ctypes
from pathlib import Path

import mujoco

_LIBRARY = Path(mujoco.__file__).parent / f"libmujoco.so.{mujoco.__version__}"
_STEP_TYPE = ctypes.CFUNCTYPE(None, ctypes.c_uint64, ctypes.c_uint64)
MJ_STEP = _STEP_TYPE(ctypes.cast(ctypes.CDLL(str(_LIBRARY)).mj_step, ctypes.c_void_p).value)
"""``mj_step(mjModel*, mjData*)``: one physics step, callable from numba."""


def addresses(model: mujoco.MjModel, data: mujoco.MjData) -> tuple[int, int]:
    """The C addresses of ``model`` and ``data`` (their ``mjModel*`` and ``mjData*``)."""
    return int(model._address), int(data._address)
