"""The ``--processes`` transports alone, alternated in one run (issue 14).

    python benchmarks/transport.py [--robots 10] [--rounds 2000] [--repeats 3] [--json OUT]

N workers whose controller returns its argument (no work): ``--rounds`` rounds of
``ProcessHost.call_vectors`` with 40 floats per robot (an observation's size at N = 10),
on the socket transport and on the shared one (formation_ctrl/nodes/shared.py), one after
the other, ``--repeats`` times. Per round: wall time, this process's CPU time and the CPU
time of one worker (from /proc, Linux), and whether the replies came back exact.

Every timing is on a machine that may be shared: compare the two transports within one
run (seconds apart), and prefer the CPU figures to the wall ones under load.
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

import numpy as np

from formation_ctrl.nodes import ControllerSpec, ProcessHost
from formation_ctrl.nodes.processes import TRANSPORTS
from formation_ctrl.nodes.shared import available

WIDTH = 40
WARM_UP = 50


class Echo:
    """A controller that does no work: the reply is the argument."""

    def echo(self, v: np.ndarray) -> np.ndarray:
        return v


def _cpu_seconds(pid: int) -> float:
    """User + system CPU time of process ``pid`` (/proc/PID/stat)."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def measure(transport: str, n: int, rounds: int) -> dict:
    """Per-round wall and CPU times [us] of ``rounds`` rounds after a warm-up."""
    with ProcessHost([ControllerSpec(Echo)] * n, transport=transport) as host:
        flat = np.arange(n * WIDTH, dtype=float)
        bounds = np.arange(0, n * WIDTH + 1, WIDTH)
        for _ in range(WARM_UP):
            host.call_vectors("echo", flat, bounds)
        workers0 = sum(_cpu_seconds(p) for p in host.pids)
        wall0, cpu0 = time.perf_counter(), time.process_time()
        for _ in range(rounds):
            out = host.call_vectors("echo", flat, bounds)
        wall, cpu = time.perf_counter() - wall0, time.process_time() - cpu0
        workers = sum(_cpu_seconds(p) for p in host.pids) - workers0
    return {
        "transport": transport,
        "wall_us": 1e6 * wall / rounds,
        "host_cpu_us": 1e6 * cpu / rounds,
        "worker_cpu_us": 1e6 * workers / rounds / n,
        "exact": bool(np.array_equal(out.ravel(), flat)),
        "load": os.getloadavg()[0],
    }


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--robots", type=int, default=10, help="workers (10)")
    p.add_argument("--rounds", type=int, default=2000, help="timed rounds per measurement")
    p.add_argument("--repeats", type=int, default=3, help="alternations of the transports (3)")
    p.add_argument("--json", type=Path, help="also write the figures to this JSON file")
    args = p.parse_args(argv)
    transports = [t for t in TRANSPORTS if t != "shared" or available()]
    rows = []
    for _ in range(args.repeats):
        for transport in transports:
            r = measure(transport, args.robots, args.rounds)
            rows.append(r)
            print(
                f"{transport:>6}: per round wall {r['wall_us']:6.0f} us, host CPU "
                f"{r['host_cpu_us']:5.0f} us, CPU per worker {r['worker_cpu_us']:4.0f} us, "
                f"exact {r['exact']}, load {r['load']:.1f}",
                flush=True,
            )
    for transport in transports:
        mine = [r for r in rows if r["transport"] == transport]
        print(
            f"{transport:>6} median: "
            + ", ".join(
                f"{k} {np.median([r[k] for r in mine]):.0f} us"
                for k in ("wall_us", "host_cpu_us", "worker_cpu_us")
            )
        )
    if args.json is not None:
        args.json.write_text(json.dumps(rows, indent=1))
    return 0 if all(r["exact"] for r in rows) else 1


if __name__ == "__main__":
    raise SystemExit(main())
