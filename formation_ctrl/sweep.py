"""``formation-ctrl sweep``: one scenario over seeds and a grid of parameter values.

    formation-ctrl sweep SCENARIO.yaml --seeds 100 [--set gains.k0=0.05,0.1 ...]
                         [--workers N] [--ray ADDRESS|auto|local] [-o results.csv]
                         [--record DIR] [--horizon S] [--plant KIND]

Every combination of the ``--set`` values (YAML paths into the scenario file, values
comma-separated — a comma inside [..] or {..} belongs to the value — and read as YAML)
is validated through the scenario loader before any run
starts — a bad one stops the sweep with one line naming it. Each (combination, seed) is
one run (the seed draws the initial headings); runs go to a local process pool
(:class:`concurrent.futures.ProcessPoolExecutor`, ``--workers``) or to Ray (``--ray``:
a cluster address, ``auto`` for the running cluster, ``local`` to start one here with
``--workers`` CPUs; ``pip install formation-ctrl[ray]``). Each run's recording is read
back and summarised by :func:`formation_ctrl.recording.metrics.summarize` (the ``inspect``
metrics); recordings are kept in ``--record DIR`` (written as ``formation-ctrl run`` writes
them) or written to a temporary directory and deleted — flushed once
(:func:`single_flush_s`), so that nothing is left to compact. Each pool worker imports the
package and loads numba's compiled code once and serves runs until the sweep ends. The
table has one row per run (CSV with ``-o``), and a summary is printed: completed and
collision-free fractions, and the settle-time distribution.

Outputs are checked before any run (``-o`` and every ``--record`` file: folder, name,
an existing file needs ``--force``) and written by :mod:`formation_ctrl.safe_write`. A
run that raises in its worker is a row with status ``failed`` and the reason; SIGINT
ends the sweep with the rows finished so far (exit 130), the CSV written.
"""

from __future__ import annotations

import copy
import csv
import io
import itertools
import math
import os
import pickle
import re
import signal
import tempfile
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from formation_ctrl.errors import ConfigError, FormationCtrlError
from formation_ctrl.recording.metrics import SUMMARY_KEYS, summarize
from formation_ctrl.safe_write import check_output, write_bytes
from formation_ctrl.scenario import load_scenario_text
from formation_ctrl.scenario.yaml_io import parse_value, parse_yaml, read_text

_ONE_THREAD = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
"""Workers run with one BLAS/OpenMP thread unless the user chose otherwise: the workers
are the parallelism (as for the controller processes of formation_ctrl.nodes)."""


@dataclass(frozen=True)
class Setting:
    """One ``--set PATH=V1,V2``: a dotted YAML ``path`` (list items by index) and values."""

    path: str
    values: tuple[Any, ...]


@dataclass(frozen=True)
class Job:
    """One run of a sweep: the scenario ``text`` with ``overrides`` applied, and a seed."""

    run: int
    overrides: tuple[tuple[str, Any], ...]
    seed: int
    text: str
    source: str
    base_dir: str
    horizon: float | None
    plant: str | None
    record: str | None
    force: bool = False


def _split_top_level(raw: str) -> list[str]:
    """Split at the commas outside YAML flow brackets: ``"[0, 1],null"`` -> two values."""
    parts, depth, start = [], 0, 0
    for k, ch in enumerate(raw):
        depth += (ch in "[{") - (ch in "]}")
        if ch == "," and depth == 0:
            parts.append(raw[start:k])
            start = k + 1
    return [*parts, raw[start:]]


def parse_setting(arg: str) -> Setting:
    """``"gains.k0=0.05,0.1"`` -> Setting("gains.k0", (0.05, 0.1)); ConfigError if malformed."""
    path, sep, raw = arg.partition("=")
    path = path.strip()
    if not sep or not path or not raw.strip() or any(not p for p in path.split(".")):
        raise ConfigError(f"--set {arg!r}: expected PATH=VALUE[,VALUE...], e.g. gains.k0=0.05,0.1")
    values = tuple(parse_value(v, f"--set {path}") for v in _split_top_level(raw))
    return Setting(path, values)


def apply_override(data: dict, path: str, value: Any) -> None:
    """Set ``data[path]`` for a dotted ``path`` (integers index lists); ConfigError if the
    path runs through something that is neither a mapping nor a list."""
    keys = path.split(".")
    node: Any = data
    for depth, key in enumerate(keys):
        last = depth == len(keys) - 1
        where = ".".join(keys[: depth + 1])
        if isinstance(node, dict):
            if last:
                node[key] = value
            else:
                node = node.setdefault(key, {})
        elif isinstance(node, list) and key.isdigit() and int(key) < len(node):
            if last:
                node[int(key)] = value
            else:
                node = node[int(key)]
        else:
            raise ConfigError(
                f"--set {path}: {where} is not in the scenario (no mapping or list item there)"
            )


def combinations(settings: list[Setting]) -> list[tuple[tuple[str, Any], ...]]:
    """Every combination of the settings' values, the last setting varying fastest."""
    grids = [[(s.path, v) for v in s.values] for s in settings]
    return [tuple(c) for c in itertools.product(*grids)]


def _label(overrides: tuple[tuple[str, Any], ...]) -> str:
    return ", ".join(f"{p}={v}" for p, v in overrides) or "the scenario as written"


def scenario_text(base: dict, overrides: tuple[tuple[str, Any], ...]) -> str:
    """The scenario file with ``overrides`` applied, as YAML text (a comment names them)."""
    data = copy.deepcopy(base)
    for path, value in overrides:
        apply_override(data, path, value)
    return f"# formation-ctrl sweep: {_label(overrides)}\n" + yaml.safe_dump(data, sort_keys=False)


def plan(
    scenario: Path,
    settings: list[Setting],
    seeds: Iterable[int],
    horizon: float | None = None,
    plant: str | None = None,
    record: Path | None = None,
    force: bool = False,
) -> list[Job]:
    """The jobs of a sweep, every combination validated (scenario loader and resolve) first:
    a bad one raises ConfigError naming it; so does a recording in ``record`` that exists
    (unless ``force``)."""
    base = parse_yaml(read_text(scenario), str(scenario))
    seeds = list(seeds)
    jobs: list[Job] = []
    for overrides in combinations(settings):
        text = scenario_text(base, overrides)
        try:
            load_scenario_text(text, str(scenario), scenario.parent).resolve(
                seed=seeds[0], plant=plant, horizon=horizon
            )
        except ConfigError as err:
            raise ConfigError(f"sweep: {_label(overrides)}: {err}") from None
        for seed in seeds:
            run = len(jobs)
            path = None
            if record is not None:
                path = str(
                    check_output(
                        record / recording_name(run, overrides, seed),
                        force=force,
                        option="--record",
                    )
                )
            jobs.append(
                Job(
                    run,
                    overrides,
                    seed,
                    text,
                    str(scenario),
                    str(scenario.parent),
                    horizon,
                    plant,
                    path,
                    force,
                )
            )
    return jobs


def recording_name(run: int, overrides: tuple[tuple[str, Any], ...], seed: int) -> str:
    """The file name of a run's recording, with its parameter values and seed:
    ``run_00002_gains.k=2.0_seed1.rrd`` (characters other than letters, digits and ``.=-``
    become ``_``)."""
    parts = [f"run_{run:05d}", *(f"{path}={value}" for path, value in overrides), f"seed{seed}"]
    return re.sub(r"[^A-Za-z0-9.=-]+", "_", "_".join(parts)) + ".rrd"


def seeds_matter(
    scenario: Path, seeds: list[int], horizon: float | None = None, plant: str | None = None
) -> bool:
    """Whether two of ``seeds`` give different runs of ``scenario``: the seed draws the
    initial headings (unless the file gives them) and the sensing noise and losses."""
    if len(seeds) < 2:
        return True
    sc = load_scenario_text(read_text(scenario), str(scenario), scenario.parent)
    a, b = (sc.resolve(seed=seed, plant=plant, horizon=horizon) for seed in seeds[:2])
    s = a.sensing
    noisy = s.position_sigma > 0 or s.heading_sigma > 0 or s.loss_probability > 0
    return noisy or not np.array_equal(a.pose0, b.pose0)


def single_flush_s(horizon: float, rate_hz: float) -> float:
    """A recorder flush period [simulated s] that holds every sample of a run of
    ``horizon`` s recorded at ``rate_hz`` (the first tick, one per period, the last tick:
    at most ``horizon * rate_hz + 2``), so that it flushes once, at its close, up to the
    recorder's memory cap (large teams): a recording flushed once has one chunk per entity
    and is not compacted (``rerun rrd optimize``, a process per run) when it is closed.
    Its values are those of a recording flushed every 10 s; only the viewer's trails are
    logged at the end only, which is why kept recordings are not written this way."""
    return horizon + 2.0 / rate_hz


def run_job(job: Job) -> dict:
    """Run one job and return its row: run, seed, the overrides, wall_s, the summary."""
    from formation_ctrl.recording.reader import read_recording
    from formation_ctrl.runner.run import run_scenario

    sc = load_scenario_text(job.text, job.source, job.base_dir).resolve(
        seed=job.seed, plant=job.plant, horizon=job.horizon
    )
    row: dict[str, Any] = {"run": job.run, "seed": job.seed, **dict(job.overrides)}
    with tempfile.TemporaryDirectory(prefix="formation_ctrl_sweep_") as tmp:
        if job.record is not None:
            path, flush = Path(job.record), None
        else:
            path, flush = Path(tmp) / "run.rrd", single_flush_s(sc.horizon, sc.record.rate)
        outcome = run_scenario(sc, path, force=job.force, flush_every_s=flush)
        summary = summarize(read_recording(path))
    row["wall_s"] = round(outcome.wall_s, 3)
    pair = summary.get("min_gap_pair")
    summary["min_gap_pair"] = None if pair is None else "-".join(pair)
    row.update(summary)
    return row


def failed_row(job: Job, reason: str) -> dict:
    """The row of a run that raised instead of ending with a recording."""
    row: dict[str, Any] = {"run": job.run, "seed": job.seed, **dict(job.overrides)}
    row.update(dict.fromkeys(SUMMARY_KEYS))
    row.update(status="failed", stop_reason=" ".join(reason.split()))
    return row


def _ignore_sigint() -> None:
    """Pool workers leave SIGINT to the run they execute (it ends it as ``interrupted``,
    :mod:`formation_ctrl.runner.run`) instead of dying between runs."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _pool(jobs: list[Job], workers: int) -> Iterator[dict]:
    for key, value in _ONE_THREAD.items():
        os.environ.setdefault(key, value)  # inherited by the workers (spawned below)
    import multiprocessing

    pool = ProcessPoolExecutor(
        max_workers=workers,
        initializer=_ignore_sigint,
        mp_context=multiprocessing.get_context("spawn"),
    )
    try:
        futures = {pool.submit(run_job, job): job for job in jobs}
        for future in as_completed(futures):
            try:
                yield future.result()
            except (FormationCtrlError, BrokenProcessPool, pickle.PickleError) as err:
                yield failed_row(futures[future], f"{type(err).__name__}: {err}")
    finally:  # also on KeyboardInterrupt: runs not started are cancelled
        pool.shutdown(wait=True, cancel_futures=True)


_LOOPBACK = ("127.0.0.1", "::1", "localhost")


def _ray(jobs: list[Job], address: str, workers: int) -> Iterator[dict]:
    if address == "local":  # read when ray is imported: nodes listen on 127.0.0.1 only
        os.environ["RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"] = "0"
        os.environ.setdefault("RAY_AUTH_MODE", "token")
    try:
        import ray
    except ImportError:
        raise ConfigError("--ray needs Ray: pip install 'formation-ctrl[ray]'") from None
    started = not ray.is_initialized()
    if started:
        env = {"env_vars": dict(_ONE_THREAD)}
        if address == "local":
            ray.init(
                num_cpus=workers, include_dashboard=False, runtime_env=env, log_to_driver=False
            )
        else:
            ray.init(address=address, runtime_env=env, log_to_driver=False)
    try:
        if address == "local" and ray.util.get_node_ip_address() not in _LOOPBACK:
            raise ConfigError(
                f"--ray local: the Ray instance listens on "
                f"{ray.util.get_node_ip_address()}, not on the loopback "
                "interface only; refused (was ray imported before?)"
            )
        remote = ray.remote(num_cpus=1)(run_job)
        pending = {remote.remote(job): job for job in jobs}
        while pending:
            done, _ = ray.wait(list(pending), num_returns=1)
            job = pending.pop(done[0])
            try:
                yield ray.get(done[0])
            except ray.exceptions.RayError as err:
                cause = getattr(err, "cause", None) or err
                yield failed_row(job, f"{type(cause).__name__}: {cause}")
    finally:
        if started:
            ray.shutdown()


def run_sweep(
    jobs: list[Job],
    workers: int = 1,
    ray_address: str | None = None,
    on_row: Callable[[dict], None] | None = None,
) -> list[dict]:
    """Run ``jobs`` (pool of ``workers`` processes, or Ray); rows in job order. A
    KeyboardInterrupt is raised as :class:`SweepInterrupted` carrying the rows finished."""
    rows = _ray(jobs, ray_address, workers) if ray_address else _pool(jobs, workers)
    out: list[dict] = []
    try:
        for row in rows:
            out.append(row)
            if on_row is not None:
                on_row(row)
    except KeyboardInterrupt:
        rows.close()  # the pool's shutdown: runs not started are cancelled
        raise SweepInterrupted(sorted(out, key=lambda r: r["run"])) from None
    return sorted(out, key=lambda r: r["run"])


class SweepInterrupted(KeyboardInterrupt):
    """SIGINT during a sweep; ``rows``: those of the runs finished before it."""

    def __init__(self, rows: list[dict]) -> None:
        super().__init__(f"{len(rows)} runs finished")
        self.rows = rows


def columns(settings: list[Setting]) -> list[str]:
    """CSV columns: run, seed, the --set paths, wall_s, then the inspect metrics."""
    return ["run", "seed", *[s.path for s in settings], "wall_s", *SUMMARY_KEYS]


def csv_text(rows: list[dict], header: list[str]) -> str:
    """The table as CSV text (empty cells for None)."""
    text = io.StringIO(newline="")
    writer = csv.DictWriter(text, fieldnames=header, extrasaction="ignore")
    writer.writeheader()
    for row in rows:
        writer.writerow({k: ("" if row.get(k) is None else row.get(k)) for k in header})
    return text.getvalue()


def write_csv(rows: list[dict], path: Path, header: list[str], force: bool = False) -> None:
    """The table to ``path`` through :mod:`formation_ctrl.safe_write`."""
    write_bytes(path, csv_text(rows, header).encode("utf-8"), force=force)


def summary(rows: list[dict]) -> dict:
    """Completed and collision-free fractions (no MuJoCo contact; and no safety-disc
    violation either: ``safe``), and settle-time quantiles over the runs that settled."""
    n = len(rows)
    settle = np.array([r["settle_time_s"] for r in rows if r["settle_time_s"] is not None])
    q = dict(
        zip(
            ("p05", "p25", "median", "p75", "p95"),
            np.quantile(settle, [0.05, 0.25, 0.5, 0.75, 0.95]).tolist()
            if settle.size
            else [math.nan] * 5,
            strict=True,
        )
    )
    return {
        "runs": n,
        "completed": sum(r["status"] == "completed" for r in rows) / n,
        "collision_free": sum(r["contacts"] == 0 for r in rows) / n,
        "safe": sum(r["contacts"] == 0 and r["safety_violations"] == 0 for r in rows) / n,
        "settled": settle.size / n,
        "settle_time_s": q,
    }


def format_summary(s: dict) -> str:
    """The summary as two lines; the settle-time quantiles ``-`` when no run settled."""
    q = s["settle_time_s"]
    settle = (
        "-"
        if math.isnan(q["median"])
        else (
            f"median {q['median']:.3g}, quartiles {q['p25']:.3g}-{q['p75']:.3g}, "
            f"5-95% {q['p05']:.3g}-{q['p95']:.3g}"
        )
    )
    return (
        f"{s['runs']} runs: completed {s['completed']:.0%}, collision-free "
        f"{s['collision_free']:.0%} (no contact), safe {s['safe']:.0%} (no contact, no "
        f"safety-disc violation), settled {s['settled']:.0%}\n"
        f"settle time [s] (settled runs): {settle}"
    )
