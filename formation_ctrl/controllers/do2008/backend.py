"""Which implementation of the law's two stages runs: ``backend: compiled | numpy``.

Both sit behind one signature (M robots, neighbours in the padded layout, see
docs/derivation.md): :func:`formation_ctrl.control.stage_one.stage_one` and
:func:`formation_ctrl.control.stage_two.stage_two` (numpy, the readable reference), or
:func:`formation_ctrl.control.compiled.workspace.stage_one` and
:func:`formation_ctrl.control.compiled.workspace.stage_two` (the same loops compiled with
numba). The
choice is the law's own (a ``do2008`` param), never the runner's.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal, get_args

from formation_ctrl.control import stage_one, stage_two
from formation_ctrl.control.compiled import workspace
from formation_ctrl.control.compiled.stages import supports
from formation_ctrl.control.gains import Gains
from formation_ctrl.errors import ConfigError

Backend = Literal["compiled", "numpy"]
BACKENDS: tuple[str, ...] = get_args(Backend)


@dataclass(frozen=True)
class Stages:
    """Stage I (eq. 15-30, 42 first line) and Stage II (eq. 38, 42, 43, 46) of [Do2008],
    the functions of one signature. ``workspace(M, K)``, where the backend has one
    (compiled: :class:`formation_ctrl.control.compiled.workspace.Workspace`), gives an
    object with the same two methods that keeps its arrays between calls (its results are
    overwritten by its next call)."""

    stage_one: Callable
    stage_two: Callable
    workspace: Callable | None = None


STAGES: dict[str, Stages] = {
    "compiled": Stages(workspace.stage_one, workspace.stage_two, workspace.Workspace),
    "numpy": Stages(stage_one.stage_one, stage_two.stage_two),
}


def resolve_backend(backend: str | None, gains: Gains) -> Backend:
    """The backend to run for ``gains``: ``backend``, or by default ``"compiled"`` where it
    exists (:func:`formation_ctrl.control.compiled.stages.supports`: the polynomial bump) and
    ``"numpy"`` otherwise (the smooth bump).

    ConfigError for an unknown name or for ``"compiled"`` with what only numpy implements.
    """
    fits = supports(gains.psi_fn, gains.bump_fn)
    if backend is None:
        return "compiled" if fits else "numpy"
    if backend not in BACKENDS:
        raise ConfigError(f"unknown backend {backend!r}; valid backends: {', '.join(BACKENDS)}")
    if backend == "compiled" and not fits:
        raise ConfigError(
            f"backend 'compiled' implements only the polynomial bump, not bump {gains.bump!r}: "
            "use backend 'numpy' (valid backends: compiled, numpy)"
        )
    return backend  # type: ignore[return-value]
