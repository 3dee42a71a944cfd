"""The physics side of the N = 1000 decision (docs/performance.md): bare ``mj_step`` cost of
a grid team at several physics steps, and one robot's agreement with eq. (5) of [Do2008]
at the same steps.

    python benchmarks/physics_options.py [--n 1000] [--seconds 3]
"""

from __future__ import annotations

import argparse
import math
import time

import mujoco
import numpy as np
from agreement import PROFILES, compare

from formation_ctrl.plants.mujoco import MujocoPlant

STEPS = (0.002, 0.004, 0.008)
HOLD = 0.008  # s: torques held this long in both measurements (a whole number of steps)


def step_cost(n: int, timestep: float, seconds: float) -> float:
    """Wall time per simulated second of ``n`` robots on a 4.5 m grid rolling at 1 m/s."""
    cols = math.ceil(math.sqrt(n))
    k = np.arange(n)
    pose0 = np.column_stack([4.5 * (k % cols), 4.5 * (k // cols), np.zeros(n)])
    plant = MujocoPlant(pose0, vel0=np.tile([1.0, 0.0], (n, 1)), timestep=timestep)
    plant.apply(np.full((n, 2), 60.0))
    nstep = round(HOLD / timestep)
    t0, calls = time.perf_counter(), 0
    while time.perf_counter() - t0 < seconds:
        mujoco.mj_step(plant.model, plant.data, nstep)
        calls += 1
    return (time.perf_counter() - t0) / (calls * HOLD)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--n", type=int, default=1000)
    p.add_argument("--seconds", type=float, default=3.0, help="wall time per step size")
    args = p.parse_args()
    for h in STEPS:
        cost = step_cost(args.n, h, args.seconds)
        print(
            f"N={args.n} step {h * 1e3:g} ms: {cost:.3f} s wall per simulated s "
            f"({1 / cost:.3f}x real time)",
            flush=True,
        )
    for h in STEPS:
        for profile in PROFILES:
            if not profile.within_traction:
                continue
            a = compare(profile, control_dt=HOLD, timestep=h)
            print(
                f"step {h * 1e3:g} ms, {profile.name}: position {a.max_err_pos * 1e3:.2f} mm, "
                f"heading {a.max_err_phi:.2e} rad, v {a.rel_err_v:.1%}, w {a.rel_err_w:.1%}, "
                f"lateral slip {a.max_lateral_slip * 1e3:.2f} mm/s",
                flush=True,
            )


if __name__ == "__main__":
    main()
