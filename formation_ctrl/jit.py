"""How every compiled loop of the package is compiled: numba's ``njit`` with its on-disk
cache (next to the module, so a process loads rather than recompiles) and numpy's float
error model (a division by 0 gives an IEEE inf or NaN, as in numpy, never an exception).

numba checks a cached function against its own source file only: after editing a compiled
function that others call from another module, delete the ``__pycache__/*.nbi, *.nbc``
files of the callers' modules (or all of them), or the callers keep the old code.
"""

from __future__ import annotations

import numba

jit = numba.njit(cache=True, error_model="numpy")
"""The decorator of every compiled function here."""
