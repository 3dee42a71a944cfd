"""The workers' per-robot law of ``--processes`` alone, warm and with cold caches (issue 14).

    python benchmarks/node_replay.py [--horizon 1] [--rounds 3] [--evict-mb 32]

Records the vectors the host sends each robot in a per-robot run of the paper's team
(scenarios/paper_fig4_physical.yaml, ``--horizon`` seconds, in this process), then
replays them through fresh :class:`~formation_ctrl.runner.robot_node.RobotNode` s, as the
workers run them: once after another (warm caches, as one process runs them) and with an
array of ``--evict-mb`` MB written between two calls (cold caches, as ten worker
processes taking turns on two cores find them). Prints the CPU time per robot-tick
(``broadcast`` + ``step``) of each, best of ``--rounds``, and checks that every replay
gives the replies of the recorded run.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench import PAPER, with_settings

import formation_ctrl.runner.robot_node as robot_node
from formation_ctrl.runner.run import run_scenario
from formation_ctrl.scenario.yaml_io import read_text


def record(horizon: float) -> tuple[list[tuple], list[tuple[int, str, np.ndarray, np.ndarray]]]:
    """Every RobotNode's constructor arguments and, in order, each call it served in a
    per-robot run: (robot, method, argument, reply)."""
    built: list[tuple] = []
    calls: list[tuple[int, str, np.ndarray, np.ndarray]] = []
    node = robot_node.RobotNode
    saved = {name: getattr(node, name) for name in ("__init__", "broadcast", "step")}

    def init(self, *args):
        saved["__init__"](self, *args)
        self.replay_index = len(built)
        built.append(args)

    def served(name):
        def call(self, packed):
            argument = packed.copy()
            reply = saved[name](self, packed)
            calls.append((self.replay_index, name, argument, reply.copy()))
            return reply

        return call

    node.__init__ = init
    node.broadcast, node.step = served("broadcast"), served("step")
    try:
        sc = with_settings(read_text(PAPER), PAPER.name, []).resolve(horizon=horizon)
        with tempfile.TemporaryDirectory() as tmp:
            run_scenario(sc, Path(tmp) / "replay.rrd", per_robot=True)
    finally:
        for name, fn in saved.items():
            setattr(node, name, fn)
    return built, calls


def replay(built: list[tuple], calls: list, evict: np.ndarray | None) -> tuple[float, bool]:
    """CPU seconds of the calls alone (``evict`` written between two), and whether every
    reply equals the recorded one."""
    nodes = [robot_node.RobotNode(*args) for args in built]
    seconds, same = 0.0, True
    for i, name, argument, reply in calls:
        packed = argument.copy()
        if evict is not None:
            evict += 1.0
        t0 = time.process_time()
        got = getattr(nodes[i], name)(packed)
        seconds += time.process_time() - t0
        same = same and np.array_equal(got, reply, equal_nan=True)
    return seconds, same


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--horizon", type=float, default=1.0, help="recorded run [s] (1)")
    p.add_argument("--rounds", type=int, default=3, help="replays of each kind (3)")
    p.add_argument("--evict-mb", type=float, default=32.0, help="array written between calls")
    args = p.parse_args(argv)
    built, calls = record(args.horizon)
    robot_ticks = len(calls) / 2
    evict = np.ones(int(args.evict_mb * 2**20 / 8))
    ok = True
    for label, between in (("warm", None), ("cold", evict)):
        best = float("inf")
        for _ in range(args.rounds):
            seconds, same = replay(built, calls, between)
            best, ok = min(best, seconds), ok and same
        print(
            f"{label}: {1e6 * best / robot_ticks:.1f} us CPU per robot-tick (best of {args.rounds})"
        )
    print(f"replies identical to the recorded run: {ok}")
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
