"""The recorded trajectory that no optimisation may change (to 1e-9), for bench.py and
tests/test_regression.py.

``REFERENCE_RUNS`` names short runs of shipped scenarios; ``trajectory(path)`` reads the
float64 series of a recording (poses come back float32 from Rerun, so positions are taken
as q_d + position error); ``record(name, out_dir)`` runs one; ``compare`` returns the
largest absolute deviation per series against ``tests/data/reference_<name>.npz``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from formation_ctrl.recording import layout
from formation_ctrl.recording.reader import read_recording
from formation_ctrl.runner.run import run_scenario
from formation_ctrl.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "tests" / "data"
TOLERANCE = 1e-9
# name -> (scenario file, horizon [s])
REFERENCE_RUNS = {
    "paper_physical": ("scenarios/paper_fig4_physical.yaml", 1.0),
    "smoke": ("scenarios/smoke.yaml", 0.5),
}
_TEAM_KEYS = (
    layout.MIN_GAP.name,
    layout.LYAPUNOV.name,
    layout.PEAK_TAU.name,
    layout.MAX_SLIP.name,
    layout.SAFETY_VIOLATIONS.name,
    layout.CONTACTS.name,
)


def trajectory(path: Path) -> dict[str, np.ndarray]:
    """The float64 series of a recording that define its trajectory and control."""
    data = read_recording(path)
    out = {
        "time": data.time,
        "position": data.q_d + data.position_error,
        "heading_error": data.heading_error,
        "vel": data.vel,
        "tau": data.tau,
        "tau_requested": data.tau_requested,
        "theta_hat": data.theta_hat,
        "slip": data.slip,
    }
    if data.alpha is not None:
        out["alpha"] = data.alpha
    out.update({f"team/{k}": data.team[k] for k in _TEAM_KEYS})
    return out


def record(name: str, out_dir: Path, processes: bool = False) -> Path:
    """Run reference ``name`` and return its recording."""
    scenario, horizon = REFERENCE_RUNS[name]
    resolved = load_scenario(ROOT / scenario).resolve(horizon=horizon)
    path = Path(out_dir) / f"{name}.rrd"
    outcome = run_scenario(resolved, path, processes=processes)
    if outcome.status != "completed":
        raise RuntimeError(f"reference run {name}: {outcome.status} ({outcome.reason})")
    return path


def reference_file(name: str) -> Path:
    return DATA / f"reference_{name}.npz"


def compare(name: str, path: Path) -> dict[str, float]:
    """Largest |current - reference| per series (nan-aware: nan where both are nan = 0)."""
    ref = np.load(reference_file(name))
    now = trajectory(path)
    if set(ref.files) != set(now):
        raise AssertionError(f"{name}: series differ: {sorted(set(ref.files) ^ set(now))}")
    out = {}
    for key in ref.files:
        a, b = ref[key], now[key]
        if a.shape != b.shape:
            raise AssertionError(f"{name}/{key}: shape {b.shape}, reference {a.shape}")
        same_nan = np.isnan(a) == np.isnan(b)
        if not np.all(same_nan):
            out[key] = float("inf")
            continue
        diff = np.abs(np.where(np.isnan(a), 0.0, a - b))
        out[key] = float(diff.max()) if diff.size else 0.0
    return out


if __name__ == "__main__":  # regenerate the references (only before an intended change)
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        for ref_name in REFERENCE_RUNS:
            arrays = trajectory(record(ref_name, Path(tmp)))
            np.savez_compressed(reference_file(ref_name), **arrays)
            print(ref_name, {k: v.shape for k, v in arrays.items()})
