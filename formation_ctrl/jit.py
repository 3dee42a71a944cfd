"""How every compiled loop of the package is compiled: numba's ``njit`` with its on-disk
cache (next to the module, so a process loads rather than recompiles) and numpy's float
error model (a division by 0 gives an IEEE inf or NaN, as in numpy, never an exception).

numba checks a cached function against its own source file only: after editing a compiled
function that others call from another module, delete the ``__pycache__/*.nbi, *.nbc``
files of the callers' modules (or all of them), or the callers keep the old code.
"""

from __future__ import annotations

import importlib
from pathlib import Path

import numba
from numba.core.dispatcher import Dispatcher

jit = numba.njit(cache=True, error_model="numpy")
"""The decorator of every compiled function here."""


def jit_typed(signature: str):
    """:data:`jit` for exactly one ``signature``, compiled when the module is imported (or
    loaded from the cache): for a function that numba would otherwise compile once per way
    its callers' arguments are typed (``_ipow(x, 3)`` and ``_ipow(x, n)``: a ``Literal[int]``
    and an ``int64``, the same code compiled twice on a first run, docs/performance.md)."""
    return numba.njit(signature, cache=True, error_model="numpy")


LAW_MODULES = (
    "formation_ctrl.control.compiled.scalar",
    "formation_ctrl.control.compiled.stages",
)
"""The modules of the paper's law's compiled stages (do2008 ``backend: compiled``)."""


def uncached(modules: tuple[str, ...] = LAW_MODULES) -> list[str]:
    """Those of ``modules`` of which numba's on-disk cache holds nothing on this machine:
    numba compiles them on their first call (≈ 30 s for the law's, docs/performance.md).
    Imports them."""
    from numba.core.caching import FunctionCache

    missing = []
    for name in modules:
        module = importlib.import_module(name)
        compiled = [
            f
            for f in vars(module).values()
            if isinstance(f, Dispatcher) and f.py_func.__module__ == name
        ]
        if not compiled:
            continue
        folder = Path(FunctionCache(compiled[0].py_func).cache_path)
        if not any(folder.glob(f"{name.rsplit('.', 1)[-1]}.*.nbi")):
            missing.append(name)
    return missing
