"""Cost and robustness of the barrier filter's QP (formation_ctrl.safety) per backend.

The QPs are the filter's own, built by ``velocity_qp`` / ``torque_qp`` from sampled states
of the paper's robots: each robot at a random pose and speed among ``--robots`` robots
scattered so that pairs fall inside each other's band, with a few cylinders, hearing the
robots and obstacles inside R_hi = 5 m; level 2 requests random torques in [-400, 400] N m
under a 300 N m limit (so that some QPs are infeasible, as on the paper's start). Each QP
is solved by ``solve_filter_qp`` (the least-violating fallback included) with every backend;
reported per backend: the median and 95th-percentile time per QP [us], how many QPs it
failed, and the largest difference of its solution from the median of all backends.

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
from formation_ctrl.safety import BarrierParams, NominalDynamics, Situation
from formation_ctrl.safety.filter import torque_qp, velocity_qp
from formation_ctrl.safety.qp import solve_filter_qp
from formation_ctrl.sensing import who_hears
from formation_ctrl.world import Discs, StaticWorld
from formation_ctrl.world.sensing import obstacles_in_disc

BACKENDS = ("daqp", "quadprog", "osqp", "clarabel")
R_LO, R_HI, LIMIT = 1.8, 5.0, 300.0


def sample_qps(count: int, seed: int, robots: int = 12) -> list:
    """``count`` filter QPs (half level 1, half level 2) from random team states."""
    rng = np.random.default_rng(seed)
    params = BarrierParams(barrier_gain=1.0, margin=0.1, projection_distance=0.1)
    model = NominalDynamics.of(PAPER_ROBOT)
    world = StaticWorld(
        names=("c0", "c1", "c2"),
        discs=Discs(
            center=np.array([[6.0, 6.0], [12.0, 2.0], [3.0, 12.0]]),
            radius=np.full(3, 1.0),
            owner=np.arange(3),
        ),
    )
    qps = []
    while len(qps) < count:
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
            if len(qps) % 2 == 0:
                qp = velocity_qp(here, [rng.uniform(0, 2.5), rng.uniform(-1, 1)], params)
            else:
                qp = torque_qp(here, rng.uniform(-400, 400, 2), model, LIMIT, params)
            qps.append(qp)
    return qps[:count]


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
    qps = sample_qps(args.qps, args.seed)
    rows = [len(qp.h) for qp in qps]
    results = measure(qps, backends)
    reference = np.nanmedian(np.stack([r["x"] for r in results.values()]), axis=0)
    scale = 1.0 + np.abs(reference)
    print(f"{len(qps)} QPs, barrier rows per QP: median {int(np.median(rows))}, max {max(rows)}")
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
            json.dump({"qps": len(qps), "seed": args.seed, "backends": summary}, fh, indent=2)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
