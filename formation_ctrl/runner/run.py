"""One run of a scenario: plant, sensing, controllers, recording — the control tick of
docs/architecture.md, and how a run ends.

A run ends ``completed`` (horizon reached), ``stopped`` (a fault whose policy is ``stop``:
non-finite state or torque, a MuJoCo instability warning or a reset of MuJoCo's data, a
controller process that died or hung, a safety violation or contact when asked to stop
on them), ``interrupted``
(SIGINT / SIGTERM / SIGHUP) or ``failed`` (an unexpected error inside the run). In every case the
recording is closed — complete and valid up to the last tick — with the reason logged as
an event, and only then renamed to its final name. The events of a run and what the
scenario's ``faults`` policy does on each: :mod:`formation_ctrl.runner.events`.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from formation_ctrl import __version__
from formation_ctrl.control.compiled.curves import compiled_reference
from formation_ctrl.controllers.base import ControllerError
from formation_ctrl.deviations import AdaptationOptions, Deviations, compose
from formation_ctrl.errors import FormationCtrlError
from formation_ctrl.nodes import ControllerProcessError
from formation_ctrl.plants.base import Plant
from formation_ctrl.recording import Recorder
from formation_ctrl.runner.continuous import run_continuous
from formation_ctrl.runner.controllers import ControlledTeam, build_team, team_observation
from formation_ctrl.runner.events import FaultMonitor, StopRunError
from formation_ctrl.runner.fast_loop import fast_loop
from formation_ctrl.runner.obstacles import ObstacleSensing
from formation_ctrl.runner.safety import TeamSafetyFilter, filtered_tick
from formation_ctrl.runner.setup import checked_plant, observer
from formation_ctrl.runner.start import with_initial_state
from formation_ctrl.scenario.resolve import ResolvedScenario, adaptation_options
from formation_ctrl.sensing import Channel, SensingOptions, who_hears
from formation_ctrl.signals import noted

EXIT_CODES = {"completed": 0, "stopped": 1, "failed": 1, "interrupted": 130}
"""Process exit code of ``formation-ctrl run`` for each way a run ends."""


@dataclass(frozen=True)
class RunOutcome:
    """How a run ended: ``status`` (see the module docstring), ``reason`` (one line, None
    when completed), simulated time reached ``t_end`` [s], control ``ticks``, ``wall_s``,
    the recording's ``path`` and the fault episodes ``counts`` (see
    :class:`~formation_ctrl.runner.events.FaultMonitor`)."""

    status: str
    reason: str | None
    t_end: float
    ticks: int
    wall_s: float
    path: Path
    counts: dict[str, int] = field(default_factory=dict)

    @property
    def exit_code(self) -> int:
        return EXIT_CODES[self.status]


@dataclass
class _Progress:
    """Where a run is: simulated time ``t`` [s] and control ``ticks`` done (for the
    outcome of a run that ends by an unexpected error)."""

    t: float = 0.0
    ticks: int = 0


def check_runnable(sc: ResolvedScenario) -> None:
    """Raise :class:`ConfigError` if the run of ``sc`` would be refused before it starts
    (its plant cannot be built); what ``formation-ctrl run --check`` adds to loading."""
    checked_plant(*with_initial_state(sc))


def world_note(sc: ResolvedScenario) -> str | None:
    """The line a run with obstacles prints and records: the paper's law does not sense
    them (docs/worlds.md); None without obstacles."""
    k = sc.world.n_obstacles
    if k == 0:
        return None
    note = (
        f"the world has {k} obstacle{'s' * (k != 1)}; the controller (the law of "
        "[Do2008]) does not sense them: it avoids robots, not obstacles"
    )
    if sc.safety_filter is not None:
        note += "; the safety filter keeps each safety disc off the obstacles its robot senses"
    return note


def world_bounds(sc: ResolvedScenario, samples: int = 400) -> tuple[np.ndarray, np.ndarray]:
    """The (min, max) corners [m] of where the team of ``sc`` is meant to go: the
    reference's path over the horizon plus the formation's offsets (eq. 8: q_id = q_od +
    l_i), for the viewer's whole-world top view."""
    path = np.array([sc.reference.sample(t).q_od for t in np.linspace(0.0, sc.horizon, samples)])
    low = path.min(axis=0) + sc.offsets.min(axis=0)
    high = path.max(axis=0) + sc.offsets.max(axis=0)
    return low, high


def _deviations(sc: ResolvedScenario) -> Deviations:
    """The deviations of the run in their order: the torque limit, and for the paper's law
    the update options (other controllers have no theta_hat to adapt)."""
    options = adaptation_options(sc.adaptation) if sc.paper_law else AdaptationOptions()
    return compose(sc.torque_limit, options)


def _recorder(
    sc: ResolvedScenario,
    path: Path,
    force: bool,
    live_url: str | None,
    flush_every_s: float | None = None,
) -> Recorder:
    return Recorder(
        path,
        force=force,
        flush_every_s=flush_every_s,
        scenario_name=sc.name,
        scenario_text=sc.text,
        version=__version__,
        plant=sc.plant,
        names=list(sc.names),
        R_lo=sc.R_lo,
        R_hi=sc.R_hi,
        offsets=sc.offsets,
        rate_hz=sc.record.rate,
        trail_length_s=sc.record.trail_length,
        live_url=live_url,
        extent=world_bounds(sc),
        extra_static={
            "seed": str(sc.seed),
            "horizon": str(sc.horizon),
            "control_dt": str(sc.control_dt),
            "torque_limit": str(sc.torque_limit),
            "adaptation": sc.adaptation.model_dump_json(),
            "deviations": ",".join(_deviations(sc).names),
            "sensing": sc.sensing.model_dump_json(),
            "safety_filter": (
                "" if sc.safety_filter is None else sc.safety_filter.model_dump_json()
            ),
        },
        world=sc.world,
    )


def run_scenario(
    sc: ResolvedScenario,
    out: Path,
    *,
    processes: bool = False,
    per_robot: bool = False,
    progress: Callable[[float], None] | None = None,
    process_timeout: float = 5.0,
    live_url: str | None = None,
    force: bool = False,
    flush_every_s: float | None = None,
) -> RunOutcome:
    """Run ``sc`` and record it to ``out`` (.rrd). Never raises for a run that went wrong
    once started: the outcome says how it ended and the recording holds it. Raises
    :class:`ConfigError` before anything is written when the plant cannot be built from
    the scenario (see :func:`check_runnable`).

    ``processes``: one OS process per robot; ``per_robot``: per-robot controller objects
    in this process (the same path as ``processes`` without the transport; for tests).
    ``progress(t)`` is called with the simulated time after every control tick of the
    Python loop and, in a run of compiled ticks (:mod:`formation_ctrl.runner.fast_loop`),
    at each recorded sample and after the run (at least once per recording period). ``live_url``:
    also stream the recording to the Rerun viewer there (formation_ctrl.recording.live).
    ``force``: replace an existing file at ``out`` (else the recording is refused when it is
    published, :mod:`formation_ctrl.safe_write`). ``flush_every_s``: the recorder's flush
    period [simulated s] (None: its default, :class:`~formation_ctrl.recording.Recorder`);
    the recorded series are the same whatever it is (the viewer's trails are logged at
    each flush; a recording flushed more than once is compacted when it is closed).
    """
    start = time.perf_counter()
    sc, pose0 = with_initial_state(sc)
    plant = checked_plant(sc, pose0)  # it may refuse the scenario: before anything is written
    where = _Progress()
    with noted(interrupt=False) as flag:  # before the recording exists: no signal loses it
        rec = _recorder(sc, out, force, live_url, flush_every_s)
        monitor = FaultMonitor(
            sc.faults, rec, sc.names, sc.world.names, filtered=sc.safety_filter is not None
        )
        note = world_note(sc)
        if note is not None:
            rec.log_event(0.0, "note", note)
        try:
            if sc.control_dt is None:
                where.t, where.ticks = run_continuous(sc, pose0, rec, monitor, flag, progress)
            else:
                _run_sampled(
                    sc,
                    plant,
                    rec,
                    monitor,
                    flag,
                    where,
                    progress,
                    processes,
                    per_robot,
                    process_timeout,
                )
            status, reason = "completed", None
        except StopRunError as stop:
            status, reason = stop.status, stop.reason
            where.t, where.ticks = stop.t, stop.ticks
        except FormationCtrlError as err:
            status, reason = "failed", str(err)
        except Exception as err:
            status, reason = "failed", f"{type(err).__name__}: {err}"
        if reason is not None:
            reason = " ".join(reason.split())  # one line, whatever raised it
            rec.log_event(where.t, "stop", reason)
        rec.log_event(where.t, "counts", monitor.summary())
        rec.close(status=status, reason=reason)
    return RunOutcome(
        status,
        reason,
        where.t,
        where.ticks,
        time.perf_counter() - start,
        Path(out),
        dict(monitor.counts),
    )


def _run_sampled(
    sc: ResolvedScenario,
    plant: Plant,
    rec: Recorder,
    monitor: FaultMonitor,
    flag: list[str],
    where: _Progress,
    progress: Callable[[float], None] | None,
    processes: bool,
    per_robot: bool,
    process_timeout: float,
) -> None:
    """The control tick of architecture.md, ``horizon / control_dt`` times; every check of
    :class:`FaultMonitor` at the tick its event happens; ``where`` follows the run. The
    ticks of an eligible run are compiled, up to ten recorded samples at a time
    (:func:`~formation_ctrl.runner.fast_loop.fast_loop`), the same ticks bit for bit; the
    reference is sampled by its compiled sampler when it has one
    (:func:`~formation_ctrl.control.compiled.curves.compiled_reference`), on both paths."""
    dt = float(sc.control_dt)
    with _process_faults(0.0, 0):
        velocity = sc.safety_filter is not None and sc.safety_filter.level == "velocity"
        built = build_team(
            sc.controller,
            processes=processes,
            per_robot=per_robot,
            timeout=process_timeout,
            velocity=velocity,
        )
        team = ControlledTeam(sc.controller, built)
    s = sc.sensing
    channel = Channel(
        SensingOptions(
            position_noise_sigma=s.position_sigma,
            heading_noise_sigma=s.heading_sigma,
            delay_ticks=s.delay_ticks,
            loss_probability=s.loss_probability,
            seed=sc.seed,
        )
    )
    obs = observer(sc, R_hi=sc.R_hi)
    sensing = ObstacleSensing(sc.world, sc.R_hi, s.position_sigma, sc.seed)
    safety = None
    if sc.safety_filter is not None:
        safety = TeamSafetyFilter(sc.safety_filter, sc.controller.robots, sc.torque_limit)
    n_ticks = max(1, round(sc.horizon / dt))
    report = None  # of the period that ended at this tick
    reference = compiled_reference(sc.reference)  # the one sampler of every tick of the run
    fast = fast_loop(sc, plant, team, channel, obs, processes, per_robot, reference)
    tick = 0
    try:
        while tick <= n_ticks:
            state = plant.read()
            if report is not None:  # first: what follows an unstable step is not recorded
                t_due = where.t + dt  # MuJoCo resets its data (time 0) on some warnings
                monitor.warnings(report.warnings, t_due, tick, abs(state.t - t_due) > 1e-6 * dt)
            where.t, where.ticks = state.t, tick
            monitor.signal(flag, state.t, tick)
            monitor.state(state.pose, state.vel, state.t, tick)
            ref = reference.sample(state.t)
            in_range = who_hears(state.pose[:, :2], sc.R_hi)
            heard = channel.transmit(tick, in_range, state.pose, state.vel, sc.offsets)
            sensed = sensing.sense(tick, state.pose[:, :2])
            seen = team_observation(state.t, heard, state.pose, state.vel, ref, sensed)
            filtered = None
            if safety is None:
                with np.errstate(all="ignore"):
                    ctl = team.tick(seen)
            else:
                try:
                    with np.errstate(all="ignore"):
                        ctl, filtered = filtered_tick(team, safety, seen)
                except ValueError as err:  # the solver failed on the fallback QP too
                    raise StopRunError("stopped", f"safety filter: {err}", state.t, tick) from None
                monitor.filter_infeasible(filtered.infeasible, state.t, tick, safety.fallback)
            contacts = np.zeros((0, 2), dtype=int) if report is None else report.contacts
            hits = np.zeros((0, 2), dtype=int) if report is None else report.obstacle_contacts
            due = rec.due(state.t) or tick == n_ticks  # this tick will be recorded
            series = obs.series(
                state,
                ctl,
                ref,
                int(contacts.shape[0]),
                with_lyapunov=due,
                gap_all=due,
                in_range=in_range,
                obstacle_contacts=len(hits),
                safety=None if filtered is None else filtered.series(),
            )
            rec.log_tick(state.t, series)
            monitor.contacts(contacts, state.t, tick)
            if sc.world.n_obstacles:
                monitor.obstacle_contacts(hits, state.t, tick)
            monitor.gaps(series.distances, sc.R_lo, series.min_gap, state.t, tick)
            monitor.torque(ctl.tau, state.t, tick, team.kind)  # after: (22) can be infinite
            if tick == n_ticks:
                break
            plant.apply(ctl.tau)
            report = plant.advance(dt)
            if progress is not None:  # every tick: the caller decides what to show
                progress(plant.t)
            tick += 1
            resumed = (
                None if fast is None else fast.run(tick, n_ticks, report, monitor, rec, progress)
            )
            if resumed is not None:  # compiled ticks up to the next one Python must run
                tick, where.t, report = resumed
                where.ticks = tick - 1
    except ControllerProcessError as err:  # from team.tick: stop at this tick
        raise _process_stop(err, where.t, where.ticks) from None
    except ControllerError as err:
        raise StopRunError("stopped", f"controller: {err}", where.t, where.ticks) from None
    finally:
        team.close()


@contextmanager
def _process_faults(t: float, tick: int) -> Iterator[None]:
    """A controller process that died, hung or raised stops the run at this tick
    (``faults.process_death`` is always ``stop``)."""
    try:
        yield
    except ControllerProcessError as err:
        raise _process_stop(err, t, tick) from None


def _process_stop(err: ControllerProcessError, t: float, tick: int) -> StopRunError:
    """The stop of a run whose controller process failed at ``t``, ``tick``."""
    return StopRunError("stopped", f"controller process: {err}", t, tick)
