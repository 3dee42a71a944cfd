"""Start-up times of the ``formation-ctrl`` command, as a user meets them (wall clock and
CPU time, user + system, each in a fresh process; targets of issue 13, results in
docs/performance.md; on the shared machine the CPU time is the figure an idle machine's
wall time comes close to):

- ``formation-ctrl --help``                      (target <= 0.5 s)
- ``formation-ctrl inspect FIG4.rrd``            (target <= 1.5 s; ``--fig4``, else skipped)
- ``formation-ctrl run scenarios/smoke.yaml`` with numba's cache empty (``NUMBA_CACHE_DIR``
  a new folder: the first run on a machine, target <= 10 s), then again with that cache
  warm; and the seconds each compiled function took to compile in that first run;
- the compaction of a closed recording (``rerun rrd optimize``, ``--fig4``).

    python benchmarks/startup.py [--fig4 FIG4.rrd] [--rounds 3] [--json OUT.json]

Make FIG4.rrd with ``formation-ctrl run scenarios/paper_fig4_physical.yaml -o FIG4.rrd``.
The best of ``--rounds`` is reported for the quick commands (the machine is shared); the
cold run is run once (it is the slow one). Each figure ``X_s`` (wall) has its ``X_cpu_s``.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
EXE = [str(Path(sys.executable).with_name("formation-ctrl"))]

_COMPILE_TIMES = """
import io, json, sys, time, contextlib
from numba.core import dispatcher
compile_for_args, depth = dispatcher.Dispatcher._compile_for_args, [0]
seconds, cpu_seconds = {}, {}
def timed(self, *args, **kwargs):
    depth[0] += 1
    start, cpu = time.perf_counter(), time.process_time()
    try:
        return compile_for_args(self, *args, **kwargs)
    finally:
        depth[0] -= 1
        if depth[0] == 0:  # the top-level call: its callees' compilation included
            name = f"{self.py_func.__module__}.{self.py_func.__qualname__}"
            seconds[name] = seconds.get(name, 0.0) + time.perf_counter() - start
            cpu_seconds[name] = cpu_seconds.get(name, 0.0) + time.process_time() - cpu
dispatcher.Dispatcher._compile_for_args = timed
from formation_ctrl.cli import main
with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
    code = main(["run", sys.argv[1], "-o", sys.argv[2], "--force"])
print(json.dumps({"exit_code": code, "compile_s": seconds, "compile_cpu_s": cpu_seconds}))
"""


def _children_cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)  # of the children waited for
    return usage.ru_utime + usage.ru_stime


def _timed(command: list[str], env: dict[str, str] | None = None, **kwargs):
    """``(wall s, CPU s, completed process)`` of ``command`` run to its end."""
    cpu, start = _children_cpu(), time.perf_counter()
    done = subprocess.run(command, check=True, env=env, cwd=ROOT, **kwargs)
    return time.perf_counter() - start, _children_cpu() - cpu, done


def _best(command: list[str], rounds: int, env: dict[str, str] | None = None):
    """The least wall and the least CPU time of ``rounds`` runs of ``command``."""
    runs = [
        _timed(command, env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        for _ in range(rounds)
    ]
    return min(r[0] for r in runs), min(r[1] for r in runs)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--fig4", type=Path, help="a recording of paper_fig4_physical.yaml")
    parser.add_argument("--rounds", type=int, default=3, help="rounds of the quick commands")
    parser.add_argument("--json", type=Path, help="also write the figures to this file")
    args = parser.parse_args()
    smoke = str(ROOT / "scenarios" / "smoke.yaml")
    out: dict = {}
    out["help_s"], out["help_cpu_s"] = _best([*EXE, "--help"], args.rounds)
    if args.fig4 is not None:
        inspect = [*EXE, "inspect", str(args.fig4)]
        out["inspect_fig4_s"], out["inspect_fig4_cpu_s"] = _best(inspect, args.rounds)
    with tempfile.TemporaryDirectory(prefix="startup_") as tmp:
        env = {**os.environ, "NUMBA_CACHE_DIR": str(Path(tmp) / "numba")}
        rrd = str(Path(tmp) / "smoke.rrd")
        cold = [sys.executable, "-c", _COMPILE_TIMES, smoke, rrd]
        wall, cpu, done = _timed(cold, env, capture_output=True, text=True)
        out["smoke_cold_s"], out["smoke_cold_cpu_s"] = wall, cpu
        found = json.loads(done.stdout.strip().splitlines()[-1])
        for key in ("compile_s", "compile_cpu_s"):
            out[f"smoke_cold_{key}"] = dict(sorted(found[key].items(), key=lambda kv: -kv[1]))
        warm = [*EXE, "run", smoke, "-o", rrd, "--force"]
        out["smoke_warm_s"], out["smoke_warm_cpu_s"] = _best(warm, args.rounds, env)
        if args.fig4 is not None:
            copy = Path(tmp) / "fig4.rrd"
            shutil.copy(args.fig4, copy)
            optimize = [
                sys.executable,
                "-m",
                "rerun_cli",
                "rrd",
                "optimize",
                str(copy),
                "-o",
                str(copy) + ".out",
            ]
            out["compact_fig4_s"], out["compact_fig4_cpu_s"] = _best(optimize, 1)
    out["load_average_1min"] = os.getloadavg()[0]
    for key, value in out.items():
        if isinstance(value, dict):
            print(f"{key}:")
            for name, seconds in value.items():
                print(f"  {seconds:7.2f}  {name}")
        else:
            print(f"{key:<22} {value:7.2f}")
    if args.json is not None:
        args.json.write_text(json.dumps(out, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
