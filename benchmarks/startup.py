"""Start-up times of the ``formation-ctrl`` command, as a user meets them (wall clock, each
in a fresh process; targets of issue 13, results in docs/performance.md):

- ``formation-ctrl --help``                      (target <= 0.5 s)
- ``formation-ctrl inspect FIG4.rrd``            (target <= 1.5 s; ``--fig4``, else skipped)
- ``formation-ctrl run scenarios/smoke.yaml`` with numba's cache empty (``NUMBA_CACHE_DIR``
  a new folder: the first run on a machine, target <= 10 s), then again with that cache
  warm; and the seconds each compiled function took to compile in that first run;
- the compaction of a closed recording (``rerun rrd optimize``, ``--fig4``).

    python benchmarks/startup.py [--fig4 FIG4.rrd] [--rounds 3] [--json OUT.json]

Make FIG4.rrd with ``formation-ctrl run scenarios/paper_fig4_physical.yaml -o FIG4.rrd``.
The best of ``--rounds`` is reported for the quick commands (the machine is shared); the
cold run is run once (it is the slow one).
"""

from __future__ import annotations

import argparse
import json
import os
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
compile_for_args, seconds, depth = dispatcher.Dispatcher._compile_for_args, {}, [0]
def timed(self, *args, **kwargs):
    depth[0] += 1
    start = time.perf_counter()
    try:
        return compile_for_args(self, *args, **kwargs)
    finally:
        depth[0] -= 1
        if depth[0] == 0:  # the top-level call: its callees' compilation included
            name = f"{self.py_func.__module__}.{self.py_func.__qualname__}"
            seconds[name] = seconds.get(name, 0.0) + time.perf_counter() - start
dispatcher.Dispatcher._compile_for_args = timed
from formation_ctrl.cli import main
with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
    code = main(["run", sys.argv[1], "-o", sys.argv[2], "--force"])
print(json.dumps({"exit_code": code, "compile_s": seconds}))
"""


def _wall(command: list[str], env: dict[str, str] | None = None) -> float:
    start = time.perf_counter()
    subprocess.run(command, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                   env=env, cwd=ROOT)  # fmt: skip
    return time.perf_counter() - start


def _best(command: list[str], rounds: int) -> float:
    return min(_wall(command) for _ in range(rounds))


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--fig4", type=Path, help="a recording of paper_fig4_physical.yaml")
    parser.add_argument("--rounds", type=int, default=3, help="rounds of the quick commands")
    parser.add_argument("--json", type=Path, help="also write the figures to this file")
    args = parser.parse_args()
    smoke = str(ROOT / "scenarios" / "smoke.yaml")
    out: dict = {"help_s": _best([*EXE, "--help"], args.rounds)}
    if args.fig4 is not None:
        out["inspect_fig4_s"] = _best([*EXE, "inspect", str(args.fig4)], args.rounds)
    with tempfile.TemporaryDirectory(prefix="startup_") as tmp:
        env = {**os.environ, "NUMBA_CACHE_DIR": str(Path(tmp) / "numba")}
        rrd = str(Path(tmp) / "smoke.rrd")
        start = time.perf_counter()
        done = subprocess.run([sys.executable, "-c", _COMPILE_TIMES, smoke, rrd], env=env,
                              cwd=ROOT, capture_output=True, text=True, check=True)  # fmt: skip
        out["smoke_cold_s"] = time.perf_counter() - start
        found = json.loads(done.stdout.strip().splitlines()[-1])
        out["smoke_cold_compile_s"] = dict(sorted(found["compile_s"].items(),
                                                  key=lambda kv: -kv[1]))  # fmt: skip
        out["smoke_warm_s"] = min(_wall([*EXE, "run", smoke, "-o", rrd, "--force"], env)
                                  for _ in range(args.rounds))  # fmt: skip
        if args.fig4 is not None:
            copy = Path(tmp) / "fig4.rrd"
            shutil.copy(args.fig4, copy)
            out["compact_fig4_s"] = _wall([sys.executable, "-m", "rerun_cli", "rrd", "optimize",
                                           str(copy), "-o", str(copy) + ".out"])  # fmt: skip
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
