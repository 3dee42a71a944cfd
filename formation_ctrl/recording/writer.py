"""Write one run to a Rerun ``.rrd`` file, cheaply enough to be called every control tick.

``log_tick`` only copies the tick into preallocated numpy buffers (and, between recorded
samples, updates a few window extrema); the buffers go to Rerun with ``send_columns``
every ``flush_every_s`` simulated seconds, one chunk per entity. A chunk costs ≈ 50-200 µs
whatever its length (measured), so with ≈ 10 entities per robot the flush period sets the
cost per tick: N = 10 at 100 Hz, 1 s ≈ 240, 5 s ≈ 100, 10 s ≈ 75 µs of CPU per tick on a
loaded 2-core machine. Flushing often buys nothing else: the file is written through
:class:`~formation_ctrl.safe_write.AtomicFile` (a temporary file created exclusively in the
same directory) and published under its final name by ``close``, after Rerun has written
the footer, so a file under the final name is always complete, an existing file is
replaced only with ``force``, and a crashed run leaves only the temporary file.
"""

from __future__ import annotations

import json
import math
import warnings
from collections import deque
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pyarrow as pa
import rerun as rr

from formation_ctrl.errors import ConfigError
from formation_ctrl.recording import layout
from formation_ctrl.recording.blueprint import Contents, fig4_blueprint
from formation_ctrl.recording.buffer import SampleBuffer
from formation_ctrl.recording.compact import compacted
from formation_ctrl.recording.obstacles import log_world, world_info
from formation_ctrl.recording.reader import is_complete
from formation_ctrl.recording.series import TickSeries, UnrecordedTicks
from formation_ctrl.recording.style import (
    display_names,
    distance_colors,
    series_colors,
    series_lines,
)
from formation_ctrl.safe_write import AtomicFile, WriteError
from formation_ctrl.world import StaticWorld

STATUSES = ("completed", "stopped", "interrupted", "failed")
# Buffer at most this many float64 values between flushes (≈ 128 MB), whatever the period.
# It binds only for large teams recording N² distances (N <= layout.ALL_DISTANCES_MAX): it
# was set when every team did; at N = 1000, 16 samples per flush instead of 4 at 32 MB made
# the recording stage 6x cheaper (7.6 -> 1.25 s per simulated second, A/B in one process),
# each flush costing per chunk, not per value.
_MAX_BUFFERED_VALUES = 16_000_000
FLUSH_EVERY_S = 10.0
"""Default flush period [simulated s] of a recording written to its file only."""
LIVE_FLUSH_EVERY_S = 1.0
"""Default flush period of a recording also streamed to a viewer (``live_url``): the viewer
follows every simulated second; the many chunks are merged when the file is closed."""
_EVENT_LEVELS = {
    "stop": rr.TextLogLevel.ERROR,
    "failure": rr.TextLogLevel.ERROR,
    "warning": rr.TextLogLevel.WARN,
    "status": rr.TextLogLevel.INFO,
}
_TRAIL_HZ = 10.0
# How long ``close`` waits for Rerun to write what it holds: its file sink can block
# forever once a write failed (a full disk), so a failed write ends as a WriteError.
FLUSH_TIMEOUT_S = 120.0
_SCALARS = rr.Scalars.descriptor_scalars()
_STRIPS = rr.LineStrips3D.descriptor_strips()


def _lists(values: np.ndarray) -> pa.ListArray:
    """``values`` (rows, width) as an Arrow list array of ``width`` scalars per row: the
    array ``rr.ComponentColumn(_SCALARS, values, offsets=...)`` sends, in one Arrow call.

    ``values`` must be C-contiguous float64 and never written again: ``pa.array`` of it is
    zero-copy, and Rerun encodes chunks on its own threads after ``send_columns`` returns
    (sharing the recorder's reused buffers corrupted samples under load)."""
    if not (values.flags.c_contiguous and values.dtype == np.float64):
        raise ValueError("_lists: values must be C-contiguous float64")
    rows, width = values.shape
    offsets = np.arange(0, rows * width + 1, width, dtype=np.int32)
    return pa.ListArray.from_arrays(offsets, pa.array(values.reshape(-1)))


class _Column:
    """An Arrow array as a column for ``send_columns`` or a batch for ``log`` (Rerun's
    ComponentColumn / ComponentBatchLike protocol), by default of scalars; a slice of a
    larger array costs no copy."""

    def __init__(self, array: pa.Array, descriptor: rr.ComponentDescriptor = _SCALARS) -> None:
        self._array = array
        self._descriptor = descriptor

    def component_descriptor(self) -> rr.ComponentDescriptor:
        return self._descriptor

    def as_arrow_array(self) -> pa.Array:
        return self._array


def _time_column(t: np.ndarray) -> rr.TimeColumn:
    """Times ``t`` [s] as the ``sim_time`` column, in whole nanoseconds."""
    return rr.TimeColumn(
        layout.TIMELINE, duration=np.round(t * 1e9).astype(np.int64).astype("timedelta64[ns]")
    )


def _batches(archetype: rr.AsComponents) -> list:
    """``archetype``'s component batches, to log it many times without rebuilding them
    (``rec.log(path, batches)`` logs the same components as ``rec.log(path, archetype)``)."""
    return list(archetype.as_component_batches())


def _colors(n: int, focus_robot: int) -> np.ndarray:
    """Grey-blue robots, the focus robot in red."""
    colors = np.tile(np.array([[70, 130, 180, 255]], dtype=np.uint8), (n, 1))
    colors[focus_robot] = [220, 50, 47, 255]
    return colors


class Recorder:
    """The recording of one run, written to ``path`` (see the module docstring).

    Samples are kept at ``rate_hz`` at most (the first tick, then one every 1/rate_hz
    seconds, and the last tick at ``close``); ticks in between still count towards the
    window series of ``layout`` (min gap, contacts, safety violations, peak torque, slip),
    so no collision or torque peak is lost to decimation.

    ``names`` label the robots (in the viewer and in ``inspect``); entity paths use the
    index, ``robot_00`` … in the order of ``names``. ``focus_robot`` (default: the last,
    robot N of the paper) is the one shown in Fig. 4 (b)-(d). ``world``: the static
    obstacles, drawn and stored once (:mod:`formation_ctrl.recording.obstacles`).
    ``live_url``: a Rerun gRPC URL the same stream also goes to (a second sink; see
    ``formation_ctrl.recording.live``). ``extent``: the (min, max) corners [m] of where the
    run goes (the reference's path and the formation about it), for the viewer's
    whole-world top view. ``force``: replace an existing file at ``path`` when closing
    (else the close refuses, see :mod:`formation_ctrl.safe_write`). ``trail_length_s``: the
    trails drawn behind the robots and the reference in the viewer cover that many seconds
    (None: the whole run).
    """

    def __init__(
        self,
        path: str | Path,
        *,
        scenario_name: str,
        scenario_text: str,
        version: str,
        plant: str,
        names: list[str],
        R_lo: np.ndarray,
        R_hi: np.ndarray,
        offsets: np.ndarray,
        focus_robot: int | None = None,
        rate_hz: float = 100.0,
        flush_every_s: float | None = None,
        extra_static: dict[str, str] | None = None,
        world: StaticWorld | None = None,
        live_url: str | None = None,
        extent: tuple[np.ndarray, np.ndarray] | None = None,
        force: bool = False,
        trail_length_s: float | None = None,
    ) -> None:
        n = len(names)
        self._R_lo = np.asarray(R_lo, dtype=float)
        self._R_hi = np.asarray(R_hi, dtype=float)
        self._offsets = np.asarray(offsets, dtype=float)
        if n < 2:
            raise ConfigError(f"a recording needs at least 2 robots, got {n}")
        if self._R_lo.shape != (n,) or self._R_hi.shape != (n,) or self._offsets.shape != (n, 2):
            raise ConfigError(
                f"recording: R_lo, R_hi must be ({n},) and offsets ({n}, 2), got "
                f"{self._R_lo.shape}, {self._R_hi.shape}, {self._offsets.shape}"
            )
        if flush_every_s is None:
            flush_every_s = LIVE_FLUSH_EVERY_S if live_url else FLUSH_EVERY_S
        focus = n - 1 if focus_robot is None else int(focus_robot)
        if not 0 <= focus < n:
            raise ConfigError(f"recording: focus_robot {focus} is not in 0..{n - 1}")
        if not rate_hz > 0.0 or not flush_every_s > 0.0:
            raise ConfigError("recording: rate_hz and flush_every_s must be positive")
        self._path = Path(path)
        if not self._path.parent.is_dir():
            raise ConfigError(f"{self._path}: directory {self._path.parent} does not exist")
        self._file = AtomicFile(self._path, force=force)
        self._n = n
        self._focus = focus
        self._period = 1.0 / rate_hz
        # -(R_lo_i + R_lo_j) off the diagonal, +inf on it: argmin(distances + this) = min gap
        self._gap_offset = -(self._R_lo[:, None] + self._R_lo[None, :])
        np.fill_diagonal(self._gap_offset, np.inf)
        self._others = {i: np.delete(np.arange(n), i) for i in layout.distance_robots(n, focus)}
        self._robot_paths = [f"{layout.robot_metrics(i)}/" for i in range(n)]
        self._trail_paths = [f"{layout.TRAILS}/{layout.robot_name(i)}" for i in range(n)]
        self._buffer: SampleBuffer | None = None
        values_per_sample = len(layout.distance_robots(n, focus)) * n + 40 * n + 20
        self._capacity = max(
            1, min(math.ceil(flush_every_s * rate_hz), _MAX_BUFFERED_VALUES // values_per_sample)
        )
        self._trail_every = max(1, round(rate_hz / _TRAIL_HZ))
        points = (
            None
            if trail_length_s is None
            else (1 + math.ceil(trail_length_s * rate_hz / self._trail_every))
        )
        self._trail: deque[np.ndarray] = deque(maxlen=points)
        self._trail_ref: deque[np.ndarray] = deque(maxlen=points)
        self._t0: float | None = None
        self._next_t = -math.inf
        self._last: tuple[float, TickSeries | Callable[[], TickSeries]] | None = None
        self._last_t: float | None = None
        self._ticks = 0
        self._samples = 0
        self._theta_true: np.ndarray | None = None
        self._closed = False
        self._flushes = 0
        self._reset_window()

        self._rec = rr.RecordingStream("formation_ctrl")
        # one stream, two sinks when watched live (formation_ctrl.recording.live); the file
        # is the safe-write temporary file, opened by its descriptor
        sinks = [
            rr.FileSink(self._file.writer_path),
            *([rr.GrpcSink(live_url)] if live_url else []),
        ]
        self._live = live_url is not None
        self._rec.set_sinks(*sinks)  # the blueprint follows with the first tick's contents
        self._extent = extent
        info = {
            "format": layout.FORMAT_NAME,
            "format_version": layout.FORMAT_VERSION,
            "version": version,
            "scenario": scenario_name,
            "plant": plant,
            "names": list(names),
            "R_lo": self._R_lo.tolist(),
            "R_hi": self._R_hi.tolist(),
            "offsets": self._offsets.tolist(),
            "focus_robot": focus,
            "rate_hz": rate_hz,
            "extra": dict(extra_static or {}),
        }
        if world is not None and world.n_obstacles:
            info["world"] = world_info(world)
            log_world(self._rec, world)
        self._log_static(names, info, scenario_text)

    # -- static part ---------------------------------------------------------------------

    def _log_static(self, names: list[str], info: dict, scenario_text: str) -> None:
        rec = self._rec
        rec.send_recording_name(f"{info['scenario']} ({info['plant']})")
        rec.log(layout.SCENARIO_DOC, rr.TextDocument(scenario_text), static=True)
        about = (
            f"# formation_ctrl {info['version']}\n\n"
            f"Scenario **{info['scenario']}** on the **{info['plant']}** plant, "
            f"{self._n} robots, focus robot `{names[self._focus]}`.\n\n"
            '[Do2008] K. D. Do, "Formation Tracking Control of Unicycle-Type Mobile Robots '
            'With Limited Sensing Ranges", IEEE TCST 16(3), 2008.\n'
        )
        rec.log(
            layout.META_DOC, rr.TextDocument(about, media_type=rr.MediaType.MARKDOWN), static=True
        )
        rec.log(layout.META_INFO, rr.TextDocument(json.dumps(info)), static=True)
        colors = _colors(self._n, self._focus)
        rec.log(layout.WORLD, rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        rec.log(
            layout.ROBOTS,
            rr.Points3D.from_fields(radii=0.15, colors=colors, labels=names),
            static=True,
        )
        rec.log(layout.HEADINGS, rr.Arrows3D.from_fields(colors=colors), static=True)
        rec.log(
            layout.DESIRED,
            rr.Points3D.from_fields(radii=0.08, colors=[[150, 150, 150]]),
            static=True,
        )
        for path, radius, disc_colors in (
            (layout.SAFETY_DISCS, self._R_lo, colors),
            (layout.SENSING_DISCS, self._R_hi, [[120, 120, 120, 90]]),
        ):
            flat_discs = np.column_stack([radius, radius, np.full(self._n, 0.01)])
            rec.log(
                path,
                rr.Ellipsoids3D.from_fields(
                    half_sizes=flat_discs,
                    colors=disc_colors,
                    line_radii=0.02,
                    fill_mode=rr.components.FillMode.MajorWireframe,
                ),
                static=True,
            )
        distance_robots = set(layout.distance_robots(self._n, self._focus))
        # the same column names for every robot: each series' component batches built once
        # and logged N times (building them is most of a static log; N = 1000 logs ~9000)
        lines = {s.name: _batches(series_lines(s)) for s in layout.ROBOT_SERIES}
        trails = {}  # one LineStrips3D per colour
        for i in range(self._n):
            root = layout.robot_metrics(i)
            for name, batches in lines.items():
                rec.log(f"{root}/{name}", batches, static=True)
            if i in distance_robots:
                series = layout.distance_series(i, self._n)
                rec.log(
                    f"{root}/{series.name}",
                    rr.SeriesLines(names=list(series.columns), colors=distance_colors(i, self._n)),
                    static=True,
                )
            color = colors[i].tobytes()
            if color not in trails:
                trails[color] = _batches(rr.LineStrips3D.from_fields(colors=colors[i : i + 1]))
            rec.log(f"{layout.TRAILS}/{layout.robot_name(i)}", trails[color], static=True)
        for series in layout.TEAM_SERIES:
            rec.log(f"{layout.TEAM}/{series.name}", series_lines(series), static=True)
        rec.log(layout.REFERENCE, series_lines(layout.REFERENCE_SERIES), static=True)

    # -- per tick ------------------------------------------------------------------------

    def _reset_window(self) -> None:
        self._w_min_gap = math.inf
        self._w_min_at: tuple[float, TickSeries | tuple[int, int]] | None = None
        self._w_violations = 0
        self._w_contacts = 0
        self._w_peak_tau = 0.0
        self._w_peak_req = 0.0
        self._w_max_slip = 0.0
        self._w_clearance = math.inf
        self._w_obstacle_contacts = 0

    def _window_argmin(self) -> tuple[float, float, float]:
        """(i, j, t) of the window's smallest gap: its tick's ``min_gap_pair``, else
        found from that tick's (N, N) distances."""
        if self._w_min_at is None:
            return (math.nan, math.nan, math.nan)
        t, series = self._w_min_at
        if isinstance(series, tuple):  # from log_window: the pair itself
            i, j = series
        elif series.min_gap_pair is not None:
            i, j = series.min_gap_pair
        else:
            i, j = divmod(int(np.argmin(series.distances + self._gap_offset)), self._n)
        return (float(min(i, j)), float(max(i, j)), t)

    def due(self, t: float) -> bool:
        """Whether a tick at time ``t`` [s] will be kept as a sample (so that a caller can
        skip computing what only samples carry, e.g. the Lyapunov function)."""
        return self._buffer is None or t >= self._next_t

    @property
    def next_sample_t(self) -> float:
        """The time [s] from which a tick is kept as a sample (:meth:`due`)."""
        return -math.inf if self._buffer is None else self._next_t

    def sample_after(self, t: float) -> float:
        """The time [s] from which a tick is kept as a sample once the tick at ``t`` [s]
        has been (what :attr:`next_sample_t` becomes then; after the first sample)."""
        if self._t0 is None:
            raise RuntimeError("Recorder.sample_after: no sample recorded yet")
        k = math.floor((t - self._t0) / self._period + 1e-6) + 1
        return self._t0 + k * self._period - 1e-9 * self._period

    def log_window(self, window: UnrecordedTicks, last: Callable[[], TickSeries]) -> None:
        """Take ``window.ticks`` control ticks that are not samples (all before
        :attr:`next_sample_t`) by what they add to the window series: what
        :meth:`log_tick` would take of them, without a :class:`TickSeries` per tick (the
        compiled ticks of :mod:`formation_ctrl.runner.fast_loop`: no contact, no
        safety-disc violation, no obstacle). ``last()`` gives the series of the last of
        them, built only if the recording ends with it (:meth:`close` records it)."""
        if self._buffer is None or window.t_last >= self._next_t:
            raise RuntimeError(
                "Recorder.log_window: the window's ticks must follow a sample and precede the next"
            )
        self._ticks += window.ticks
        self._last_t = window.t_last
        self._last = (window.t_last, last)
        if window.min_gap < self._w_min_gap:
            self._w_min_gap = float(window.min_gap)
            self._w_min_at = (window.min_gap_t, window.min_gap_pair)
        self._w_peak_tau = max(self._w_peak_tau, window.peak_tau)
        self._w_peak_req = max(self._w_peak_req, window.peak_tau_requested)
        self._w_max_slip = max(self._w_max_slip, window.max_slip)

    def log_tick(self, t: float, series: TickSeries) -> None:
        """Take one control tick at time ``t`` [s]; record it if a sample is due."""
        if self._closed:
            raise RuntimeError("Recorder.log_tick after close")
        if self._buffer is None:
            series.check_shapes(self._n)
            controller = series.controller_layout() + series.safety_layout()
            self._buffer = SampleBuffer(
                self._n, self._capacity, controller=controller, focus=self._focus
            )
            self._t0 = t
            for s in controller:  # fixed colours; the paper's law's Θ̂ named with its symbols
                own = layout.Series(s.name.removeprefix(f"{layout.CONTROLLER}/"), s.columns)
                lines = _batches(series_lines(own))
                for i in range(self._n):
                    self._rec.log(f"{layout.robot_metrics(i)}/{s.name}", lines, static=True)
            self._first_tick(series)
        self._ticks += 1
        self._last_t = t
        if series.min_gap < self._w_min_gap:
            self._w_min_gap = float(series.min_gap)
            self._w_min_at = (t, series)
        self._w_violations += int(series.safety_violations)
        self._w_contacts += int(series.contacts)
        self._w_peak_tau = max(self._w_peak_tau, float(np.abs(series.tau).max()))
        self._w_peak_req = max(self._w_peak_req, float(np.abs(series.tau_requested).max()))
        self._w_max_slip = max(self._w_max_slip, float(series.slip.max()))
        self._w_clearance = min(self._w_clearance, series.obstacle_clearance)  # nan: none
        self._w_obstacle_contacts += int(series.obstacle_contacts)
        if t >= self._next_t:
            self._record(t, series)
            self._next_t = self.sample_after(t)
            self._last = None
        else:
            self._last = (t, series)

    def _first_tick(self, series: TickSeries) -> None:
        """What the first tick tells: Θ's true value if the run has it, and so the views
        the blueprint has (Θ̂ and the Lyapunov function only for a controller that gives
        them)."""
        rec = self._rec
        if series.theta_true is not None:
            rec.log(
                layout.META_THETA_TRUE,
                rr.TextDocument(json.dumps(np.asarray(series.theta_true).tolist())),
                static=True,
            )
            self._theta_true = np.array(series.theta_true[self._focus], dtype=float)
            rec.log(
                layout.theta_true_path(self._focus),
                rr.SeriesPoints(
                    names=display_names(layout.THETA_TRUE),
                    colors=series_colors(layout.THETA_SIZE),
                    marker_sizes=1.5,
                ),
                static=True,
            )
        contents = Contents(
            theta_hat=layout.THETA_HAT.name in series.controller,
            theta_true=series.theta_true is not None,
            lyapunov=not math.isnan(series.lyapunov),
        )
        rec.send_blueprint(
            fig4_blueprint(
                self._focus,
                self._offsets,
                float(np.max(self._R_hi)),
                bounds=self._extent,
                contents=contents,
            )
        )

    def _record(self, t: float, series: TickSeries) -> None:
        buffer = self._buffer
        # no finite gap in the window (a non-finite state): record nan, not +inf
        min_gap = self._w_min_gap if math.isfinite(self._w_min_gap) else math.nan
        clearance = self._w_clearance if math.isfinite(self._w_clearance) else math.nan
        window = (
            min_gap,
            self._window_argmin(),
            self._w_violations,
            self._w_contacts,
            self._w_peak_tau,
            self._w_peak_req,
            self._w_max_slip,
            clearance,
            self._w_obstacle_contacts,
        )
        buffer.append(t, series, window)
        self._reset_window()
        if self._samples % self._trail_every == 0:
            self._trail.append(np.array(series.pose[:, :2], dtype=float))
            self._trail_ref.append(np.array(series.ref_q_od, dtype=float))
        self._samples += 1
        if buffer.full:
            self._flush()

    def log_event(self, t: float, kind: str, message: str) -> None:
        """Log a one-line event (``"stop: non-finite state at robot_03"``) at ``/events``."""
        if self._closed:
            raise RuntimeError("Recorder.log_event after close")
        if not kind.isidentifier():
            raise ValueError(f"event kind must be one word, got {kind!r}")
        self._rec.set_time(layout.TIMELINE, duration=t)
        level = _EVENT_LEVELS.get(kind, rr.TextLogLevel.INFO)
        self._rec.log(layout.EVENTS, rr.TextLog(f"{kind}: {message}", level=level))

    # -- flushing ------------------------------------------------------------------------

    def _send(self, path: str, times: rr.TimeColumn, lists: pa.Array) -> None:
        """One chunk of ``path``: ``lists`` (a list array, one row per time) at ``times``."""
        self._rec.send_columns(path, indexes=[times], columns=[_Column(lists)])

    def _flush(self) -> None:
        buffer = self._buffer
        if buffer is None or buffer.rows == 0:
            return
        k, n, rec = buffer.rows, self._n, self._rec
        t = buffer.t[:k]
        times = _time_column(t)
        # one list array per series for the whole team, robot i's chunk a slice of it
        blocks = [(name, _lists(block.reshape(n * k, -1))) for name, block in buffer.robot_blocks()]
        for i in range(n):
            root = self._robot_paths[i]
            for name, lists in blocks:
                self._send(root + name, times, lists.slice(i * k, k))
            if i in self._others:
                self._send(
                    root + layout.DISTANCE, times, _lists(buffer.distance_block(i, self._others[i]))
                )
        for name, values in buffer.team_columns():
            self._send(f"{layout.TEAM}/{name}", times, _lists(values))
        self._send(layout.REFERENCE, times, _lists(np.array(buffer.reference, order="C")))
        if self._theta_true is not None:  # Θ beside Θ̂, once per simulated second
            every = max(1, round(1.0 / self._period))
            rows = np.tile(self._theta_true, (len(t[::every]), 1))
            self._send(layout.theta_true_path(self._focus), _time_column(t[::every]), _lists(rows))

        per_row = np.full(k, n)
        xyz = np.zeros((k * n, 3))  # a fresh array: Rerun encodes it later (see _lists)
        xyz[:, :2] = buffer.xy.reshape(-1, 2)
        phi = buffer.phi.reshape(-1)
        heading = 0.4 * np.column_stack([np.cos(phi), np.sin(phi), np.zeros(phi.size)])
        desired = np.zeros((k * n, 3))
        desired[:, :2] = buffer.q_d.reshape(-1, 2)
        for path, columns in (
            (layout.ROBOTS, rr.Points3D.columns(positions=xyz)),
            (layout.HEADINGS, rr.Arrows3D.columns(origins=xyz, vectors=heading)),
            (layout.DESIRED, rr.Points3D.columns(positions=desired)),
            (layout.SAFETY_DISCS, rr.Ellipsoids3D.columns(centers=xyz)),
            (layout.SENSING_DISCS, rr.Ellipsoids3D.columns(centers=xyz)),
        ):
            rec.send_columns(path, indexes=[times], columns=columns.partition(per_row))

        rec.set_time(layout.TIMELINE, duration=float(t[-1]))
        trail = np.stack([*self._trail, buffer.xy[-1]], axis=0)
        trail = np.concatenate([trail, np.zeros((*trail.shape[:2], 1))], axis=2)
        # every robot's strip in one batch, robot i's a slice: what LineStrips3D([strip]) logs
        strips = rr.components.LineStrip3DBatch(list(trail.transpose(1, 0, 2))).as_arrow_array()
        for i in range(n):
            rec.log(self._trail_paths[i], [_Column(strips.slice(i, 1), _STRIPS)])
        ref = np.stack([*self._trail_ref, buffer.reference[-1, :2]], axis=0)
        ref = np.column_stack([ref, np.zeros(len(ref))])
        rec.log(layout.REFERENCE_TRAIL, rr.LineStrips3D([ref], colors=[[40, 40, 40]]))
        buffer.clear()
        self._flushes += 1

    # -- the end -------------------------------------------------------------------------

    def close(self, *, status: str, reason: str | None) -> None:
        """Flush, log the final status, write the footer, rename the file to its final name."""
        if self._closed:
            raise RuntimeError("Recorder.close called twice")
        if status not in STATUSES:
            raise ValueError(f"status must be one of {', '.join(STATUSES)}, got {status!r}")
        if self._last is not None:
            t, series = self._last
            self._record(t, series() if callable(series) else series)
            self._last = None
        self._flush()
        t_end = self._last_t if self._last_t is not None else 0.0
        text = status if reason is None else f"{status}: {reason}"
        self.log_event(t_end, "status", text)
        final = {"status": status, "reason": reason, "ticks": self._ticks, "samples": self._samples}
        self._rec.log(layout.META_STATUS, rr.TextDocument(json.dumps(final)), static=True)
        self._closed = True
        try:
            self._rec.flush(timeout_sec=FLUSH_TIMEOUT_S)
        except RuntimeError as err:  # the file sink failed (a full disk …) or a live viewer left
            if not self._live:
                self._file.discard()
                raise WriteError(
                    f"{self._path}: the recording could not be written "
                    f"({' '.join(str(err).split())}); nothing was replaced"
                ) from None
            warnings.warn(f"live viewer: {err}", RuntimeWarning, stacklevel=2)
        self._rec.disconnect()
        if not is_complete(self._file.writer_path):  # the footer's write failed
            self._file.discard()
            raise WriteError(
                f"{self._path}: the recording could not be written completely "
                "(a full disk?); nothing was replaced"
            )
        if self._flushes > 1:  # one flush is one chunk per entity already
            self._file = compacted(self._file)
        self._file.commit()

    @property
    def path(self) -> Path:
        return self._path

    @property
    def samples(self) -> int:
        """The number of samples recorded so far."""
        return self._samples

    def __enter__(self) -> Recorder:
        return self

    def __exit__(self, exc_type: object, exc: BaseException | None, tb: object) -> None:
        if self._closed:
            return
        if exc is None:
            self.close(status="completed", reason=None)
        elif isinstance(exc, KeyboardInterrupt):
            self.close(status="interrupted", reason="KeyboardInterrupt")
        else:
            self.close(status="failed", reason=f"{type(exc).__name__}: {exc}")
