"""The law's own setting: continuous-time control on the ideal plant (eq. 5 of [Do2008]).

The controller is evaluated inside the adaptive integrator's right-hand side
(:func:`formation_ctrl.plants.ideal.integrate_closed_loop`), theta_hat integrated with the
state. The horizon is integrated in one-second segments so that the recording grows as
the run goes and an interrupt is honoured at once; each segment starts from the exact end
state of the previous one. Every accepted step is shown to the recorder — which keeps
samples at the scenario's rate and the extrema in between (the ~1e8 N m torque peak of the
first milliseconds lasts far less than a sample period) — and so are the points of the
record grid that fall between steps, taken from the solver's dense output (accurate to
its tolerances; they are recorded, never fed back).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from formation_ctrl.control.team import TeamLaw
from formation_ctrl.physical import adaptation_rate, limit_torque
from formation_ctrl.plants.base import TeamState
from formation_ctrl.plants.ideal import integrate_closed_loop, omega_from_varpi, varpi_from_omega
from formation_ctrl.recording import Recorder
from formation_ctrl.runner.controllers import TeamTick
from formation_ctrl.runner.events import FaultMonitor, StopRunError
from formation_ctrl.runner.observe import Observer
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
    from formation_ctrl.runner.run import _team_params, adaptation_options

    if sc.sensing.position_sigma or sc.sensing.heading_sigma or sc.sensing.delay_ticks or \
            sc.sensing.loss_probability:  # fmt: skip
        from formation_ctrl.errors import ConfigError

        raise ConfigError(f"{sc.source}: sensing: noise, delay and loss need sampled control "
                          "(plant.ideal.mode: sampled)")  # fmt: skip
    params = _team_params(sc)
    n, s = sc.n, sc.plant_settings
    r, b = sc.dims.team(n)
    options = adaptation_options(sc)
    observer = Observer(
        sc.params, sc.offsets, sc.R_lo, sc.gains, sc.dims, lyapunov=True, kernel=sc.kernel,
        world=sc.world,
    )

    law = TeamLaw(sc.gains, sc.dims, n, sc.kernel)

    def control(t: float, state: np.ndarray, theta_hat: np.ndarray) -> TeamTick:
        out = law(state[:, :3], state[:, 3:5], theta_hat, sc.offsets, sc.reference.sample(t))
        tau, saturated = limit_torque(out.tau, sc.torque_limit)
        rate = adaptation_rate(out.theta_hat_dot, theta_hat, saturated, options, None)
        return TeamTick(tau=tau, tau_requested=out.tau, saturated=saturated,
                        theta_hat=theta_hat, rate=rate, alpha_phi=out.alpha_phi,
                        alpha_v=out.alpha_v, alpha_w=out.alpha_w, phi_e=out.phi_e)  # fmt: skip

    def feedback(t: float, state: np.ndarray, aux: np.ndarray):
        monitor.signal(flag, t, samples)
        tick = control(t, state, aux.reshape(n, 8))
        return tick.tau, tick.rate.ravel()

    def log(t: float, state: np.ndarray, theta_hat: np.ndarray) -> None:
        """Every accepted integrator step goes to the recorder, which keeps samples at the
        scenario's rate and the extrema (peak torque, min gap) of the steps in between."""
        with np.errstate(all="ignore"):
            tick = control(t, state, theta_hat)
        vel = state[:, 3:5]
        ts = TeamState(t=t, pose=state[:, :3], vel=vel, omega=omega_from_varpi(vel, r, b),
                       body_vel=np.column_stack([vel[:, 0], np.zeros(n), vel[:, 1]]))  # fmt: skip
        monitor.state(ts.pose, vel, t, samples)
        due = rec.due(t)
        hits = footprint_contacts(ts.pose, sc.hull, sc.world)
        series = observer.series(ts, tick, sc.reference.sample(t), 0, with_lyapunov=due,
                                 gap_all=due, obstacle_contacts=len(hits))  # fmt: skip
        rec.log_tick(t, series)
        monitor.gaps(series.distances, sc.R_lo, series.min_gap, t, samples)
        if sc.world.n_obstacles:
            monitor.obstacle_contacts(hits, t, samples)
        monitor.torque(tick.tau, t, samples)

    vel0 = varpi_from_omega(sc.omega0, r, b)
    y = np.concatenate([pose0, vel0], axis=1)
    theta = np.array(sc.theta_hat0, dtype=float)
    period = 1.0 / sc.record.rate
    samples, t = 0, 0.0
    log(t, y, theta)
    samples += 1
    n_seg = max(1, math.ceil(sc.horizon / SEGMENT_S - 1e-9))
    for k in range(n_seg):
        t1 = min(sc.horizon, (k + 1) * SEGMENT_S)
        res = integrate_closed_loop(
            params, y, feedback, (t, t1), aux0=theta.ravel(), method=s.method, rtol=s.rtol,
            atol=s.atol, max_step=np.inf if s.max_step is None else s.max_step,
            dense_output=True,
        )  # fmt: skip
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
                log(float(tj), yj[: n * 5].reshape(n, 5), yj[n * 5 :].reshape(n, 8))
                samples += 1
        if res.t.size:
            t, y, theta = float(res.t[-1]), res.state[-1], res.aux[-1].reshape(n, 8)
        if res.status < 0:
            raise StopRunError("stopped", f"integrator stopped: {res.message}", t, samples)
        if progress is not None:
            progress(t)
    return t, samples
