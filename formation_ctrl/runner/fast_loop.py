"""The fast path of a sampled run: the ticks of up to :data:`SEGMENT_SAMPLES` recorded
samples and those between them as one compiled call
(:func:`formation_ctrl.runner.fast_tick.segment`), with Python only to record what that
call kept and at events (docs/performance.md, "The compiled tick").

:func:`fast_loop` decides from the resolved scenario and the run's collaborators whether
a run may take it — in process, the paper's law (``do2008``) with ``backend: compiled``
as the team face, the plant ``mujoco`` or ``mujoco_planar``, exact sensing (no noise,
delay or loss), no obstacles, no safety filter, at least two robots — and gives None
otherwise: the run takes the Python tick of :func:`formation_ctrl.runner.run._run_sampled`
unchanged. A segment starts only after a Python tick with no episode going on
(:attr:`FaultMonitor.quiet`) and no contact or warning in its period, and ends before the
(``SEGMENT_SAMPLES`` + 1)-th recorded tick, the last tick, or any tick that may hold an
event; the Python tick then runs that tick as always. The samples inside a segment are
recorded from the arrays it kept (the state, torques, the law's series, and for the
Lyapunov function (44) the law's errors on ``|q_ij| < b_ij``) by the observer and
:meth:`Recorder.log_tick`, in tick order with the window series of the ticks between
them (:meth:`Recorder.log_window`), so every sample and event is recorded at the same
tick with the same numbers (bit for bit: the same compiled functions read the state,
sample the reference and step MuJoCo on both paths, tests/runner/test_fast_loop.py); a
run that ends right after compiled ticks records the last of them, as the Python loop
does. Signals are seen at the tick after a segment, at most ``SEGMENT_SAMPLES + 1``
recording periods later.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from formation_ctrl.control.compiled.curves import CompiledReference
from formation_ctrl.control.compiled.records import REF_SIZE, ref_vector, stage_one_constants
from formation_ctrl.control.lyapunov import TrackingErrors
from formation_ctrl.controllers.do2008 import Do2008Team
from formation_ctrl.controllers.do2008.law import SERIES_COLUMNS
from formation_ctrl.plants.base import Plant, StepReport, TeamState
from formation_ctrl.plants.mj_ctypes import MJ_STEP, addresses
from formation_ctrl.plants.mujoco import MujocoPlant, WarningsRaised, whole_steps
from formation_ctrl.plants.planar import PlanarPlant
from formation_ctrl.recording import Recorder
from formation_ctrl.recording.series import TickSeries, UnrecordedTicks
from formation_ctrl.reference import Reference, ReferenceSample
from formation_ctrl.runner.controllers import ControlledTeam, TeamTick
from formation_ctrl.runner.events import FaultMonitor
from formation_ctrl.runner.fast_tick import (
    ADAPT_FREEZE,
    ADAPT_OFF,
    ADAPT_PAPER,
    ADAPT_PROJECT,
    segment,
)
from formation_ctrl.runner.observe import Observer
from formation_ctrl.scenario.resolve import ResolvedScenario
from formation_ctrl.sensing import Channel

_SEARCH_MARGIN = 1e-9
"""Relative margins of the sensing search radius and of the covered radius, as in
:mod:`formation_ctrl.sensing` and :mod:`formation_ctrl.runner.observe`."""
_REACH_MARGIN = 1.05
"""Factor on twice a robot's reach: two robots farther apart than this cannot touch."""
SEGMENT_SAMPLES = 10
"""The most recorded samples one compiled segment holds (the Python tick runs the next):
the number of segments, and so their Python overhead, falls with it; signals are seen at
the tick after a segment, at most ``SEGMENT_SAMPLES + 1`` recording periods later."""


def fast_loop(
    sc: ResolvedScenario,
    plant: Plant,
    team: ControlledTeam,
    channel: Channel,
    obs: Observer,
    processes: bool,
    per_robot: bool,
    reference: Reference,
) -> FastLoop | None:
    """The run's fast path, or None when the run is not eligible (module docstring)."""
    law = getattr(team.team, "law", None)
    eligible = (
        not processes
        and not per_robot
        and isinstance(team.team, Do2008Team)
        and law.backend == "compiled"
        and isinstance(plant, MujocoPlant | PlanarPlant)
        and channel.options.exact
        and sc.world.n_obstacles == 0
        and sc.safety_filter is None
        and sc.n >= 2
    )
    return FastLoop(sc, plant, team, channel, obs, reference) if eligible else None


def robot_reach(plant: MujocoPlant | PlanarPlant) -> float:
    """The largest distance [m] from robot 0's P0 to a point of its collision geoms
    (bounding spheres, contact margins included): two robots whose P0 are more than twice
    this apart cannot touch."""
    m, d = plant.model, plant.data
    p0 = np.append(plant.read().pose[0, :2], 0.0)
    body = d.xpos[plant.index.chassis[0]]
    geoms = plant.robot_geoms(0)
    geoms = geoms[(m.geom_contype[geoms] | m.geom_conaffinity[geoms]) != 0]
    if geoms.size == 0:
        return 0.0
    centre = np.linalg.norm(d.geom_xpos[geoms] - body, axis=1)
    offset = float(np.hypot(*(body - p0)[:2]))
    return float(np.max(centre + offset + m.geom_rbound[geoms] + m.geom_margin[geoms]))


class FastLoop:
    """The compiled segments of one eligible run (see :func:`fast_loop`)."""

    def __init__(
        self,
        sc: ResolvedScenario,
        plant: MujocoPlant | PlanarPlant,
        team: ControlledTeam,
        channel: Channel,
        obs: Observer,
        reference: Reference,
    ) -> None:
        self.sc, self.plant, self.law, self.channel = sc, plant, team.team.law, channel
        self.reference = reference
        """The run's reference as its Python ticks sample it (a
        :class:`~formation_ctrl.control.compiled.curves.CompiledReference` when it can)."""
        self.observer = obs
        self.planar = isinstance(plant, PlanarPlant)
        self.dt = float(sc.control_dt)
        self.nstep = whole_steps(self.dt, plant.timestep)
        n, ix = plant.n, plant.index
        self.R_hi = np.broadcast_to(np.asarray(sc.R_hi, float), (n,)).copy()
        self.R_lo = np.broadcast_to(np.asarray(sc.R_lo, float), (n,)).copy()
        self.r_search = float(self.R_hi.max()) * (1.0 + _SEARCH_MARGIN)
        self.covered = float(self.R_hi.min()) * (1.0 - _SEARCH_MARGIN)
        self.contact_reach = 2.0 * _REACH_MARGIN * robot_reach(plant)
        b_ij = np.asarray(self.law.gains.b_ij, float)
        self.lyapunov = b_ij.ndim == 0  # one b_ij: (44)'s law at samples compiled too
        self.R_b = np.full(n, float(b_ij) if self.lyapunov else 0.0)
        self.b_search = float(self.R_b.max()) * (1.0 + _SEARCH_MARGIN)
        self.ctrl_adr = np.ascontiguousarray(ix.ctrl, dtype=np.int64)
        if self.planar:
            self.rows = np.ascontiguousarray(ix.qpos, dtype=np.int64)
            self.qvel_adr = np.ascontiguousarray(ix.qvel, dtype=np.int64)
            self.wrap = np.ascontiguousarray(ix.wrap, dtype=np.int64)
            self.yaw_adr = self.rows[:, 2].copy()
        else:
            self.rows = np.ascontiguousarray(
                np.column_stack((ix.qpos, ix.qvel, ix.wheel_qvel)), dtype=np.int64
            )
            self.qvel_adr = np.zeros((n, 3), np.int64)
            self.wrap = np.zeros((n, 6), np.int64)
            self.yaw_adr = np.zeros(n, np.int64)
        self.torque_limit = _limit(team.setup.torque_limit)
        self.constants = self.law_constants()
        self.adaptation = self._adaptation()
        self.applied: list[np.ndarray] | None = None
        """Set to a list to collect the controls (``d.ctrl``) of every compiled tick (the
        benchmark's replay of the physics)."""

    def law_constants(self) -> tuple:
        """The law's constants as :func:`formation_ctrl.runner.fast_tick.team_law` takes
        them: k0, psi, the polynomial bump (p, its K and binomials), a_ij, b_ij ((1, 1) when
        one value for every pair), k, L, Gamma, r, b."""
        law = self.law
        g = law.gains
        bump = g.bump_fn
        a_ij = np.atleast_2d(np.asarray(g.a_ij, float))
        b_ij = np.atleast_2d(np.asarray(g.b_ij, float))
        one = stage_one_constants(law.k0, g.psi_fn, bump)
        return (
            one.k0,
            one.psi,
            one.p,
            one.K,
            one.binom,
            a_ij,
            b_ij,
            law.k,
            law.L,
            law.Gamma,
            law.r,
            law.b,
        )

    def _adaptation(self) -> tuple:
        opts, law = self.law.adaptation, self.law
        none = np.zeros(law.theta_hat.shape[1])
        if opts.paper:
            mode = ADAPT_PAPER
        elif not opts.enabled:
            mode = ADAPT_OFF
        elif opts.lower is None:
            mode = ADAPT_FREEZE
        else:
            mode = ADAPT_PROJECT
        lower = none if opts.lower is None else np.asarray(opts.lower, float)
        upper = none if opts.upper is None else np.asarray(opts.upper, float)
        dt = -1.0 if law.control_dt is None else float(law.control_dt)
        return (_limit(law.torque_limit), mode, bool(opts.freeze_while_saturated), lower, upper, dt)

    def tick_times(self, t: float, ticks: int, rec: Recorder) -> tuple[list[float], list[int]]:
        """The times [s] of up to ``ticks`` ticks from ``t``, as MuJoCo reaches them
        (``time += timestep`` per step), that hold at most :data:`SEGMENT_SAMPLES` of the
        recorder's samples (ending before the next one), and the indices of those samples
        among them (the recorder's schedule, :meth:`Recorder.sample_after`)."""
        ts, out, samples = self.plant.timestep, [], []
        due = rec.next_sample_t
        while len(out) < ticks:
            if t >= due:
                if len(samples) == SEGMENT_SAMPLES:
                    break
                samples.append(len(out))
                due = rec.sample_after(t)
            out.append(t)
            for _ in range(self.nstep):
                t += ts
        return out, samples

    def kept_series(
        self,
        t: float,
        kept: tuple[np.ndarray, ...],
        row: int,
        ref: ReferenceSample | None = None,
    ) -> TickSeries:
        """The series the Python tick would have recorded of the compiled tick at ``t``
        (row ``row`` of ``kept``: its arrays, :data:`formation_ctrl.runner.fast_tick.KEPT`):
        a sample with the reference ``ref`` it was run with (with (44) and Gap_all), else
        (None) a tick that is not a sample, without them."""
        (pose, vel, omega, body_vel, tau, tau_requested, saturated, used, alpha, phi_ie) = (
            a[row] for a in kept[:10]
        )
        state = TeamState(t=t, pose=pose, vel=vel, omega=omega, body_vel=body_vel)
        series = dict(zip(SERIES_COLUMNS, (used, alpha, phi_ie[:, None]), strict=True))
        tick = TeamTick(tau=tau, tau_requested=tau_requested, saturated=saturated, series=series)
        sample = ref is not None
        errors = None
        if sample and self.lyapunov:
            varpi = kept[11][row]
            errors = TrackingErrors(phi_ie=kept[10][row], v_ie=varpi[:, 0], w_ie=varpi[:, 1])
        return self.observer.series(
            state,
            tick,
            ref if sample else self.reference.sample(t),
            0,
            with_lyapunov=sample,
            gap_all=sample,
            tracking=errors,
        )

    def run(
        self,
        tick: int,
        last: int,
        report: StepReport,
        monitor: FaultMonitor,
        rec: Recorder,
        progress: Callable[[float], None] | None,
    ) -> tuple[int, float, StepReport] | None:
        """Ticks ``tick`` … at most ``last - 1`` compiled, when the Python tick before them
        left nothing going on, up to :data:`SEGMENT_SAMPLES` samples among them, each
        recorded as the Python tick records it (:meth:`record`); ``(next tick, time of
        the last tick done, its period's report)`` for the Python tick to go on from, or
        None if none was done."""
        if not monitor.quiet or report.warnings or len(report.contacts):
            return None
        times, samples = self.tick_times(self.plant.t, last - tick, rec)
        if not times:
            return None
        refs = np.empty((len(times), REF_SIZE))
        if isinstance(self.reference, CompiledReference):  # every tick's in one call
            self.reference.vectors(np.array(times), refs)
        else:
            for row, t in zip(refs, times, strict=True):
                ref_vector(self.reference.sample(t), row)
        sampled = {s: self.reference.sample(times[s]) for s in samples}  # for their series
        # rows of kept: sample k at 2k, the tick before it (if not a sample) at 2k + 1,
        # the last tick done at the end; window row k: the ticks before sample k
        slot = np.full(len(times), -1, np.int64)
        interval = np.zeros(len(times), np.int64)
        for k, s in enumerate(samples):
            slot[s] = 2 * k
            interval[s] = -1
            interval[s + 1 :] = k + 1
            if s > 0 and slot[s - 1] < 0:
                slot[s - 1] = 2 * k + 1
        plant, d = self.plant, self.plant.data
        law = self.law
        theta_hat = np.array(law.theta_hat, dtype=float)
        heading = plant.heading.copy() if not self.planar else np.zeros(plant.n)
        window = np.zeros((len(samples) + 1, 7))
        window[:, 0] = math.inf
        n, n_theta, rows = plant.n, theta_hat.shape[1], 2 * len(samples) + 1
        kept = (
            np.empty((rows, n, 3)),
            np.empty((rows, n, 2)),
            np.empty((rows, n, 2)),
            np.empty((rows, n, 3)),
            np.empty((rows, n, 2)),
            np.empty((rows, n, 2)),
            np.empty((rows, n), np.bool_),
            np.empty((rows, n, n_theta)),
            np.empty((rows, n, 3)),
            np.empty((rows, n)),
            np.empty((rows, n)),
            np.empty((rows, n, 2)),
        )
        counts = d.warning.number
        before = counts.copy()
        applied = np.zeros((len(times) if self.applied is not None else 0, d.ctrl.shape[0]))
        with WarningsRaised(d) as raised:  # as advance(): MuJoCo's handler muted meanwhile
            done = segment(
                MJ_STEP,
                *addresses(plant.model, d),
                self.nstep,
                self.planar,
                d.qpos,
                d.qvel,
                d.ctrl,
                self.ctrl_adr,
                counts,
                before,
                self.rows,
                self.qvel_adr,
                heading,
                plant.model.wrap_prm,
                self.wrap,
                self.yaw_adr,
                float(law.r[0]),
                float(law.b[0]),
                self.R_hi,
                self.R_lo,
                self.r_search,
                self.covered,
                self.contact_reach,
                self.lyapunov,
                self.R_b,
                self.b_search,
                law.offsets,
                refs,
                self.constants,
                theta_hat,
                *self.adaptation,
                self.torque_limit,
                slot,
                interval,
                window,
                applied,
                kept,
            )
        if done == 0:
            return None
        if self.applied is not None:
            self.applied.extend(applied[:done])
        law.theta_hat = theta_hat
        self.channel.carried(done)
        if not self.planar:
            plant.heading = heading
        samples = [s for s in samples if s < done]
        self.record(rec, times[:done], samples, sampled, window, kept, progress)
        if progress is not None:
            progress(plant.t)
        # a segment stops at the first period with a warning: those of the segment are its
        report = StepReport(contacts=plant.robot_contacts(), warnings=tuple(raised))
        return tick + done, times[done - 1], report

    def record(
        self,
        rec: Recorder,
        times: list[float],
        samples: list[int],
        refs: dict[int, ReferenceSample],
        window: np.ndarray,
        kept: tuple[np.ndarray, ...],
        progress: Callable[[float], None] | None,
    ) -> None:
        """Hand the recorder the compiled ticks done at ``times`` in their order: the
        window of the ticks before each sample (:meth:`Recorder.log_window`), the sample
        (:meth:`Recorder.log_tick`, its series by the observer as the Python tick's), and
        the window of the ticks after the last sample (``samples``: their indices in
        ``times``; ``refs`` their references; ``window``, ``kept``: of :func:`segment`).
        ``progress(t)`` is called at each sample's time, so at least once per recording
        period as with segments that held none."""
        start, last = 0, kept[0].shape[0] - 1
        for k, s in enumerate([*samples, len(times)]):
            if s > start:  # ticks start … s - 1, none a sample
                row = 2 * k + 1 if s < len(times) else last
                rec.log_window(
                    UnrecordedTicks(
                        ticks=s - start,
                        t_last=times[s - 1],
                        min_gap=float(window[k, 0]),
                        min_gap_t=times[int(window[k, 1])],
                        min_gap_pair=(int(window[k, 2]), int(window[k, 3])),
                        peak_tau=float(window[k, 4]),
                        peak_tau_requested=float(window[k, 5]),
                        max_slip=float(window[k, 6]),
                    ),
                    lambda t=times[s - 1], row=row: self.kept_series(t, kept, row),
                )
            if s < len(times):
                rec.log_tick(times[s], self.kept_series(times[s], kept, 2 * k, refs[s]))
                if progress is not None:
                    progress(times[s])
            start = s + 1


def _limit(limit: float | None) -> float:
    """A torque limit for the compiled clip: None (unbounded) is inf (the same torques)."""
    return math.inf if limit is None else float(limit)
