"""Per-stage wall time of one run, without touching the runner: ``timed_run`` wraps the
collaborators ``formation_ctrl.runner.run`` builds (plant, sensing, channel, team,
observer, recorder) in thin timers for the duration of one call, and records the torques
applied at every tick so that the physics can be replayed alone (``replay_physics``).

Outside ``timed_run`` nothing is wrapped: zero cost when off.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

import formation_ctrl.runner.run as run_module

STAGES = ("physics", "sensing", "exchange", "control", "observe", "recording", "compiled")
"""Stages of the control loop (``compiled``: the ticks of :mod:`formation_ctrl.runner.fast_loop`,
their own sensing, law and ``mj_step`` calls; ``observe`` and ``recording``: the
observer's series and the recorder's ``log_tick`` of every sample, compiled or not; the
others: the Python ticks); ``setup`` (world compile, team and its processes) apart."""


@dataclass
class Timings:
    """Accumulated seconds per stage (``STAGES``), the applied torques and step counts;
    ``phases``: the seconds of what a run does once outside its loop's stages, opening its
    recording (``recorder_open``: Rerun's stream, the static entities) and closing it
    (``recorder_close``: the last flush, the footer, the compaction, the rename)."""

    seconds: dict[str, float] = field(default_factory=lambda: dict.fromkeys(STAGES, 0.0))
    phases: dict[str, float] = field(
        default_factory=lambda: dict.fromkeys(("recorder_open", "recorder_close"), 0.0)
    )
    torques: list[np.ndarray] = field(default_factory=list)
    nsteps: list[int] = field(default_factory=list)
    plant: Any = None
    setup: float = 0.0
    setup_cpu: float = 0.0

    def timed(self, stage: str, fn: Callable) -> Callable:
        return accumulated(self.seconds, stage, fn)


def accumulated(seconds: dict[str, float], key: str, fn: Callable) -> Callable:
    """``fn`` adding the wall time of every call to ``seconds[key]`` (from 0)."""
    seconds.setdefault(key, 0.0)

    def wrapper(*args: Any, **kwargs: Any) -> Any:
        t0 = time.perf_counter()
        try:
            return fn(*args, **kwargs)
        finally:
            seconds[key] += time.perf_counter() - t0

    return wrapper


def _timed_plant(plant: Any, timings: Timings) -> Any:
    """``plant`` with its read/apply/advance counted as physics (its own methods wrapped on
    the instance, so that it stays the plant class the runner checks for); ``apply``
    keeps the torques."""
    read, apply, advance = plant.read, plant.apply, plant.advance
    seconds = timings.seconds

    def timed_apply(tau: np.ndarray) -> None:
        t0 = time.perf_counter()
        apply(tau)
        timings.torques.append(np.array(plant.data.ctrl, copy=True))
        seconds["physics"] += time.perf_counter() - t0

    def timed_advance(dt: float) -> Any:
        timings.nsteps.append(round(dt / plant.timestep))
        t0 = time.perf_counter()
        try:
            return advance(dt)
        finally:
            seconds["physics"] += time.perf_counter() - t0

    plant.read = timings.timed("physics", read)
    plant.apply, plant.advance = timed_apply, timed_advance
    return plant


def _timed_fast_loop(factory: Callable, timings: Timings, compiled: bool) -> Callable:
    """``fast_loop`` whose segments count as ``compiled`` and hand their controls to the
    replay (``FastLoop.applied``); the observer's and the recorder's work on the samples
    a segment holds counts as ``observe`` and ``recording``, not twice. With ``compiled``
    False, no run takes it (every tick is the Python tick)."""

    def build(*args: Any, **kwargs: Any) -> Any:
        fast = factory(*args, **kwargs) if compiled else None
        if fast is None:
            return None
        fast.applied = timings.torques
        run = timings.timed("compiled", fast.run)
        seconds = timings.seconds

        def counted(*a: Any, **k: Any) -> Any:
            before = len(timings.torques)
            nested = seconds["observe"] + seconds["recording"]
            out = run(*a, **k)
            seconds["compiled"] -= seconds["observe"] + seconds["recording"] - nested
            timings.nsteps.extend([fast.nstep] * (len(timings.torques) - before))
            return out

        fast.run = counted
        return fast

    return build


@contextmanager
def _patched(timings: Timings, compiled: bool):
    saved = {
        k: getattr(run_module, k)
        for k in (
            "checked_plant",
            "who_hears",
            "Channel",
            "build_team",
            "ControlledTeam",
            "observer",
            "_recorder",
            "fast_loop",
        )
    }

    def make_plant(*args: Any, **kwargs: Any) -> Any:
        t0, c0 = time.perf_counter(), time.process_time()
        plant = _timed_plant(saved["checked_plant"](*args, **kwargs), timings)
        timings.setup += time.perf_counter() - t0
        timings.setup_cpu += time.process_time() - c0
        timings.plant = plant
        return plant

    def wrap_methods(factory: Callable, methods: dict[str, str], setup: bool = False) -> Callable:
        def build(*args: Any, **kwargs: Any) -> Any:
            t0, c0 = time.perf_counter(), time.process_time()
            obj = factory(*args, **kwargs)
            if setup:  # building the team (starting its processes) is setup, not the loop
                timings.setup += time.perf_counter() - t0
                timings.setup_cpu += time.process_time() - c0
            if factory is saved["_recorder"]:
                timings.phases["recorder_open"] += time.perf_counter() - t0
                obj.close = accumulated(timings.phases, "recorder_close", obj.close)
            for method, stage in methods.items():
                setattr(obj, method, timings.timed(stage, getattr(obj, method)))
            return obj

        return build

    run_module.checked_plant = make_plant
    run_module.who_hears = timings.timed("sensing", saved["who_hears"])
    run_module.Channel = wrap_methods(saved["Channel"], {"transmit": "exchange"})
    run_module.build_team = wrap_methods(saved["build_team"], {}, setup=True)
    run_module.ControlledTeam = wrap_methods(saved["ControlledTeam"], {"tick": "control"})
    run_module.observer = wrap_methods(saved["observer"], {"series": "observe"})
    run_module._recorder = wrap_methods(saved["_recorder"], {"log_tick": "recording"})
    run_module.fast_loop = _timed_fast_loop(saved["fast_loop"], timings, compiled)
    try:
        yield
    finally:
        for k, v in saved.items():
            setattr(run_module, k, v)


@contextmanager
def timed_attributes(seconds: dict[str, float], targets: list[tuple[Any, str]]):
    """Each ``(owner, name)`` of ``targets`` (a module's function, a class's method) adding
    its wall time to ``seconds[name]`` while the context lasts."""
    saved = [(owner, name, getattr(owner, name)) for owner, name in targets]
    for owner, name, fn in saved:
        setattr(owner, name, accumulated(seconds, name, fn))
    try:
        yield
    finally:
        for owner, name, fn in saved:
            setattr(owner, name, fn)


@contextmanager
def numba_dispatch(seconds: dict[str, float], key: str = "numba"):
    """numba's lazy dispatch — compiling a function on its first call, or loading it from
    the on-disk cache — adds its wall time to ``seconds[key]`` while the context lasts
    (the outermost call only: its callees' are inside it)."""
    from numba.core.dispatcher import Dispatcher

    original, depth = Dispatcher._compile_for_args, [0]
    seconds.setdefault(key, 0.0)

    def timed(self: Any, *args: Any, **kwargs: Any) -> Any:
        depth[0] += 1
        t0 = time.perf_counter()
        try:
            return original(self, *args, **kwargs)
        finally:
            depth[0] -= 1
            if depth[0] == 0:
                seconds[key] += time.perf_counter() - t0

    Dispatcher._compile_for_args = timed
    try:
        yield
    finally:
        Dispatcher._compile_for_args = original


def timed_call(
    fn: Callable, *args: Any, compiled: bool = True, **kwargs: Any
) -> tuple[Any, Timings]:
    """``fn(*args, **kwargs)`` with the per-stage timers on every run it makes (e.g.
    :func:`formation_ctrl.sweep.run_job`); (its result, the timings). ``compiled`` False:
    the Python tick at every tick, even where the run could take the compiled ticks of
    :mod:`formation_ctrl.runner.fast_loop`."""
    timings = Timings()
    with _patched(timings, compiled):
        out = fn(*args, **kwargs)
    return out, timings


def timed_run(sc: Any, out: Path, compiled: bool = True, **kwargs: Any) -> tuple[Any, Timings]:
    """``run_scenario(sc, out, **kwargs)`` with per-stage timers; (outcome, timings);
    ``compiled`` as in :func:`timed_call`."""
    return timed_call(run_module.run_scenario, sc, out, compiled=compiled, **kwargs)


def replay_physics(timings: Timings, repeats: int = 1) -> tuple[float, float]:
    """Bare physics of the run: the recorded torques replayed with the same ``mj_step``
    calls (and, for the planar plant, the same coefficient rewrites) from
    ``plant.initial_data()``. Returns (best wall [s] of ``repeats``, largest
    |qpos difference| to the run's final state, which must be 0: the replay is faithful)."""
    plant = timings.plant
    m = plant.model
    # the planar plant rewrites its heading-dependent tendon coefficients before every
    # step (plants/planar.py): part of its physics, so part of the replay
    rewrite = getattr(plant, "set_heading_coefficients", None)
    best = float("inf")
    for _ in range(repeats):
        d = plant.initial_data()
        ctrl = d.ctrl
        t0 = time.perf_counter()
        for tau, nstep in zip(timings.torques, timings.nsteps, strict=True):
            ctrl[:] = tau
            if rewrite is None:
                mujoco.mj_step(m, d, nstep)
            else:
                for _ in range(nstep):
                    rewrite(d)
                    mujoco.mj_step(m, d)
        best = min(best, time.perf_counter() - t0)
    return best, float(np.max(np.abs(d.qpos - plant.data.qpos)))
