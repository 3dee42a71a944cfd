"""The consensus baseline's numbers in docs/controllers.md: each consensus scenario's team
in closed loop, the per-robot controllers on the ideal channel
(formation_ctrl.controllers.testing.close_loop), on MuJoCo or the ideal plant (eq. 5 of
[Do2008]). Usage (from the repository root):

    python docs/consensus_study.py [--plant mujoco|ideal] [--seed S ...] [NAME ...]

prints one markdown table row per scenario (default: both) and seed (default: the file's;
the seed draws the initial headings where the team's headings are drawn). The team, start, reference
and plant settings are those of the scenario each consensus scenario takes its team from
(tests/controllers/test_consensus_closed_loop.py checks that they agree); the controller
params, control period, torque limit and horizon are the consensus scenario's own.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import yaml

from formation_ctrl.controllers.consensus import Consensus
from formation_ctrl.controllers.testing import Trace, close_loop, make_team, robot_infos
from formation_ctrl.plants.ideal import IdealPlant
from formation_ctrl.plants.mujoco import MujocoPlant
from formation_ctrl.scenario import load_scenario
from formation_ctrl.scenario.resolve import ResolvedScenario

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"
SOURCES = {"consensus_smoke": "smoke", "consensus_fig4_physical": "paper_fig4_physical"}
"""Each consensus scenario and the scenario whose team and start it takes."""


def scenario_yaml(name: str) -> dict:
    """``scenarios/NAME.yaml`` as parsed YAML."""
    return yaml.safe_load((SCENARIOS / f"{name}.yaml").read_text())


def consensus_loop(
    name: str, plant_kind: str, seed: int | None = None
) -> tuple[Trace, ResolvedScenario]:
    """Scenario ``name``'s run over its horizon on ``plant_kind`` ("mujoco" or "ideal"),
    with ``seed`` instead of the file's if given."""
    mine = scenario_yaml(name)
    run = load_scenario(SCENARIOS / f"{SOURCES[name]}.yaml").resolve(seed=seed)
    dt, limit = mine["control_dt"], mine["torque_limit"]
    infos = robot_infos(run.offsets, run.R_hi[0], run.R_lo[0], limit, dt)
    team = make_team(Consensus, infos, mine["controller"]["params"])
    if plant_kind == "ideal":
        plant = IdealPlant(run.params[0], run.pose0, omega0=run.omega0)
    else:
        timestep = mine["plant"]["mujoco"]["timestep"]
        plant = MujocoPlant(
            run.pose0,
            run.omega0,
            model_path=run.model_paths[0],
            timestep=timestep,
            torque_limit=limit,
        )
    return close_loop(plant, team, infos, run.reference, dt, mine["horizon"]), run


def position_errors(trace: Trace, run: ResolvedScenario) -> np.ndarray:
    """(T, N) |q_i - q_od - l_i| [m] (eq. 8 of [Do2008])."""
    q_od = np.array([run.reference.sample(t).q_od for t in trace.t])
    return np.linalg.norm(trace.pose[:, :, :2] - q_od[:, None] - run.offsets[None], axis=2)


def closest_pair(trace: Trace) -> float:
    """The smallest distance between two robots' P0 over the run [m]."""
    q = trace.pose[:, :, :2]
    gap = np.linalg.norm(q[:, :, None] - q[:, None], axis=-1)
    n = q.shape[1]
    gap[:, np.arange(n), np.arange(n)] = np.inf
    return float(gap.min())


def settle_time(trace: Trace, errors: np.ndarray, tol: float = 0.1) -> float | None:
    """The first tick time from which every position error stays below ``tol`` [s]."""
    above = np.flatnonzero(errors.max(axis=1) >= tol)
    if above.size == 0:
        return float(trace.t[0])
    return None if above[-1] + 1 == trace.t.size else float(trace.t[above[-1] + 1])


def row(name: str, plant_kind: str, seed: int | None) -> None:
    """Print the markdown row of one run."""
    trace, run = consensus_loop(name, plant_kind, seed)
    err = position_errors(trace, run)
    settle = "never" if (t := settle_time(trace, err)) is None else f"{t:.2f}"
    print(
        f"| {name} | {run.seed} | {plant_kind} | {settle} | {err[-1].max():.2e} "
        f"| {closest_pair(trace):.2f} | {int(trace.contacts.sum())} "
        f"| {np.abs(trace.tau).max():.1f} |"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("names", nargs="*", metavar="NAME", help=f"of {sorted(SOURCES)}")
    ap.add_argument("--plant", choices=["mujoco", "ideal"], default="mujoco")
    ap.add_argument("--seed", type=int, nargs="+", default=[None])
    args = ap.parse_args()
    for name in set(args.names) - set(SOURCES):
        ap.error(f"unknown scenario {name!r}; allowed: {', '.join(sorted(SOURCES))}")
    print(
        "| scenario | seed | plant | settle < 0.1 m [s] | final max error [m] | closest pair [m] "
        "| contacts | peak torque [N m] |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for name in args.names or sorted(SOURCES):
        for seed in args.seed:
            row(name, args.plant, seed)


if __name__ == "__main__":
    main()
