"""Speed and scale of formation_ctrl on the machine it runs on (benchmarks/README.md).

    python benchmarks/bench.py [--horizon 60] [--sizes 10,30,100,300,1000]
                               [--scaling-horizon 10] [--set PATH=VALUE ...]
                               [--versus PATH=VALUE] [--json OUT.json]

1. correctness: the reference runs of benchmarks/reference.py against tests/data (1e-9);
2. the paper's team on MuJoCo (scenarios/paper_fig4_physical.yaml, recording on): wall,
   real-time factor, per-stage breakdown (``compiled``: the ticks of
   formation_ctrl.runner.fast_loop, their physics included), and the ratio to bare
   physics — the torques of the run replayed with the same ``mj_step`` calls on the same
   compiled world, in the same process right after the run;
3. the same team with one process per robot (``--processes``), as a ratio to two
   in-process twins: the run as it is (compiled ticks where eligible) and the same run
   with the Python tick at every tick (``fast_loop`` off);
4. scaling: generated grid teams (each robot hears its 4 grid neighbours), a line
   reference, benign gains; each N in its own process (so peak memory is per N), with
   its per-stage breakdown; the exponent of loop wall time vs N by least squares on log-log;
5. the ideal run (scenarios/paper_fig4_ideal.yaml: the ideal plant under continuous-time
   control, DOP853 at 1e-10): wall and CPU time, and the metrics issue 14 holds it to;
   then the whole command (``formation-ctrl run``, start-up included, what issue 14's
   ≤ 10 s is about) in a fresh process: its wall and CPU time;
6. a sweep (``formation-ctrl sweep``'s own code, :func:`formation_ctrl.sweep.plan` and
   :func:`~formation_ctrl.sweep.run_sweep`) of the paper's team over ``--sweep-seeds``
   seeds of ``--sweep-horizon`` s with one worker per core: its wall time against
   (seeds x the bare physics of one run) / cores, the ratio issue 14 asks for (and the
   same in CPU time), and the fixed costs of a run in a fresh process, as a pool worker
   meets them: process start and imports, numba's cache loaded on the first run, the
   world, the recorder opened, the loop, the recorder closed, the recording read back,
   the row;
7. what batching would buy (``batch``): K copies of the paper's team in one world, 100 m
   apart (out of each other's sensing and contact), one law call and one ``mj_step`` per
   tick for all (``--batch-sizes``, ``--batch-horizon``): loop / bare physics and CPU per
   team against K = 1 — a cost measurement of the route, not a sweep (the K·N headings
   drawn from one seed, the team series over all K);
8. with ``--versus PATH=VALUE``: the paper's team over ``--processes-horizon`` as written
   and with that one setting changed, alternated ``--rounds`` times in this process, and
   the ratio of their loop times (an A/B of one option measured in one run).

``--set PATH=VALUE`` (the syntax of ``formation-ctrl sweep --set``, one value) changes
every scenario the benchmark runs, e.g. ``--set controller.params.backend=numpy`` or
``--set plant.kind=mujoco_planar``.

Every timing is one run on a machine that may be shared: compare the ratios (taken in the
same process, seconds apart), not the absolute times, across machines. Each run also
gives its CPU times (``time.process_time``: the run, and the replay per repeat) and their
ratio, (run CPU - setup CPU) / physics CPU, steadier than wall time on a loaded machine.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml

sys.path.insert(0, str(Path(__file__).resolve().parent))

import reference
from timings import STAGES, numba_dispatch, replay_physics, timed_attributes, timed_call, timed_run

import formation_ctrl.recording.reader as reader_module
import formation_ctrl.runner.run as run_module
import formation_ctrl.sweep as sweep_module
from formation_ctrl.errors import ConfigError
from formation_ctrl.recording.metrics import summarize
from formation_ctrl.recording.reader import read_recording
from formation_ctrl.runner.run import run_scenario
from formation_ctrl.scenario import load_scenario_text
from formation_ctrl.scenario.yaml_io import parse_yaml, read_text
from formation_ctrl.sweep import (
    Setting,
    apply_override,
    columns,
    csv_text,
    parse_setting,
    plan,
    run_job,
    run_sweep,
)

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "scenarios" / "paper_fig4_physical.yaml"
IDEAL = ROOT / "scenarios" / "paper_fig4_ideal.yaml"
IDEAL_METRICS = {
    "min_gap_m": 0.3965,
    "settle_time_s": 35.24,
    "final_position_error_m": 0.030,
    "final_heading_error_rad": 0.0040,
}
"""The ideal run's figures of issue 14 (as ``formation-ctrl inspect`` rounds them)."""
GRID_SPACING = 4.5  # m: 4 neighbours inside R_hi = 6 m (diagonals at 6.36 m)


def grid_scenario(n: int, horizon: float) -> str:
    """A team of ``n`` on a square grid, GRID_SPACING apart (offsets = the grid), starting
    0.4 m behind and 0.3 m beside its places at the reference speed, following a line."""
    columns = math.ceil(math.sqrt(n))
    return f"""\
name: grid_{n}
description: generated by benchmarks/bench.py, {n} robots on a grid following a line
seed: 0
horizon: {horizon}
team:
  count: {n}
  model: diffdrive/diffdrive.xml
  R_lo: 1.8
  R_hi: 6.0
  positions: {{generator: grid, columns: {columns}, spacing: {GRID_SPACING},
              row_spacing: {GRID_SPACING}, origin: [-0.4, 0.3]}}
  headings: {{mode: explicit, values: {[0.0] * n}}}
  omega0: [6.6667, 6.6667]
  theta_hat0: {{fraction: 1.0}}
formation:
  offsets: {{generator: grid, columns: {columns}, spacing: {GRID_SPACING},
            row_spacing: {GRID_SPACING}}}
reference: {{kind: line, start: [0.0, 0.0], heading: 0.0, speed: 1.0}}
gains: {{k0: 0.25, k: 1.0, L: 2.0, Gamma: 0.1, psi: arctan, a_ij: 3.6, b_ij: 4.5}}
plant: {{kind: mujoco, mujoco: {{timestep: 0.002}}}}
control_dt: 0.002
torque_limit: 300.0
record: {{rate: 20.0, trail_length: 5.0}}
"""


def with_settings(text: str, name: str, settings: list[tuple[str, object]]):
    """The scenario ``text`` (file name ``name``) with ``settings`` applied, loaded and
    checked (model paths relative to scenarios/)."""
    data = parse_yaml(text, name)
    for path, value in settings:
        apply_override(data, path, value)
    return load_scenario_text(yaml.safe_dump(data, sort_keys=False), name, ROOT / "scenarios")


def parse_settings(args: list[str]) -> list[tuple[str, object]]:
    """``["plant.kind=ideal"]`` -> ``[("plant.kind", "ideal")]``; one value per setting."""
    out = []
    for arg in args:
        setting = parse_setting(arg)
        if len(setting.values) != 1:
            raise ConfigError(f"--set/--versus {arg!r}: one value only (a sweep takes grids)")
        out.append((setting.path, setting.values[0]))
    return out


def versus(
    text: str, settings: list, other: tuple[str, object], horizon: float, rounds: int, tmp: Path
) -> dict:
    """A/B of one setting on the paper's team: loop times alternated ``rounds`` times."""
    a = with_settings(text, PAPER.name, settings).resolve(horizon=horizon)
    b = with_settings(text, PAPER.name, [*settings, other]).resolve(horizon=horizon)
    loops: dict[str, list[float]] = {"as_written": [], "changed": []}
    for _ in range(rounds):
        for label, sc in (("as_written", a), ("changed", b)):
            loops[label].append(measure(sc, tmp / f"versus_{label}.rrd", repeats=1)["loop_s"])
    best = {k: min(v) for k, v in loops.items()}
    return {
        "setting": f"{other[0]}={other[1]}",
        "horizon_s": horizon,
        "loop_s": loops,
        "ratio_changed_to_as_written": best["changed"] / best["as_written"],
    }


def measure(
    sc, out: Path, processes: bool = False, repeats: int = 3, compiled: bool = True
) -> dict:
    """One timed run of ``sc`` and its bare-physics replay (``compiled`` False: the Python
    tick at every tick, :func:`timings.timed_run`)."""
    cpu0 = time.process_time()
    outcome, tm = timed_run(sc, out, compiled=compiled, processes=processes)
    run_cpu = time.process_time() - cpu0  # CPU: the figure to compare on a shared machine
    cpu0 = time.process_time()
    physics, drift = replay_physics(tm, repeats=repeats)
    physics_cpu = (time.process_time() - cpu0) / repeats
    loop = outcome.wall_s - tm.setup
    horizon = outcome.t_end
    n = sc.n
    return {
        "n": n,
        "status": outcome.status,
        "horizon_s": horizon,
        "ticks": outcome.ticks,
        "wall_s": outcome.wall_s,
        "setup_s": tm.setup,
        "loop_s": loop,
        "rtf": horizon / outcome.wall_s,
        "loop_rtf": horizon / loop,
        "physics_wall_s": physics,
        "ratio_to_physics": loop / physics,
        "run_cpu_s": run_cpu,
        "physics_cpu_s": physics_cpu,
        "setup_cpu_s": tm.setup_cpu,
        "cpu_ratio_to_physics": (run_cpu - tm.setup_cpu) / physics_cpu,
        "replay_max_qpos_diff": drift,
        "robot_steps_per_s": n * outcome.ticks / loop,
        "breakdown_s": {**tm.seconds, "other": loop - sum(tm.seconds.values())},
        "recording_bytes": out.stat().st_size,
        "bytes_per_robot_second": out.stat().st_size / (n * horizon),
        "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
    }


def ideal_run(sc, out: Path) -> dict:
    """One timed run of the ideal scenario: wall and this process's CPU time, the summary
    of its recording, and whether the metrics round to issue 14's figures."""
    cpu0, wall0 = time.process_time(), time.perf_counter()
    outcome = run_scenario(sc, out)
    wall, cpu = time.perf_counter() - wall0, time.process_time() - cpu0
    summary = summarize(read_recording(out))
    same = {
        k: summary[k] is not None
        and round(summary[k], 4 if k != "final_position_error_m" else 3) == v
        for k, v in IDEAL_METRICS.items()
    }
    return {
        "status": outcome.status,
        "horizon_s": outcome.t_end,
        "wall_s": wall,
        "cpu_s": cpu,
        "rtf": outcome.t_end / wall,
        "metrics": {k: summary[k] for k in IDEAL_METRICS},
        "metrics_as_issue_14": same,
    }


def ideal_command(out: Path, horizon: float) -> dict:
    """``formation-ctrl run scenarios/paper_fig4_ideal.yaml`` in a fresh process, start-up
    included, as written (``--set`` does not reach it): its wall time and CPU time (user +
    system of the child) [s]."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    wall0 = time.perf_counter()
    cmd = [
        sys.executable,
        "-m",
        "formation_ctrl.cli",
        "run",
        str(IDEAL),
        "-o",
        str(out),
        "--force",
        "--horizon",
        f"{horizon:g}",
    ]
    done = subprocess.run(cmd, capture_output=True, text=True, check=False)
    wall = time.perf_counter() - wall0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return {"exit_code": done.returncode, "wall_s": wall, "cpu_s": cpu}


WORKER_IMPORTS = (
    "import formation_ctrl.sweep, formation_ctrl.runner.run, formation_ctrl.recording.reader"
)
"""What a sweep's pool worker imports before its first run (``sweep.run_job``)."""


def _children_cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)  # of the children waited for
    return usage.ru_utime + usage.ru_stime


def worker_start() -> dict:
    """A fresh interpreter importing what a sweep worker imports: wall and CPU [s]."""
    cpu, wall0 = _children_cpu(), time.perf_counter()
    subprocess.run([sys.executable, "-c", WORKER_IMPORTS], check=True)
    return {"wall_s": time.perf_counter() - wall0, "cpu_s": _children_cpu() - cpu}


def _sweep_settings(settings: list[tuple[str, object]]) -> list[Setting]:
    return [Setting(path, (value,)) for path, value in settings]


def run_costs(horizon: float, settings: list) -> list[dict]:
    """The fixed costs of the first two runs of a sweep in this (fresh) process, each
    through :func:`formation_ctrl.sweep.run_job` as a pool worker runs it: wall seconds of
    numba's lazy dispatch (loading the compiled code from its cache: inside ``world`` and
    ``loop``), the world (plant and team), the recorder opened, the loop, the recorder
    closed, the recording read back, its summary, the scenario and row (the rest of
    ``run_job``) and the CSV row."""
    jobs = plan(PAPER, _sweep_settings(settings), range(2), horizon=horizon)
    header = columns(_sweep_settings(settings))
    out = []
    for job in jobs:
        seconds: dict[str, float] = {}
        targets = [
            (run_module, "run_scenario"),
            (reader_module, "read_recording"),
            (sweep_module, "summarize"),
        ]
        t0 = time.perf_counter()
        with numba_dispatch(seconds), timed_attributes(seconds, targets):
            row, tm = timed_call(run_job, job)
        total = time.perf_counter() - t0
        t1 = time.perf_counter()
        csv_text([row], header)
        run = seconds["run_scenario"]
        opened, closed = tm.phases["recorder_open"], tm.phases["recorder_close"]
        out.append(
            {
                "seed": job.seed,
                "status": row["status"],
                "total_s": total,
                "numba_dispatch_s": seconds["numba"],
                "world_s": tm.setup,
                "recorder_open_s": opened,
                "loop_s": run - tm.setup - opened - closed,
                "recorder_close_s": closed,
                "read_back_s": seconds["read_recording"],
                "summary_s": seconds["summarize"],
                "scenario_and_row_s": total
                - run
                - seconds["read_recording"]
                - seconds["summarize"],
                "csv_row_s": time.perf_counter() - t1,
            }
        )
    return out


def sweep(seeds: int, horizon: float, settings: list, set_args: list[str], tmp: Path) -> dict:
    """The sweep of the paper's team over ``seeds`` seeds of ``horizon`` s with one worker
    per core (:func:`formation_ctrl.sweep.run_sweep`), against the bare physics of seed 0's
    run (measured first, in this process); the fixed costs of a run in a fresh process."""
    cores = os.cpu_count() or 1
    one = measure(
        with_settings(read_text(PAPER), PAPER.name, settings).resolve(seed=0, horizon=horizon),
        tmp / "sweep_seed0.rrd",
    )
    start = worker_start()
    cmd = [
        sys.executable,
        __file__,
        "--sweep-costs",
        "--sweep-horizon",
        str(horizon),
        *(f"--set={a}" for a in set_args),
    ]
    done = subprocess.run(cmd, capture_output=True, text=True, check=True)
    costs = json.loads(done.stdout.splitlines()[-1])
    cpu0, children0, wall0 = time.process_time(), _children_cpu(), time.perf_counter()
    jobs = plan(PAPER, _sweep_settings(settings), range(seeds), horizon=horizon)
    planned = time.perf_counter() - wall0
    rows = run_sweep(jobs, cores)
    wall = time.perf_counter() - wall0
    cpu = time.process_time() - cpu0 + _children_cpu() - children0
    target = seeds * one["physics_wall_s"] / cores
    statuses: dict[str, int] = {}
    for row in rows:
        statuses[row["status"]] = statuses.get(row["status"], 0) + 1
    return {
        "seeds": seeds,
        "horizon_s": horizon,
        "workers": cores,
        "statuses": statuses,
        "wall_s": wall,
        "plan_s": planned,
        "cpu_s": cpu,
        "physics_wall_s": one["physics_wall_s"],
        "physics_cpu_s": one["physics_cpu_s"],
        "bare_wall_s": target,
        "ratio": wall / target,
        "cpu_ratio": cpu / (seeds * one["physics_cpu_s"]),
        "run_wall_s_mean": float(np.mean([r["wall_s"] for r in rows])),
        "one_run": one,
        "worker_start": start,
        "run_costs": costs,
    }


def _print_sweep(r: dict) -> None:
    print(
        f"sweep: {r['seeds']} seeds x {r['horizon_s']:g} s, {r['workers']} workers: "
        + ", ".join(f"{k} {v}" for k, v in r["statuses"].items())
    )
    print(
        f"  wall {r['wall_s']:.1f} s against (seeds x bare physics {r['physics_wall_s']:.2f} s) "
        f"/ {r['workers']} cores = {r['bare_wall_s']:.1f} s -> ratio {r['ratio']:.2f} "
        f"(issue 14: <= 1.3); CPU {r['cpu_s']:.1f} s against seeds x "
        f"{r['physics_cpu_s']:.2f} s -> {r['cpu_ratio']:.2f}"
    )
    print(
        f"  one run in the sweep: {r['run_wall_s_mean']:.2f} s (its run_scenario, mean); "
        f"seed 0 alone: loop / physics {r['one_run']['ratio_to_physics']:.2f}"
    )
    s = r["worker_start"]
    print(
        f"  the sweep's plan (every combination checked): {r['plan_s']:.2f} s; a worker's "
        f"process start and imports: {s['wall_s']:.2f} s ({s['cpu_s']:.2f} s CPU)"
    )
    for c in r["run_costs"]:
        parts = ", ".join(
            f"{k.removesuffix('_s')} {v:.3f}"
            for k, v in c.items()
            if k.endswith("_s") and k != "total_s"
        )
        print(f"  run of seed {c['seed']} in a fresh worker: {c['total_s']:.2f} s: {parts}")


BATCH_SPACING = 100.0  # m between two copies of the team: > its span (~45 m) + R_hi


def batched_scenario(k: int, horizon: float, settings: list):
    """``k`` copies of the paper's team, ``BATCH_SPACING`` apart along y (each copy's
    start and offsets shifted alike: the same reference, its own places), as one team of
    ``10 k`` robots."""
    data = parse_yaml(read_text(PAPER), PAPER.name)
    n = data["team"]["count"]
    start, place = data["team"]["positions"]["radius"], data["formation"]["offsets"]["radius"]
    angle = 2.0 * np.pi * np.arange(n) / n
    ring = np.column_stack([np.sin(angle), np.cos(angle)])
    shift = np.repeat(np.column_stack([np.zeros(k), BATCH_SPACING * np.arange(k)]), n, axis=0)
    data["team"]["count"] = n * k
    data["team"]["positions"] = (start * np.tile(ring, (k, 1)) + shift).tolist()
    data["formation"]["offsets"] = (place * np.tile(ring, (k, 1)) + shift).tolist()
    text = yaml.safe_dump(data, sort_keys=False)
    return with_settings(text, f"batch_{k}.yaml", settings).resolve(horizon=horizon)


def batched(sizes: list[int], horizon: float, settings: list, tmp: Path) -> list[dict]:
    """:func:`measure` of each :func:`batched_scenario`, with its CPU per team (after a
    0.1 s run that loads numba's compiled code, so that the first K does not carry it)."""
    run_scenario(batched_scenario(sizes[0], 0.1, settings), tmp / "batch_warm.rrd", force=True)
    rows = []
    for k in sizes:
        r = measure(batched_scenario(k, horizon, settings), tmp / f"batch_{k}.rrd", repeats=1)
        r["copies"] = k
        r["run_cpu_per_team_s"] = r["run_cpu_s"] / k
        r["physics_cpu_per_team_s"] = r["physics_cpu_s"] / k
        rows.append(r)
        print(
            f"  K={k:3d} ({r['n']} robots, {r['status']}): loop / physics "
            f"{r['ratio_to_physics']:.2f} (CPU {r['cpu_ratio_to_physics']:.2f}); CPU per team: run "
            f"{r['run_cpu_per_team_s']:.2f} s, bare physics {r['physics_cpu_per_team_s']:.2f} s",
            flush=True,
        )
    return rows


def check_regression(tmp: Path) -> dict[str, float]:
    worst = {}
    for name in reference.REFERENCE_RUNS:
        deviation = reference.compare(name, reference.record(name, tmp))
        worst[name] = max(deviation.values())
    return worst


def _one_size(n: int, horizon: float, settings: list) -> dict:
    sc = with_settings(grid_scenario(n, horizon), f"grid_{n}.yaml", settings)
    with tempfile.TemporaryDirectory() as tmp:
        return measure(sc.resolve(), Path(tmp) / "run.rrd", repeats=1)


def scaling(sizes: list[int], horizon: float, set_args: list[str]) -> list[dict]:
    rows = []
    for n in sizes:
        cmd = [
            sys.executable,
            __file__,
            "--one-size",
            str(n),
            "--scaling-horizon",
            str(horizon),
            *(f"--set={a}" for a in set_args),
        ]
        done = subprocess.run(cmd, capture_output=True, text=True, check=False)
        if done.returncode != 0:
            print(f"N = {n}: failed\n{done.stderr[-2000:]}", file=sys.stderr)
            break
        row = json.loads(done.stdout.splitlines()[-1])
        rows.append(row)
        _print_scaling_row(row)
    return rows


def exponent(rows: list[dict]) -> float:
    """Slope of log(loop wall) vs log(N), least squares."""
    if len(rows) < 2:
        return float("nan")
    x = np.log([r["n"] for r in rows])
    y = np.log([r["loop_s"] for r in rows])
    return float(np.polyfit(x, y, 1)[0])


def _breakdown(r: dict) -> str:
    """The loop's stages (timings.STAGES and ``other``): seconds and share of the loop."""
    b = r["breakdown_s"]
    return ", ".join(
        f"{k} {v:.2f} s ({100 * v / r['loop_s']:.0f}%)"
        for k, v in b.items()
        if k in (*STAGES, "other")
    )


def _print_run(label: str, r: dict) -> None:
    print(f"{label}: N={r['n']} {r['horizon_s']:g} s simulated, {r['status']}")
    print(
        f"  wall {r['wall_s']:.2f} s (setup {r['setup_s']:.2f}, loop {r['loop_s']:.2f}), "
        f"real-time factor {r['rtf']:.1f}x (loop {r['loop_rtf']:.1f}x)"
    )
    print(
        f"  bare physics {r['physics_wall_s']:.2f} s -> loop / physics = "
        f"{r['ratio_to_physics']:.2f} (replay drift {r['replay_max_qpos_diff']:.1e}); "
        f"CPU: run {r['run_cpu_s']:.2f} s, physics {r['physics_cpu_s']:.2f} s, "
        f"loop / physics = {r['cpu_ratio_to_physics']:.2f}"
    )
    print(f"  breakdown: {_breakdown(r)}")
    print(
        f"  peak RSS {r['peak_rss_mb']:.0f} MB, recording {r['recording_bytes'] / 1e6:.2f} MB "
        f"= {r['bytes_per_robot_second']:.0f} B per robot-second"
    )


def _print_scaling_row(r: dict) -> None:
    print(
        f"  N={r['n']:5d}  loop {r['loop_s']:8.2f} s  rtf {r['loop_rtf']:7.2f}x  "
        f"physics {r['physics_wall_s']:7.2f} s  ratio {r['ratio_to_physics']:5.2f}  "
        f"{r['robot_steps_per_s']:9.0f} robot-steps/s  RSS {r['peak_rss_mb']:6.0f} MB  "
        f"{r['bytes_per_robot_second']:7.0f} B/robot-s",
        flush=True,
    )
    print(
        f"           CPU: run {r['run_cpu_s']:.2f} s, physics {r['physics_cpu_s']:.2f} s, "
        f"loop / physics {r['cpu_ratio_to_physics']:.2f}; breakdown: "
        f"{_breakdown(r)}",
        flush=True,
    )


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--horizon", type=float, default=60.0, help="paper run [s] (60)")
    p.add_argument(
        "--processes-horizon",
        type=float,
        default=10.0,
        help="paper run in --processes mode and its in-process twin [s] (10)",
    )
    p.add_argument("--scaling-horizon", type=float, default=10.0, help="[s] (10)")
    p.add_argument("--sizes", default="10,30,100,300,1000", help="team sizes, comma-separated")
    p.add_argument("--ideal-horizon", type=float, default=60.0, help="ideal run [s] (60)")
    p.add_argument(
        "--skip",
        default="",
        help="parts to skip: regression,paper,processes,scaling,ideal,sweep,batch",
    )
    p.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="PATH=VALUE",
        help="change every scenario run, e.g. plant.kind=ideal (repeatable)",
    )
    p.add_argument(
        "--versus", metavar="PATH=VALUE", help="A/B the paper's team with this one setting changed"
    )
    p.add_argument("--rounds", type=int, default=3, help="rounds of the --versus A/B (3)")
    p.add_argument("--sweep-seeds", type=int, default=100, help="seeds of the sweep (100)")
    p.add_argument("--sweep-horizon", type=float, default=60.0, help="each sweep run [s] (60)")
    p.add_argument("--sweep-costs", action="store_true", help=argparse.SUPPRESS)
    p.add_argument("--batch-sizes", default="1,4,10", help="copies K per world (1,4,10)")
    p.add_argument("--batch-horizon", type=float, default=10.0, help="batched runs [s] (10)")
    p.add_argument("--json", type=Path, help="also write the figures to this JSON file")
    p.add_argument("--one-size", type=int, help=argparse.SUPPRESS)
    args = p.parse_args(argv)
    try:
        settings = parse_settings(args.set)
        other = parse_settings([args.versus])[0] if args.versus else None
    except ConfigError as err:
        p.error(str(err))
    if args.one_size is not None:
        print(json.dumps(_one_size(args.one_size, args.scaling_horizon, settings)))
        return 0
    if args.sweep_costs:
        print(json.dumps(run_costs(args.sweep_horizon, settings)))
        return 0
    skip = set(filter(None, args.skip.split(",")))
    result: dict = {
        "machine": {
            "load_avg_start": list(np.round(_loadavg(), 2)),
            "time": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        },
        "settings": dict(settings),
    }
    ok = True
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        if "regression" not in skip:
            worst = check_regression(tmp)
            ok = all(v <= reference.TOLERANCE for v in worst.values())
            result["regression"] = {"max_abs_deviation": worst, "ok": ok}
            print(
                f"regression vs tests/data (tolerance {reference.TOLERANCE:g}): "
                + ", ".join(f"{k} {v:.1e}" for k, v in worst.items())
                + ("  OK" if ok else "  FAILED")
            )
        paper_text = read_text(PAPER)
        paper = with_settings(paper_text, PAPER.name, settings)
        if "paper" not in skip:
            result["paper"] = measure(paper.resolve(horizon=args.horizon), tmp / "paper.rrd")
            _print_run("paper (in-process)", result["paper"])
        if "processes" not in skip:
            short = paper.resolve(horizon=args.processes_horizon)
            twins = {
                "in-process": measure(short, tmp / "paper_short.rrd"),
                "in-process, Python tick": measure(short, tmp / "paper_py.rrd", compiled=False),
            }
            procs = measure(short, tmp / "paper_processes.rrd", processes=True)
            for label, r in twins.items():
                _print_run(f"paper ({label})", r)
            _print_run("paper (--processes)", procs)
            ratios = {label: procs["loop_s"] / r["loop_s"] for label, r in twins.items()}
            for label, ratio in ratios.items():
                print(f"  --processes / {label} (loop, {args.processes_horizon:g} s): {ratio:.2f}")
            paper_result = result.setdefault("paper", {})
            paper_result["processes_ratio"] = ratios["in-process"]
            paper_result["processes_ratio_to_python_tick"] = ratios["in-process, Python tick"]
            result["processes"] = procs
            result["processes_twins"] = twins
        if "scaling" not in skip:
            print(f"scaling (grid teams, {args.scaling_horizon:g} s each, one process per N):")
            rows = scaling([int(s) for s in args.sizes.split(",")], args.scaling_horizon, args.set)
            result["scaling"] = rows
            result["exponent"] = exponent(rows)
            print(f"  exponent of loop wall vs N: {result['exponent']:.2f}")
        if "ideal" not in skip:
            ideal = with_settings(read_text(IDEAL), IDEAL.name, settings)
            r = result["ideal"] = ideal_run(
                ideal.resolve(horizon=args.ideal_horizon), tmp / "ideal.rrd"
            )
            print(
                f"ideal (continuous, DOP853): {r['horizon_s']:g} s simulated, {r['status']}, "
                f"wall {r['wall_s']:.1f} s, CPU {r['cpu_s']:.1f} s"
            )
            print(
                "  "
                + ", ".join(
                    f"{k} {v}" + ("" if r["metrics_as_issue_14"][k] else " (!)")
                    for k, v in r["metrics"].items()
                )
            )
            c = r["command"] = ideal_command(tmp / "ideal_command.rrd", args.ideal_horizon)
            print(
                f"  the command in a fresh process: exit {c['exit_code']}, wall "
                f"{c['wall_s']:.1f} s, CPU {c['cpu_s']:.1f} s (issue 14: wall <= 10 s)"
            )
        if "sweep" not in skip:
            result["sweep"] = sweep(args.sweep_seeds, args.sweep_horizon, settings, args.set, tmp)
            _print_sweep(result["sweep"])
        if "batch" not in skip:
            print(f"batch (K paper teams in one world, {args.batch_horizon:g} s):")
            sizes = [int(k) for k in args.batch_sizes.split(",")]
            result["batch"] = batched(sizes, args.batch_horizon, settings, tmp)
        if other is not None:
            ab = versus(paper_text, settings, other, args.processes_horizon, args.rounds, tmp)
            result["versus"] = ab
            print(
                f"versus {ab['setting']} ({args.processes_horizon:g} s, best of "
                f"{args.rounds}): loop {min(ab['loop_s']['changed']):.2f} s vs "
                f"{min(ab['loop_s']['as_written']):.2f} s as written -> ratio "
                f"{ab['ratio_changed_to_as_written']:.2f}"
            )
    result["machine"]["load_avg_end"] = list(np.round(_loadavg(), 2))
    if args.json is not None:
        args.json.write_text(json.dumps(result, indent=2))
    return 0 if ok else 1


def _loadavg() -> tuple[float, float, float]:
    import os

    return os.getloadavg()


if __name__ == "__main__":
    raise SystemExit(main())
