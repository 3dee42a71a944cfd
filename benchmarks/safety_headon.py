"""Two of the paper's robots head-on on MuJoCo, each filtering its torque with the level-2
barrier filter (formation_ctrl.safety.filter_torque) from what it hears within R_hi = 5 m.

Both start 14 m apart (axles; 0.3 m lateral offset) rolling at ``speed`` towards each other
and ask the torque that holds that speed; the filter's nominal model is the paper's robot
(the values the scenario would state), the motors' limit 300 N m, control period 2 ms = the
physics step, 5 s. Printed per (gamma, speed): the smallest gap ||q_ij|| - (R_lo_i +
R_lo_j) (the margin is 0.1 m), robot-ticks whose QP was infeasible or whose certificate
did not hold (FilterInfo.certified), hull-contact ticks and the largest wheel slip.

    python benchmarks/safety_headon.py [--gains 1,2,4] [--speeds 1,2,3] [--wheel-force F]

``--wheel-force F`` [N] adds the filter's traction bound (BarrierParams.wheel_force_limit).
"""

from __future__ import annotations

import argparse

import numpy as np

from formation_ctrl.params import PAPER_ROBOT
from formation_ctrl.plants.mujoco import MujocoPlant
from formation_ctrl.safety import BarrierParams, NominalDynamics, Situation, filter_torque
from formation_ctrl.sensing import who_hears

R_LO, R_HI, LIMIT, DT, STEPS = 1.8, 5.0, 300.0, 0.002, 2500


def head_on(gain: float, speed: float, wheel_force: float | None = None) -> dict:
    """One run; the numbers of the module docstring."""
    model = NominalDynamics.of(PAPER_ROBOT)
    params = BarrierParams(barrier_gain=gain, margin=0.1, wheel_force_limit=wheel_force)
    plant = MujocoPlant(
        np.array([[0.0, 0.0, 0.0], [14.0, 0.3, np.pi]]),
        vel0=np.full((2, 2), [speed, 0.0]),
        torque_limit=LIMIT,
    )
    request = np.full(2, PAPER_ROBOT.D_bar[0, 0] * speed / PAPER_ROBOT.r)  # holds the speed
    out = {"min_gap": np.inf, "infeasible": 0, "uncertified": 0, "contacts": 0, "slip": 0.0}
    for _ in range(STEPS):
        s = plant.read()
        heard = who_hears(s.pose[:, :2], np.full(2, R_HI))
        tau = np.zeros((2, 2))
        for i in range(2):
            js = heard.of(i)
            here = Situation.of(
                s.pose[i], s.vel[i], R_LO, s.pose[js], s.vel[js], np.full(len(js), R_LO)
            )
            tau[i], info = filter_torque(here, request, model, LIMIT, params)
            out["infeasible"] += info.infeasible
            out["uncertified"] += not info.certified
        plant.apply(tau)
        out["contacts"] += len(plant.advance(DT).contacts)
        s = plant.read()
        slip = np.hypot(s.vel[:, 0] - s.body_vel[:, 0], s.body_vel[:, 1])
        out["slip"] = max(out["slip"], float(slip.max()))
        gap = float(np.linalg.norm(s.pose[0, :2] - s.pose[1, :2])) - 2 * R_LO
        out["min_gap"] = min(out["min_gap"], gap)
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--gains", default="1,2,4")
    parser.add_argument("--speeds", default="1,2,3")
    parser.add_argument("--wheel-force", type=float, default=None)
    args = parser.parse_args(argv)
    print(
        f"{'gamma':>5} {'speed':>5} {'min gap m':>9} {'infeasible':>10} {'uncertified':>11} "
        f"{'contacts':>8} {'slip m/s':>8}   (robot-ticks of {2 * STEPS})"
    )
    for gain in (float(g) for g in args.gains.split(",")):
        for speed in (float(v) for v in args.speeds.split(",")):
            r = head_on(gain, speed, args.wheel_force)
            print(
                f"{gain:>5g} {speed:>5g} {r['min_gap']:>9.3f} {r['infeasible']:>10d} "
                f"{r['uncertified']:>11d} {r['contacts']:>8d} {r['slip']:>8.2f}"
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
