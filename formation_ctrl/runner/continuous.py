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
from dataclasses import dataclass

import numpy as np

from formation_ctrl.controllers.base import ContinuousTime
from formation_ctrl.plants.base import TeamState
from formation_ctrl.plants.ideal import (
    STATE_DIM,
    integrate_closed_loop,
    nonfinite_message,
    omega_from_varpi,
    team_dynamics,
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
    n = sc.n
    r, b = sc.dims.team(n)
    obs = observer(sc)
    face = sc.controller.ref.load().team(sc.controller.robots, sc.controller.params)
    team = ControlledTeam(sc.controller, face)
    width = face.state().shape[1]

    control = team_control(sc, face, team)

    def feedback(t: float, state: np.ndarray, aux: np.ndarray):
        monitor.signal(flag, t, samples)
        return team_feedback(control, face, t, state, aux)

    def log(t: float, ts: TeamState, x: np.ndarray, tick: TeamTick | None, finite: bool) -> None:
        """Every accepted integrator step goes to the recorder, which keeps samples at the
        scenario's rate and the extrema (peak torque, min gap) of the steps in between;
        ``tick`` the control there if the integrator observed it, else evaluated here;
        ``finite``: the state is known to be finite."""
        if tick is None:
            with np.errstate(all="ignore"):
                tick = control(t, np.concatenate([ts.pose, ts.vel], axis=1), x)
        if not finite:
            monitor.state(ts.pose, ts.vel, t, samples)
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
    theta = np.array(face.state(), dtype=float)
    integrate = segment_integrator(sc, face, feedback)
    period = 1.0 / sc.record.rate
    samples, t = 0, 0.0
    state0 = np.concatenate([pose0, vel0], axis=1)
    log(t, team_states([t], state0[None], r, b)[0], theta, None, False)
    samples += 1
    y = np.concatenate([state0.ravel(), theta.ravel()])  # [state, x] flat
    n_seg = max(1, math.ceil(sc.horizon / SEGMENT_S - 1e-9))
    for k in range(n_seg):
        t1 = min(sc.horizon, (k + 1) * SEGMENT_S)
        first = math.floor(t / period + 1e-9) + 1
        grid = np.arange(first, math.floor(t1 / period + 1e-9) + 1) * period
        seg = integrate(t, t1, y, grid[grid > t])
        states = seg.ys[:, : n * STATE_DIM].reshape(-1, n, STATE_DIM)
        finite = bool(np.isfinite(states).all())  # else the monitor names the first
        for m, ts in enumerate(team_states(seg.times, states, r, b)):
            tick = None if seg.ticks is None else seg.ticks(m)
            log(ts.t, ts, seg.ys[m, n * STATE_DIM :].reshape(n, width), tick, finite)
            samples += 1
        t, y = seg.t_end, seg.y_end
        if seg.status < 0:
            raise StopRunError("stopped", f"integrator stopped: {seg.message}", t, samples)
        monitor.signal(flag, t, samples)
        if progress is not None:
            progress(t)
    return t, samples


def team_states(
    times: np.ndarray, states: np.ndarray, r: np.ndarray, b: np.ndarray
) -> list[TeamState]:
    """The plant's reading at each of ``times`` (T,) from the states (T, N, 5): pose,
    [v, w], wheel speeds by eq. (4), body velocity [v, 0, w] (no slip), computed for the
    T points at once."""
    vel = states[..., 3:5]
    omega = omega_from_varpi(vel, r, b)
    body_vel = np.stack([vel[..., 0], np.zeros(vel.shape[:-1]), vel[..., 1]], axis=-1)
    return [
        TeamState(
            t=float(t), pose=states[m, :, :3], vel=vel[m], omega=omega[m], body_vel=body_vel[m]
        )
        for m, t in enumerate(times)
    ]


def team_control(
    sc: ResolvedScenario, face: ContinuousTime, team: ControlledTeam
) -> Callable[[float, np.ndarray, np.ndarray], TeamTick]:
    """``control(t, state (N, 5), x (N, s))``: the team's tick on the exact states of the
    robots in each one's sensing disc, the face's state set to ``x`` first."""

    def control(t: float, state: np.ndarray, x: np.ndarray) -> TeamTick:
        face.set_state(x)
        ref = sc.reference.sample(t)
        return team.tick(
            exact_observation(t, state[:, :3], state[:, 3:5], sc.offsets, sc.R_hi, ref)
        )

    return control


def team_feedback(
    control: Callable, face: ContinuousTime, t: float, state: np.ndarray, aux: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The feedback of :func:`formation_ctrl.plants.ideal.integrate_closed_loop`:
    ``(tau, aux_dot)`` of ``control`` (:func:`team_control`) at ``aux`` (the face's state,
    flat)."""
    n = state.shape[0]
    if not (np.isfinite(state).all() and np.isfinite(aux).all()):
        # a trial stage after a non-finite one: non-finite feedback, so that the solver
        # rejects the step and shrinks it (integrate_closed_loop), as it did before the
        # sensing of the observation refused non-finite positions
        return np.full((n, 2), np.nan), np.full(aux.shape, np.nan)
    tick = control(t, state, aux.reshape(n, -1))
    return tick.tau, face.state_rate().ravel()


@dataclass(frozen=True)
class Segment:
    """One integrated segment of the closed loop, ``y = [state.ravel(), x.ravel()]``:
    ``times`` its accepted steps and the requested record times between them, sorted,
    ``ys`` (T, n_y) there (the steps exact, the record times from the dense output);
    ``t_end``, ``y_end`` the last accepted step; ``status`` < 0 if the integrator stopped
    before the segment's end (``message`` says why); ``nfev`` evaluations."""

    times: np.ndarray
    ys: np.ndarray
    t_end: float
    y_end: np.ndarray
    status: int
    message: str
    nfev: int
    ticks: Callable[[int], TeamTick] | None = None
    """The control at ``times[m]`` as the integrator observed it (None: not observed)."""


SegmentIntegrator = Callable[[float, float, np.ndarray, np.ndarray], Segment]
"""``integrate(t0, t1, y0, grid)``: one :class:`Segment` from ``(t0, y0)`` to ``t1`` with
the record times ``grid`` (sorted, all > t0) inside it."""


def segment_integrator(
    sc: ResolvedScenario, face: ContinuousTime, feedback: Callable, compiled: bool = True
) -> SegmentIntegrator:
    """How the run integrates a segment: the face's compiled closed loop
    (:meth:`~formation_ctrl.controllers.base.ContinuousTime.compiled_closed_loop`) with the
    compiled DOP853, where the face offers one, the scenario asks for DOP853 and
    ``compiled``; else scipy's ``solve_ivp`` around ``feedback(t, state, aux) -> (tau,
    aux_dot)`` (:func:`team_feedback`), the reference the compiled path is tested against."""
    s, n = sc.plant_settings, sc.n
    params = team_params(sc)
    max_step = np.inf if s.max_step is None else s.max_step
    system = None
    if compiled and s.method == "DOP853":
        system = face.compiled_closed_loop(sc.reference, team_dynamics(params, n))

    def fast(t0: float, t1: float, y0: np.ndarray, grid: np.ndarray) -> Segment:
        res = system.integrate((t0, t1), y0, s.rtol, s.atol, max_step, grid)
        message = res.message
        if res.status < 0 and res.t_nonfinite is not None:
            message = nonfinite_message(res.t_nonfinite, float(res.t[-1]))
        times = np.concatenate([res.t[1:], grid[res.dense_index]])
        ys = np.concatenate([res.y[1:], res.y_dense])
        order = np.argsort(times, kind="stable")
        times, ys = times[order], ys[order]
        ticks = None
        if system.observe is not None:
            tau, series = system.observe(times, ys)
            unsaturated = np.zeros(n, dtype=bool)

            def ticks(m: int) -> TeamTick:
                return TeamTick(
                    tau=tau[m],
                    tau_requested=tau[m],
                    saturated=unsaturated,
                    series={k: v[m] for k, v in series.items()},
                )

        return Segment(times, ys, float(res.t[-1]), res.y[-1], res.status, message, res.nfev, ticks)

    def python(t0: float, t1: float, y0: np.ndarray, grid: np.ndarray) -> Segment:
        m = n * STATE_DIM
        res = integrate_closed_loop(
            params,
            y0[:m].reshape(n, STATE_DIM),
            feedback,
            (t0, t1),
            aux0=y0[m:],
            method=s.method,
            rtol=s.rtol,
            atol=s.atol,
            max_step=max_step,
            dense_output=True,
        )
        flat = np.concatenate([res.state.reshape(res.t.size, -1), res.aux], axis=1)
        if res.t.size > 1:
            # the solver's own steps, and the record grid between them from its dense output
            reached = float(res.t[-1])
            times = np.union1d(res.t[1:], grid[grid < reached])
            ys = res.dense(times)
            ys[np.searchsorted(times, res.t[1:])] = flat[1:]  # the steps exactly
        else:
            times, ys = res.t[1:], flat[1:]
        t_end, y_end = (float(res.t[-1]), flat[-1]) if res.t.size else (t0, y0)
        return Segment(times, ys, t_end, y_end, res.status, res.message, res.nfev)

    return python if system is None else fast
