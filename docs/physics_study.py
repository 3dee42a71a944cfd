"""Screen the physical options of the testbed on the Fig. 4 team (docs/paper_on_physics.md).

Each configuration is ``scenarios/paper_fig4.yaml`` with a few named YAML overrides (dotted
paths); nothing else changes, so the law of [Do2008], its gains, robot, reference and
formation stay the paper's unless a row says otherwise. Every run is recorded (the
recording holds the full YAML it ran) and summarised with ``formation-ctrl inspect``'s
numbers. Usage (from the repository root):

    python docs/physics_study.py --horizon 10 --jobs 2 [--only NAME ...] [--out DIR]

prints one markdown table row per configuration.
"""

from __future__ import annotations

import argparse
import copy
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import yaml

from formation_ctrl.recording import read_recording
from formation_ctrl.recording.metrics import summarize
from formation_ctrl.runner.run import run_scenario
from formation_ctrl.scenario import load_scenario_text

REPO = Path(__file__).resolve().parents[1]
BASE = REPO / "scenarios" / "paper_fig4.yaml"

# A start with every pair >= 5 m = b_ij apart (outside the sensing band: beta_ij = 0 at t0)
# and headings within pi of alpha_phi(t0) (no robot turns the long way round).
RINGS = {
    "team.positions": {
        "generator": "paper_rings",
        "outer_radius": 10.5,
        "inner_radius": 5.25,
        "per_ring": 6,
    }
}
GENTLE = RINGS | {"team.headings.mode": "near_alpha_phi"}
VIRTUAL = {"team.omega0": "virtual"}  # wheels at the virtual controls at t0


def decagon(radius: float) -> dict:
    """Start on the formation's own decagon scaled to ``radius`` (10 m: at the places)."""
    return {
        "team.positions": {"generator": "polygon", "radius": radius},
        "team.headings.mode": "near_alpha_phi",
    }


def placed(radius: float) -> dict:
    """Start on the decagon scaled to ``radius``, every robot facing the reference's
    direction phi_od(0) = atan2(1, 1) and rolling at its virtual controls."""
    return {
        "team.positions": {"generator": "polygon", "radius": radius},
        "team.headings": {"mode": "explicit", "values": [0.7853981633974483] * 10},
        "team.omega0": "virtual",
    }


IDEAL_HOLD = {"plant.kind": "ideal", "plant.ideal.mode": "sampled", "torque_limit": 300.0}
MS1 = {"plant.mujoco.timestep": 0.001, "control_dt": 0.001}  # 1 ms physics step and period
TRUE_FROZEN = {"team.theta_hat0": {"fraction": 1.0}, "adaptation.enabled": False}
ANTI_WINDUP = {"adaptation.freeze_while_saturated": True}
# Known bounds: every term of Theta within [0.25, 4] x its true value; the cross terms
# d12, d21 (true 0) within +-2 N m s.
PROJECTION = {
    "adaptation.projection": {
        "lower": [0.0253125, 2.5, -2.0, 0.09125, 0.10125, -2.0, 2.5, 0.2130875],
        "upper": [0.405, 40.0, 2.0, 1.46, 1.62, 2.0, 40.0, 3.4094],
    }
}

CONFIGS: dict[str, dict] = {
    "literal": {},
    "literal_virtual": VIRTUAL,
    "rings_1ms": RINGS | MS1,
    "gentle_1ms": GENTLE | MS1,
    "gentle_1ms_virtual": GENTLE | MS1 | VIRTUAL,
    "gentle_1ms_antiwindup": GENTLE | MS1 | ANTI_WINDUP,
    "gentle_1ms_antiwindup_proj": GENTLE | MS1 | ANTI_WINDUP | PROJECTION,
    "gentle_1ms_antiwindup_margin": GENTLE | MS1 | ANTI_WINDUP | {"gains.a_ij": 3.8},
    "gentle_1ms_true_frozen": GENTLE | MS1 | TRUE_FROZEN,
    "gentle_2ms_true_frozen": GENTLE | TRUE_FROZEN,
    "gentle_2ms_antiwindup_proj": GENTLE | ANTI_WINDUP | PROJECTION,
    # the paper's free gains varied (a named choice, derivation.md §8) on the ring start
    "gentle_2ms_antiwindup_proj_k0_0.05": GENTLE | ANTI_WINDUP | PROJECTION | {"gains.k0": 0.05},
    "gentle_2ms_antiwindup_proj_k_1": GENTLE | ANTI_WINDUP | PROJECTION | {"gains.k": 1.0},
    "gentle_2ms_antiwindup_proj_L_1": GENTLE | ANTI_WINDUP | PROJECTION | {"gains.L": 1.0},
    "gentle_2ms_antiwindup_proj_L_16": GENTLE | ANTI_WINDUP | PROJECTION | {"gains.L": 16.0},
    "gentle_2ms_antiwindup_proj_Gamma_0.02": GENTLE
    | ANTI_WINDUP
    | PROJECTION
    | {"gains.Gamma": 0.02},
    "gentle_1ms_true_frozen_idealplant": GENTLE | MS1 | TRUE_FROZEN | IDEAL_HOLD,
    "gentle_1ms_antiwindup_proj_idealplant": GENTLE | MS1 | ANTI_WINDUP | PROJECTION | IDEAL_HOLD,
    "decagon10_1ms": decagon(10.0) | MS1,
    "decagon12_1ms": decagon(12.0) | MS1,
    "decagon12_1ms_antiwindup_proj": decagon(12.0) | MS1 | ANTI_WINDUP | PROJECTION,
    "decagon12_1ms_true_frozen": decagon(12.0) | MS1 | TRUE_FROZEN,
    "decagon15_1ms_antiwindup_proj": decagon(15.0) | MS1 | ANTI_WINDUP | PROJECTION,
    "decagon12_2ms_antiwindup_proj": decagon(12.0) | ANTI_WINDUP | PROJECTION,
    "decagon12_2ms": decagon(12.0),
    "decagon12_2ms_virtual_antiwindup_proj": decagon(12.0) | VIRTUAL | ANTI_WINDUP | PROJECTION,
    "decagon12_2ms_true_frozen": decagon(12.0) | TRUE_FROZEN,
    "decagon8_2ms_antiwindup_proj": decagon(8.0) | ANTI_WINDUP | PROJECTION,
    "decagon15_2ms_antiwindup_proj": decagon(15.0) | ANTI_WINDUP | PROJECTION,
    "decagon12_2ms_antiwindup": decagon(12.0) | ANTI_WINDUP,
    "decagon12_2ms_proj": decagon(12.0) | PROJECTION,
    "placed10_1ms": placed(10.0) | MS1,
    "placed11_1ms": placed(11.0) | MS1,
    "placed12_1ms": placed(12.0) | MS1,
    "placed11_1ms_antiwindup_proj": placed(11.0) | MS1 | ANTI_WINDUP | PROJECTION,
    "placed12_1ms_antiwindup_proj": placed(12.0) | MS1 | ANTI_WINDUP | PROJECTION,
    "placed12_1ms_true_frozen": placed(12.0) | MS1 | TRUE_FROZEN,
    "placed10_2ms": placed(10.0),
}

COLUMNS = (
    "status",
    "t_end",
    "min_gap_m",
    "min_gap_time_s",
    "contacts",
    "settle_time_s",
    "final_position_error_m",
    "final_heading_error_rad",
    "peak_torque_nm",
    "peak_requested_torque_nm",
    "saturated_fraction",
    "max_wheel_slip_mps",
    "wall_s",
    "size_MB",
)


def scenario_text(overrides: dict, horizon: float, name: str) -> str:
    """paper_fig4.yaml with ``overrides`` ({dotted.path: value}) and ``horizon`` [s]."""
    data = yaml.safe_load(BASE.read_text())
    data["name"], data["horizon"] = f"paper_fig4_{name}", horizon
    for path, value in overrides.items():
        *parents, key = path.split(".")
        node = data
        for p in parents:
            node = node.setdefault(p, {})
        node[key] = copy.deepcopy(value)
    return yaml.safe_dump(data, sort_keys=False)


def run_one(name: str, horizon: float, out_dir: Path) -> dict:
    """Run configuration ``name`` for ``horizon`` s; its summary plus wall time and size."""
    text = scenario_text(CONFIGS[name], horizon, name)
    sc = load_scenario_text(text, f"{name}.yaml", BASE.parent).resolve()
    out = out_dir / f"{name}.rrd"
    start = time.perf_counter()
    outcome = run_scenario(sc, out)
    summary = summarize(read_recording(out))
    summary.update(
        name=name,
        t_end=outcome.t_end,
        wall_s=time.perf_counter() - start,
        size_MB=out.stat().st_size / 1e6,
    )
    return summary


def _cell(value: object) -> str:
    if isinstance(value, float):
        return f"{value:.3g}"
    return "–" if value is None else str(value)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--horizon", type=float, default=10.0)
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--only", nargs="*", default=list(CONFIGS))
    ap.add_argument("--out", type=Path, default=Path("/tmp/physics_study"))
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    print("| config | " + " | ".join(COLUMNS) + " |")
    print("|" + "---|" * (len(COLUMNS) + 1), flush=True)
    with ProcessPoolExecutor(max_workers=args.jobs) as pool:
        futures = [pool.submit(run_one, n, args.horizon, args.out) for n in args.only]
        for fut in futures:
            s = fut.result()
            print(f"| {s['name']} | " + " | ".join(_cell(s[c]) for c in COLUMNS) + " |", flush=True)


if __name__ == "__main__":
    main()
