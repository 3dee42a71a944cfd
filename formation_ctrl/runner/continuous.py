"""The law's own setting: continuous-time control on the ideal plant (eq. 5 of [Do2008]).

For a controller with a continuous-time face
(:class:`~formation_ctrl.controllers.base.ContinuousTime`; the paper's law: its state is
theta_hat, its derivative eq. 46): its team face is evaluated through the one exchange
inside the adaptive integrator's right-hand side
(:func:`formation_ctrl.plants.ideal.integrate_closed_loop`) on the exact states of the
robots in each one's sensing disc, and its state integrated with the plant's. The horizon
is integrated in one-second segments so that the recording grows as the run goes and an
interrupt is honoured at once; each segment starts from the exact end state of the
previous one. Every accepted step is shown to the recorder — which keeps
samples at the scenario's rate and the extrema in between (the ~1e8 N m torque peak of the
first milliseconds lasts far less than a sample period) — and so are the points of the
record grid that fall between steps, taken from the solver's dense output (accurate to
its tolerances; they are recorded, never fed back).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from formation_ctrl.plants.base import TeamState
from formation_ctrl.plants.ideal import (
    integrate_closed_loop,
    omega_from_varpi,
    team_params,
    varpi_from_omega,
)
from formation_ctrl.recording import Recorder
from formation_ctrl.runner.controllers import ControlledTeam, TeamTick, exact_observation
from formation_ctrl.runner.events import FaultMonitor, StopRunError
from formation_ctrl.runner.setup import observer
from formation_ctrl.scenario.resolve import ResolvedScenario
from formation_ctrl.world.footprint import footprint_contacts

SEGMENT_S = 1.0
"""Length of one integration segment [s]."""


def run_continuous(
    sc: ResolvedScenario,
    pose0: np.ndarray,
    rec: Recorder,
    monitor: FaultMonitor,
    flag: list[str],
    progress: Callable[[float], None] | None,
) -> tuple[float, int]:
    """Integrate the closed loop over the horizon; returns (t reached, steps recorded).

    Every accepted step goes through ``monitor`` like a sampled tick: a non-finite state or
    torque stops the run, safety-disc violations are logged when they start (and stop the
    run if ``faults.safety_violation`` says so), a signal interrupts it.
    """
    if (
        sc.sensing.position_sigma
        or sc.sensing.heading_sigma
        or sc.sensing.delay_ticks
        or sc.sensing.loss_probability
    ):
        from formation_ctrl.errors import ConfigError

        raise ConfigError(
            f"{sc.source}: sensing: noise, delay and loss need sampled control "
            "(plant.ideal.mode: sampled)"
        )
    params = team_params(sc)
    n, s = sc.n, sc.plant_settings
    r, b = sc.dims.team(n)
    obs = observer(sc)
    face = sc.controller.ref.load().team(sc.controller.robots, sc.controller.params)
    team = ControlledTeam(sc.controller, face)
    width = face.state().shape[1]

    def control(t: float, state: np.ndarray, x: np.ndarray) -> TeamTick:
        face.set_state(x)
        ref = sc.reference.sample(t)
        return team.tick(
            exact_observation(t, state[:, :3], state[:, 3:5], sc.offsets, sc.R_hi, ref)
        )

    def feedback(t: float, state: np.ndarray, aux: np.ndarray):
        monitor.signal(flag, t, samples)
        if not (np.isfinite(state).all() and np.isfinite(aux).all()):
            # a trial stage after a non-finite one: non-finite feedback, so that the solver
            # rejects the step and shrinks it (integrate_closed_loop), as it did before the
            # sensing of the observation refused non-finite positions
            return np.full((n, 2), np.nan), np.full(aux.shape, np.nan)
        tick = control(t, state, aux.reshape(n, width))
        return tick.tau, face.state_rate().ravel()

    def log(t: float, state: np.ndarray, x: np.ndarray) -> None:
        """Every accepted integrator step goes to the recorder, which keeps samples at the
        scenario's rate and the extrema (peak torque, min gap) of the steps in between."""
        with np.errstate(all="ignore"):
            tick = control(t, state, x)
        vel = state[:, 3:5]
        ts = TeamState(
            t=t,
            pose=state[:, :3],
            vel=vel,
            omega=omega_from_varpi(vel, r, b),
            body_vel=np.column_stack([vel[:, 0], np.zeros(n), vel[:, 1]]),
        )
        monitor.state(ts.pose, vel, t, samples)
        due = rec.due(t)
        hits = footprint_contacts(ts.pose, sc.hull, sc.world)
        series = obs.series(
            ts,
            tick,
            sc.reference.sample(t),
            0,
            with_lyapunov=due,
            gap_all=due,
            obstacle_contacts=len(hits),
        )
        rec.log_tick(t, series)
        monitor.gaps(series.distances, sc.R_lo, series.min_gap, t, samples)
        if sc.world.n_obstacles:
            monitor.obstacle_contacts(hits, t, samples)
        monitor.torque(tick.tau, t, samples, team.kind)

    vel0 = varpi_from_omega(sc.omega0, r, b)
    y = np.concatenate([pose0, vel0], axis=1)
    theta = np.array(face.state(), dtype=float)
    period = 1.0 / sc.record.rate
    samples, t = 0, 0.0
    log(t, y, theta)
    samples += 1
    n_seg = max(1, math.ceil(sc.horizon / SEGMENT_S - 1e-9))
    for k in range(n_seg):
        t1 = min(sc.horizon, (k + 1) * SEGMENT_S)
        res = integrate_closed_loop(
            params,
            y,
            feedback,
            (t, t1),
            aux0=theta.ravel(),
            method=s.method,
            rtol=s.rtol,
            atol=s.atol,
            max_step=np.inf if s.max_step is None else s.max_step,
            dense_output=True,
        )
        if res.t.size > 1:
            # the solver's own steps, and the record grid between them from its dense output
            reached = float(res.t[-1])
            first = math.floor(t / period + 1e-9) + 1
            grid = np.arange(first, math.floor(reached / period + 1e-9) + 1) * period
            times = np.union1d(res.t[1:], grid[(grid > t) & (grid < reached)])
            ys = res.dense(times)
            ys[np.searchsorted(times, res.t[1:])] = np.concatenate(
                [res.state[1:].reshape(res.t.size - 1, -1), res.aux[1:]], axis=1
            )  # the accepted steps exactly, not interpolated
            for tj, yj in zip(times, ys, strict=True):
                log(float(tj), yj[: n * 5].reshape(n, 5), yj[n * 5 :].reshape(n, width))
                samples += 1
        if res.t.size:
            t, y, theta = float(res.t[-1]), res.state[-1], res.aux[-1].reshape(n, width)
        if res.status < 0:
            raise StopRunError("stopped", f"integrator stopped: {res.message}", t, samples)
        if progress is not None:
            progress(t)
    return t, samples
