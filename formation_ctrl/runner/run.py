"""One run of a scenario: plant, sensing, controllers, recording — the control tick of
../shared/design/architecture.md, and how a run ends.

A run ends ``completed`` (horizon reached), ``stopped`` (a fault whose policy is ``stop``:
non-finite state or torque, a MuJoCo instability warning, a controller process that died
or hung, a safety violation or contact when asked to stop on them), ``interrupted``
(SIGINT / SIGTERM) or ``failed`` (an unexpected error inside the run). In every case the
recording is closed — complete and valid up to the last tick — with the reason logged as
an event, and only then renamed to its final name.
"""

from __future__ import annotations

import math
import signal
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from formation_ctrl import __version__
from formation_ctrl.errors import ConfigError, FormationCtrlError
from formation_ctrl.nodes import ControllerProcessError
from formation_ctrl.physical import AdaptationOptions
from formation_ctrl.plants.base import TeamState
from formation_ctrl.recording import Recorder
from formation_ctrl.runner.controllers import HostedTeam, TeamSetup, VectorisedTeam
from formation_ctrl.runner.observe import Observer
from formation_ctrl.runner.start import with_initial_state
from formation_ctrl.scenario.resolve import ResolvedScenario
from formation_ctrl.sensing import Channel, SensingOptions, neighbours

EXIT_CODES = {"completed": 0, "stopped": 1, "failed": 1, "interrupted": 130}
"""Process exit code of ``formation-ctrl run`` for each way a run ends."""


@dataclass(frozen=True)
class RunOutcome:
    """How a run ended: ``status`` (see the module docstring), ``reason`` (one line, None
    when completed), simulated time reached ``t_end`` [s], control ``ticks``, ``wall_s``."""

    status: str
    reason: str | None
    t_end: float
    ticks: int
    wall_s: float
    path: Path

    @property
    def exit_code(self) -> int:
        return EXIT_CODES[self.status]


class _StopRunError(Exception):
    """Ends a run from inside its loop (or inside the integrator's right-hand side)."""

    def __init__(self, status: str, reason: str) -> None:
        super().__init__(reason)
        self.status = status
        self.reason = reason


@contextmanager
def _signals_to_flag() -> Iterator[list[str]]:
    """SIGINT and SIGTERM set a flag the loop checks every tick (main thread only)."""
    flag: list[str] = []
    if threading.current_thread() is not threading.main_thread():
        yield flag
        return

    def handler(signum: int, _frame: object) -> None:
        flag.append(signal.Signals(signum).name)

    previous = {s: signal.signal(s, handler) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield flag
    finally:
        for s, h in previous.items():
            signal.signal(s, h)


def adaptation_options(sc: ResolvedScenario) -> AdaptationOptions:
    """The scenario's adaptation settings as :class:`AdaptationOptions`."""
    a = sc.adaptation
    pr = a.projection
    return AdaptationOptions(
        enabled=a.enabled,
        freeze_while_saturated=a.freeze_while_saturated,
        lower=None if pr is None else np.array(pr.lower, dtype=float),
        upper=None if pr is None else np.array(pr.upper, dtype=float),
    )


def _make_plant(sc: ResolvedScenario, pose0: np.ndarray):
    if sc.plant == "mujoco":
        from formation_ctrl.plants.mujoco import MujocoPlant

        if len(set(sc.model_paths)) != 1:
            raise ConfigError(f"{sc.source}: team.model: one model for the whole team on MuJoCo")
        return MujocoPlant(
            pose0, omega0=sc.omega0, model_path=sc.model_paths[0],
            timestep=sc.plant_settings.timestep, torque_limit=math.inf,
        )  # fmt: skip
    from formation_ctrl.plants.ideal import IdealPlant

    return IdealPlant(_team_params(sc), pose0, omega0=sc.omega0, substep=sc.plant_settings.substep)


def _team_params(sc: ResolvedScenario):
    if len(set(sc.params)) == 1:
        return sc.params[0]
    raise ConfigError(f"{sc.source}: team.model: the ideal plant needs one model for the team")


def _recorder(sc: ResolvedScenario, tmp_path: Path) -> Recorder:
    return Recorder(
        tmp_path, scenario_name=sc.name, scenario_text=sc.text, version=__version__,
        plant=sc.plant, names=list(sc.names), R_lo=sc.R_lo, R_hi=sc.R_hi, offsets=sc.offsets,
        rate_hz=sc.record.rate,
        extra_static={"seed": str(sc.seed), "horizon": str(sc.horizon),
                      "control_dt": str(sc.control_dt), "torque_limit": str(sc.torque_limit),
                      "adaptation": sc.adaptation.model_dump_json(),
                      "sensing": sc.sensing.model_dump_json()},
    )  # fmt: skip


def run_scenario(
    sc: ResolvedScenario,
    out: Path,
    *,
    processes: bool = False,
    per_robot: bool = False,
    progress: Callable[[float], None] | None = None,
    process_timeout: float = 5.0,
) -> RunOutcome:
    """Run ``sc`` and record it to ``out`` (.rrd). Never raises for a run that went wrong
    once started: the outcome says how it ended and the recording holds it.

    ``processes``: one OS process per robot; ``per_robot``: per-robot controller objects
    in this process (the same path as ``processes`` without the transport; for tests).
    ``progress(t)`` is called now and then with the simulated time.
    """
    start = time.perf_counter()
    sc, pose0 = with_initial_state(sc)
    rec = _recorder(sc, out)
    ticks, t = 0, 0.0
    try:
        with _signals_to_flag() as flag:
            if sc.control_dt is None:
                from formation_ctrl.runner.continuous import run_continuous

                t, ticks = run_continuous(sc, pose0, rec, flag, progress)
            else:
                t, ticks = _run_sampled(sc, pose0, rec, flag, progress, processes, per_robot,
                                        process_timeout)  # fmt: skip
        status, reason = "completed", None
    except _StopRunError as stop:
        status, reason = stop.status, stop.reason
        t, ticks = getattr(stop, "t", t), getattr(stop, "ticks", ticks)
    except ControllerProcessError as err:
        status, reason = "stopped", f"controller process: {err}"
    except FormationCtrlError as err:
        status, reason = "failed", str(err)
    except Exception as err:
        status, reason = "failed", f"{type(err).__name__}: {err}"
    if reason is not None:
        rec.log_event(t, "stop", reason)
    rec.close(status=status, reason=reason)
    return RunOutcome(status, reason, t, ticks, time.perf_counter() - start, Path(out))


def _policy_stop(sc: ResolvedScenario, event: str) -> bool:
    return getattr(sc.faults, event) == "stop"


def _run_sampled(
    sc: ResolvedScenario,
    pose0: np.ndarray,
    rec: Recorder,
    flag: list[str],
    progress: Callable[[float], None] | None,
    processes: bool,
    per_robot: bool,
    process_timeout: float,
) -> tuple[float, int]:
    dt = float(sc.control_dt)
    plant = _make_plant(sc, pose0)
    setup = TeamSetup(
        offsets=sc.offsets, dims=sc.dims, gains=sc.gains, theta_hat0=sc.theta_hat0,
        torque_limit=sc.torque_limit, adaptation=adaptation_options(sc), control_dt=dt,
        names=sc.names,
    )  # fmt: skip
    team = (
        HostedTeam(setup, processes=processes, timeout=process_timeout)
        if (processes or per_robot)
        else VectorisedTeam(setup)
    )
    s = sc.sensing
    channel = Channel(SensingOptions(
        position_noise_sigma=s.position_sigma, heading_noise_sigma=s.heading_sigma,
        delay_ticks=s.delay_ticks, loss_probability=s.loss_probability, seed=sc.seed,
    ))  # fmt: skip
    observer = Observer(sc.params, sc.offsets, sc.R_lo, sc.gains, sc.dims, lyapunov=True)
    n_ticks = max(1, round(sc.horizon / dt))
    contacts = 0
    state: TeamState = plant.read()
    tick = 0
    try:
        for tick in range(n_ticks + 1):
            state = plant.read()
            if flag:
                raise _stop_at("interrupted", f"received {flag[0]}", state.t, tick)
            if not (np.all(np.isfinite(state.pose)) and np.all(np.isfinite(state.vel))):
                bad = _bad_robots(sc, state.pose, state.vel)
                raise _stop_at("stopped", f"non-finite state at t = {state.t:.6g} s ({bad})",
                               state.t, tick)  # fmt: skip
            ref = sc.reference.sample(state.t)
            heard = channel.transmit(tick, neighbours(state.pose[:, :2], sc.R_hi),
                                     state.pose, state.vel, sc.offsets)  # fmt: skip
            with np.errstate(all="ignore"):
                ctl = team.tick(heard, state.pose, state.vel, ref)
            series = observer.series(state, ctl, ref, contacts,
                                     with_lyapunov=rec.due(state.t) or tick == n_ticks)  # fmt: skip
            rec.log_tick(state.t, series)
            _check_events(sc, rec, state.t, tick, series, ctl.tau)
            if tick == n_ticks:
                break
            plant.apply(ctl.tau)
            report = plant.advance(dt)
            team.advance(dt)
            contacts = int(report.contacts.shape[0])
            if report.warnings:
                text = f"MuJoCo warning {', '.join(report.warnings)} at t = {plant.t:.6g} s"
                rec.log_event(plant.t, "warning", text)
                if _policy_stop(sc, "instability"):
                    raise _stop_at("stopped", text, plant.t, tick + 1)
            if progress is not None and tick % 250 == 0:
                progress(plant.t)
    finally:
        team.close()
    return state.t, tick


def _check_events(sc, rec, t, tick, series, tau) -> None:
    if not np.all(np.isfinite(tau)):
        raise _stop_at("stopped", f"non-finite torque at t = {t:.6g} s "
                       f"({_bad_robots(sc, tau)})", t, tick)  # fmt: skip
    if series.safety_violations:
        rec.log_event(t, "warning", f"{series.safety_violations} safety-disc violation(s), "
                      f"min gap {series.min_gap:.4g} m at t = {t:.6g} s")  # fmt: skip
        if _policy_stop(sc, "safety_violation"):
            raise _stop_at("stopped", f"safety-disc violation at t = {t:.6g} s", t, tick)
    if series.contacts:
        rec.log_event(t, "warning", f"{series.contacts} robot-robot contact(s) at t = {t:.6g} s")
        if _policy_stop(sc, "contact"):
            raise _stop_at("stopped", f"robot-robot contact at t = {t:.6g} s", t, tick)


def _bad_robots(sc: ResolvedScenario, *arrays: np.ndarray) -> str:
    bad = np.zeros(sc.n, dtype=bool)
    for a in arrays:
        bad |= ~np.all(np.isfinite(a.reshape(sc.n, -1)), axis=1)
    names = [sc.names[i] for i in np.flatnonzero(bad)]
    return ", ".join(names[:5]) + (f" and {len(names) - 5} more" if len(names) > 5 else "")


def _stop_at(status: str, reason: str, t: float, ticks: int) -> _StopRunError:
    stop = _StopRunError(status, reason)
    stop.t, stop.ticks = t, ticks
    return stop
