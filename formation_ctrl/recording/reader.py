"""Read a run's ``.rrd`` file back into numpy arrays, with Rerun's RRD reader.

The reader is ``rerun_bindings.RrdReaderInternal``, the native object that
``rerun.chunk.RrdReader`` (and its store, stream and chunk) wrap one to one: importing
``rerun.chunk`` imports all of ``rerun`` (its blueprint and archetype classes, ≈ 0.4 s
CPU, half of ``formation-ctrl inspect``, docs/performance.md), the native module alone
≈ 0.01 s. Rerun is pinned to one minor version in pyproject.toml, where that API holds.

Everything comes from the recording itself (no side file): the static JSON at
``/meta/info`` and ``/meta/status``, the scenario text, and the time series under
``/metrics`` and ``/world``.
"""

from __future__ import annotations

import json
import os
import warnings
from collections import defaultdict
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pyarrow as pa
from rerun_bindings import RrdReaderInternal

from formation_ctrl.errors import ConfigError
from formation_ctrl.recording import layout
from formation_ctrl.recording.obstacles import world_from_info
from formation_ctrl.recording.text import escaped
from formation_ctrl.world import StaticWorld

_SCALARS = "Scalars:scalars"
_POSITIONS = "Points3D:positions"
_TEXT_DOC = "TextDocument:text"
_TEXT_LOG = "TextLog:text"


class RecordingError(ConfigError):
    """A recording that cannot be read: missing, truncated, corrupt, or not one of ours."""


@dataclass(frozen=True)
class Event:
    """A one-line event of a run at time ``t`` [s]: ``kind`` (``stop``, ``status`` …), text."""

    t: float
    kind: str
    message: str


@dataclass(frozen=True)
class RecordingData:
    """A run read back: time on axis 0, robot on axis 1 (T samples, N robots).

    ``pose`` x, y come from ``/world/robots`` (float32 in Rerun, ≈ 1e-5 m at 100 m) and
    phi = phi_od + heading_error (float64). Team series marked "window" in ``layout``
    cover every control tick since the previous sample. ``distances`` (T, N, N): row i is
    nan for a robot that records no distances (teams above ``layout.ALL_DISTANCES_MAX``
    record the focus robot's only). ``world``: the run's static obstacles (empty if none).
    ``theta_hat`` (T, N, 8) is None for a controller that records no estimates;
    ``theta_true`` (N, 8) None when unknown. ``controller`` and ``safety`` name ->
    (T, N, w): the controller's series and the safety filter's (empty without one).
    """

    path: Path
    scenario: str
    scenario_text: str
    version: str
    plant: str
    names: tuple[str, ...]
    R_lo: np.ndarray
    R_hi: np.ndarray
    offsets: np.ndarray
    focus_robot: int
    rate_hz: float
    extra: dict[str, str]
    status: str | None
    stop_reason: str | None
    ticks: int | None
    theta_true: np.ndarray | None
    events: tuple[Event, ...]
    time: np.ndarray
    pose: np.ndarray
    vel: np.ndarray
    tau: np.ndarray
    tau_requested: np.ndarray
    q_od: np.ndarray
    phi_od: np.ndarray
    q_d: np.ndarray
    position_error: np.ndarray
    heading_error: np.ndarray
    distances: np.ndarray
    slip: np.ndarray
    saturated: np.ndarray
    team: dict[str, np.ndarray]
    controller: dict[str, np.ndarray]
    safety: dict[str, np.ndarray]

    @property
    def theta_hat(self) -> np.ndarray | None:
        """(T, N, 8) the paper's law's estimates (its ``theta_hat`` series), or None for a
        controller that records none."""
        return self.controller.get("theta_hat")

    @property
    def alpha(self) -> np.ndarray | None:
        """(T, N, 3) alpha_phi, alpha_v, alpha_w of the paper's law, or None."""
        return self.controller.get("alpha")

    world: StaticWorld = field(default_factory=StaticWorld)

    @property
    def n(self) -> int:
        return len(self.names)


def _one_line(error: BaseException) -> str:
    text = " ".join(str(error).split())
    return text if len(text) <= 200 else text[:197] + "..."


@dataclass
class _Column:
    times: list[np.ndarray]
    values: list[np.ndarray]


def _list_values(column: pa.Array, width: int | None) -> np.ndarray:
    """A list<…> Arrow column as (rows, width) float64 (nested lists flattened)."""
    rows = len(column)
    flat = column.flatten()
    while pa.types.is_list(flat.type) or pa.types.is_fixed_size_list(flat.type):
        flat = flat.flatten()
    values = flat.to_numpy(zero_copy_only=False).astype(float)
    return values.reshape(rows, -1 if width is None else width)


@contextmanager
def _reader(path: Path) -> Iterator[tuple[RrdReaderInternal, bool]]:
    """Rerun's reader of ``path`` and whether the file ends with its footer (reads the
    footer only: ≈ 0.5 ms whatever the size). Rerun takes UTF-8 paths only: a path that
    is not (a non-UTF-8 file name) is opened here and given as ``/proc/self/fd/N``."""
    fd = None
    name = os.fspath(path)
    try:
        name.encode("utf-8")
    except UnicodeEncodeError:
        fd = os.open(path, os.O_RDONLY)
        name = f"/proc/self/fd/{fd}"
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            reader = RrdReaderInternal(name)
        yield reader, not any("no footer" in str(w.message) for w in caught)
    finally:
        if fd is not None:
            os.close(fd)


def is_complete(path: Path) -> bool:
    """Whether ``path`` is a whole Rerun recording (its footer written): what the
    recorder checks before it publishes a file (a full disk can cut the footer off)."""
    try:
        with _reader(path) as (_, complete):
            return complete
    except Exception:  # the Rerun bindings raise RuntimeError, OSError, ValueError …
        return False


def _load(path: Path) -> tuple[dict[str, str], dict[str, _Column], list[Event]]:
    """Static texts by entity path, temporal numeric columns by entity path, events."""
    with _reader(path) as (reader, complete):
        return _contents(path, reader, complete)


def _contents(
    path: Path, reader: RrdReaderInternal, complete: bool
) -> tuple[dict[str, str], dict[str, _Column], list[Event]]:
    if not complete:
        raise RecordingError(
            f"{path}: incomplete recording (no footer: truncated, or a run still being written)"
        )
    recordings = [entry for entry in reader.store_entries() if entry.kind == "recording"]
    if not recordings:
        raise RecordingError(f"{path}: the file holds no recording")
    store = reader.store(store=recordings[0])
    texts: dict[str, str] = {}
    columns: dict[str, _Column] = defaultdict(lambda: _Column([], []))
    events: list[Event] = []
    for chunk in store.stream():
        batch = chunk.to_record_batch()
        names = batch.schema.names
        entity = chunk.entity_path
        if chunk.is_static:
            if _TEXT_DOC in names:
                texts[entity] = batch.column(_TEXT_DOC)[-1][0].as_py()
            continue
        if layout.TIMELINE not in names:
            continue
        # whole nanoseconds / 1e9 is the double nearest the decimal time: 60 s reads 60.0
        # (times 1e-9 read 60.00000000000001)
        times = batch.column(layout.TIMELINE).cast(pa.int64()).to_numpy() / 1e9
        if entity == layout.EVENTS and _TEXT_LOG in names:
            for t, text in zip(times, batch.column(_TEXT_LOG).to_pylist(), strict=True):
                kind, _, message = text[0].partition(": ")
                events.append(Event(float(t), kind, message))
        for component in (_SCALARS, _POSITIONS):
            if component in names:
                columns[entity].times.append(times)
                columns[entity].values.append(_list_values(batch.column(component), None))
    events.sort(key=lambda event: event.t)
    return texts, columns, events


def _json(texts: dict[str, str], entity: str, path: Path) -> dict:
    """The JSON object logged at ``entity``; RecordingError if missing, not JSON, nested
    too deep, or not an object."""
    try:
        value = json.loads(texts[entity])
    except (KeyError, ValueError, RecursionError) as error:
        message = f"{path}: not a formation_ctrl recording (no valid {entity})"
        raise RecordingError(message) from error
    if not isinstance(value, dict):
        raise RecordingError(
            f"{path}: not a formation_ctrl recording ({entity} is a JSON "
            f"{type(value).__name__}, not an object)"
        )
    return value


class _Series:
    """Stitches the chunks of each entity in time order onto one common time axis."""

    def __init__(self, path: Path, columns: dict[str, _Column], master: str) -> None:
        self._path = path
        self._columns = columns
        self.time, _ = self._stitch(master)

    def _stitch(self, entity: str) -> tuple[np.ndarray, np.ndarray]:
        column = self._columns[entity]
        times = np.concatenate(column.times)
        widths = {v.shape[1] for v in column.values}
        if len(widths) != 1:
            raise RecordingError(f"{self._path}: {entity} changes its width over time")
        order = np.argsort(times, kind="stable")
        return times[order], np.concatenate(column.values)[order]

    def get(self, entity: str, width: int) -> np.ndarray:
        if entity not in self._columns:
            raise RecordingError(f"{self._path}: {entity} is missing")
        times, values = self._stitch(entity)
        if values.shape[1] != width or not np.array_equal(times, self.time):
            raise RecordingError(
                f"{self._path}: {entity} does not line up with the recording's samples "
                f"({values.shape[0]} x {values.shape[1]}, expected {self.time.size} x {width})"
            )
        return values

    def width(self, entity: str) -> int:
        """The number of values per sample of ``entity``."""
        return int(self._columns[entity].values[0].shape[1])


def read_recording(path: str | Path) -> RecordingData:
    """Read a ``.rrd`` written by ``Recorder``; ``RecordingError`` (one line) if it cannot."""
    path = Path(path)
    if not path.is_file():
        raise RecordingError(f"{path}: no such recording file")
    try:
        texts, columns, events = _load(path)
    except RecordingError:
        raise
    except Exception as error:  # the Rerun bindings raise ValueError, OSError, IOError …
        raise RecordingError(
            f"{path}: not a readable Rerun recording ({_one_line(error)})"
        ) from error
    info = _json(texts, layout.META_INFO, path)
    if info.get("format") != layout.FORMAT_NAME:
        raise RecordingError(f"{path}: not a formation_ctrl recording")
    if info.get("format_version") != layout.FORMAT_VERSION:
        raise RecordingError(
            f"{path}: recording format version "
            f"{escaped(repr(info.get('format_version')))[:40]}; this "
            f"formation_ctrl reads version {layout.FORMAT_VERSION}"
        )
    status = _json(texts, layout.META_STATUS, path) if layout.META_STATUS in texts else {}
    try:
        return _data(path, texts, columns, events, info, status)
    except (KeyError, TypeError, ValueError, IndexError, RecursionError) as error:
        raise RecordingError(
            f"{path}: not a formation_ctrl recording (malformed: "
            f"{type(error).__name__}: {_one_line(error)})"
        ) from None


def _data(
    path: Path,
    texts: dict[str, str],
    columns: dict[str, _Column],
    events: list[Event],
    info: dict,
    status: dict,
) -> RecordingData:
    """The recording's arrays from what :func:`_load` read and its checked JSON."""
    names = tuple(info["names"])
    n = len(names)
    master = f"{layout.TEAM}/{layout.MIN_GAP.name}"
    if master not in columns:
        ended = status.get("status", "unknown")
        if status.get("reason"):
            ended += f": {status['reason']}"
        raise RecordingError(f"{path}: the run recorded no samples (status {ended})")
    series = _Series(path, columns, master)
    T = series.time.size

    def robot(name: str, width: int) -> np.ndarray:
        return np.stack(
            [series.get(f"{layout.robot_metrics(i)}/{name}", width) for i in range(n)], axis=1
        )

    reference = series.get(layout.REFERENCE, 3)
    heading_error = robot(layout.HEADING_ERROR.name, 1)[:, :, 0]
    xy = series.get(layout.ROBOTS, 3 * n).reshape(T, n, 3)[:, :, :2]
    pose = np.concatenate([xy, (reference[:, 2:3] + heading_error)[:, :, None]], axis=2)
    focus = int(info["focus_robot"])
    distances = np.full((T, n, n), np.nan)  # nan: rows of robots that record no distances
    for i in range(n):
        entity = f"{layout.robot_metrics(i)}/{layout.DISTANCE}"
        if i in layout.distance_robots(n, focus):
            distances[:, i, [j for j in range(n) if j != i]] = series.get(entity, n - 1)
            distances[:, i, i] = 0.0

    def group(name: str) -> dict[str, np.ndarray]:  # controller/NAME or safety/NAME
        prefix = f"{layout.robot_metrics(0)}/{name}/"
        found = sorted(e[len(prefix) :] for e in columns if e.startswith(prefix))
        return {k: robot(f"{name}/{k}", series.width(prefix + k)) for k in found}

    theta_true = (
        np.asarray(json.loads(texts[layout.META_THETA_TRUE]))
        if layout.META_THETA_TRUE in texts
        else None
    )
    return RecordingData(
        path=path,
        scenario=info["scenario"],
        scenario_text=texts.get(layout.SCENARIO_DOC, ""),
        version=info["version"],
        plant=info["plant"],
        names=names,
        R_lo=np.asarray(info["R_lo"], dtype=float),
        R_hi=np.asarray(info["R_hi"], dtype=float),
        offsets=np.asarray(info["offsets"], dtype=float),
        focus_robot=int(info["focus_robot"]),
        rate_hz=float(info["rate_hz"]),
        extra=dict(info.get("extra", {})),
        status=status.get("status"),
        stop_reason=status.get("reason"),
        ticks=status.get("ticks"),
        theta_true=theta_true,
        events=tuple(events),
        time=series.time,
        pose=pose,
        vel=robot(layout.VARPI.name, 2),
        tau=robot(layout.TAU.name, 2),
        tau_requested=robot(layout.TAU_REQUESTED.name, 2),
        q_od=reference[:, :2],
        phi_od=reference[:, 2],
        q_d=series.get(layout.DESIRED, 3 * n).reshape(T, n, 3)[:, :, :2],
        position_error=robot(layout.POSITION_ERROR.name, 2),
        heading_error=heading_error,
        distances=distances,
        slip=robot(layout.SLIP.name, 1)[:, :, 0],
        saturated=robot(layout.SATURATED.name, 1)[:, :, 0] > 0.5,
        team={s.name: series.get(f"{layout.TEAM}/{s.name}", s.width) for s in layout.TEAM_SERIES},
        controller=group(layout.CONTROLLER),
        safety=group(layout.SAFETY),
        world=world_from_info(info.get("world")),
    )
