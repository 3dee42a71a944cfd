"""Cost and robustness of the barrier filter's QP (formation_ctrl.safety) per backend.

The QPs are the filter's own, built by ``velocity_qp`` / ``torque_qp`` from sampled states
of the paper's robots: each robot at a random pose and speed among ``--robots`` robots
scattered so that pairs fall inside each other's band, with a few cylinders, hearing the
robots and obstacles inside R_hi = 5 m; level 2 requests random torques in [-400, 400] N m
under a 300 N m limit (so that some QPs are infeasible, as on the paper's start). Each QP
is solved by ``solve_filter_qp`` (the least-violating fallback included) with every backend;
reported per backend: the median and 95th-percentile time per QP [us], how many QPs it
failed, and the largest difference of its solution from the median of all backends; and
the time to build a QP (its barrier rows, cost and box) per level, before any solving, and
one robot's whole filter per level, built and solved by daqp.

    python benchmarks/safety_qp.py [--qps 2000] [--seed 0] [--json OUT.json]

Needs ``pip install -e ".[qp-compare]"`` for the backends other than daqp.
"""

from __future__ import annotations

import argparse
import json
import time
import warnings

import numpy as np
import qpsolvers

from formation_ctrl.params import PAPER_ROBOT
from formation_ctrl.safety import (
    BarrierParams,
    NominalDynamics,
    Situation,
    filter_torque,
    filter_velocity,
)
from formation_ctrl.safety.filter import torque_qp, velocity_qp
from formation_ctrl.safety.qp import solve_filter_qp
from formation_ctrl.sensing import who_hears
from formation_ctrl.world import Discs, StaticWorld
from formation_ctrl.world.sensing import obstacles_in_disc

BACKENDS = ("daqp", "quadprog", "osqp", "clarabel")
R_LO, R_HI, LIMIT = 1.8, 5.0, 300.0
PARAMS = BarrierParams(barrier_gain=1.0, margin=0.1, projection_distance=0.1)
MODEL = NominalDynamics.of(PAPER_ROBOT)


def sample_cases(count: int, seed: int, robots: int = 12) -> list:
    """``count`` (level, situation, request) of the filter (half level 1, half level 2)
    from random team states."""
    rng = np.random.default_rng(seed)
    world = StaticWorld(
        names=("c0", "c1", "c2"),
        discs=Discs(
            center=np.array([[6.0, 6.0], [12.0, 2.0], [3.0, 12.0]]),
            radius=np.full(3, 1.0),
            owner=np.arange(3),
        ),
    )
    cases = []
    while len(cases) < count:
        pose = np.column_stack(
            [rng.uniform(0, 16, (robots, 2)), rng.uniform(-np.pi, np.pi, robots)]
        )
        vel = np.column_stack([rng.uniform(-1, 2.5, robots), rng.uniform(-1, 1, robots)])
        heard = who_hears(pose[:, :2], np.full(robots, R_HI))
        sensed = obstacles_in_disc(pose[:, :2], np.full(robots, R_HI), world)
        for i in range(robots):
            js = heard.of(i)
            if len(js) == 0 and len(sensed[i]) == 0:
                continue
            here = Situation.of(
                pose[i], vel[i], R_LO, pose[js], vel[js], np.full(len(js), R_LO), sensed[i]
            )
            if len(cases) % 2 == 0:
                cases.append((1, here, np.array([rng.uniform(0, 2.5), rng.uniform(-1, 1)])))
            else:
                cases.append((2, here, rng.uniform(-400, 400, 2)))
    return cases[:count]


def build(case: tuple) -> object:
    """The filter's QP of one case (``velocity_qp`` or ``torque_qp``)."""
    level, here, request = case
    if level == 1:
        return velocity_qp(here, request, PARAMS)
    return torque_qp(here, request, MODEL, LIMIT, PARAMS)


def run_filter(case: tuple) -> None:
    """One robot's whole filter of one case, built and solved (``filter_velocity`` /
    ``filter_torque``, daqp)."""
    level, here, request = case
    if level == 1:
        filter_velocity(here, request, PARAMS)
    else:
        filter_torque(here, request, MODEL, LIMIT, PARAMS)


def measure_per_level(cases: list, fn) -> dict:
    """Median and p95 time [us] of ``fn(case)`` per level; the first calls compile (not
    timed)."""
    for case in cases[:2]:
        fn(case)
    out = {}
    for level in (1, 2):
        times = []
        for case in (c for c in cases if c[0] == level):
            start = time.perf_counter()
            fn(case)
            times.append(time.perf_counter() - start)
        t = np.array(times) * 1e6
        out[f"level{level}"] = {
            "median_us": float(np.median(t)),
            "p95_us": float(np.percentile(t, 95)),
        }
    return out


def measure(qps: list, backends: tuple[str, ...]) -> dict:
    """Per backend: times [us], failures, infeasible count, solutions."""
    out = {}
    for name in backends:
        times, xs, failed, infeasible = [], [], 0, 0
        for qp in qps:
            start = time.perf_counter()
            try:
                sol = solve_filter_qp(qp.P, qp.q, qp.G, qp.h, qp.lb, qp.ub, 1e6, name)
            except Exception:
                failed += 1
                xs.append(np.full(2, np.nan))
                continue
            times.append(time.perf_counter() - start)
            xs.append(sol.x)
            infeasible += not sol.feasible
        out[name] = {
            "times": np.array(times) * 1e6,
            "x": np.array(xs),
            "failed": failed,
            "infeasible": infeasible,
        }
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--qps", type=int, default=2000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--json", metavar="OUT.json")
    args = parser.parse_args(argv)
    warnings.simplefilter("ignore")  # the sparse backends' conversion and status warnings
    backends = tuple(b for b in BACKENDS if b in qpsolvers.available_solvers)
    cases = sample_cases(args.qps, args.seed)
    built = measure_per_level(cases, build)
    whole = measure_per_level(cases, run_filter)
    qps = [build(case) for case in cases]
    rows = [len(qp.h) for qp in qps]
    results = measure(qps, backends)
    reference = np.nanmedian(np.stack([r["x"] for r in results.values()]), axis=0)
    scale = 1.0 + np.abs(reference)
    print(f"{len(qps)} QPs, barrier rows per QP: median {int(np.median(rows))}, max {max(rows)}")
    for level, b in built.items():
        print(f"building a {level} QP: median {b['median_us']:.1f} us, p95 {b['p95_us']:.1f} us")
    for level, b in whole.items():
        print(
            f"filter, {level}, built and solved: median {b['median_us']:.1f} us, "
            f"p95 {b['p95_us']:.1f} us"
        )
    print(
        f"{'backend':<10} {'median us':>10} {'p95 us':>8} {'failed':>7} {'infeasible':>10} "
        f"{'max rel diff':>13}"
    )
    summary = {}
    for name, r in results.items():
        diff = float(np.nanmax(np.abs(r["x"] - reference) / scale))
        summary[name] = {
            "median_us": float(np.median(r["times"])),
            "p95_us": float(np.percentile(r["times"], 95)),
            "failed": r["failed"],
            "infeasible": r["infeasible"],
            "max_rel_diff": diff,
        }
        s = summary[name]
        print(
            f"{name:<10} {s['median_us']:>10.1f} {s['p95_us']:>8.1f} {s['failed']:>7d} "
            f"{s['infeasible']:>10d} {diff:>13.2e}"
        )
    if args.json:
        with open(args.json, "w", encoding="utf-8") as fh:
            json.dump(
                {
                    "qps": len(qps),
                    "seed": args.seed,
                    "build": built,
                    "filter": whole,
                    "backends": summary,
                },
                fh,
                indent=2,
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
