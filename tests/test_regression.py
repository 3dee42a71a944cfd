"""No optimisation changes a run: short runs of shipped scenarios record the same
trajectory, torques, estimates and team series as the references in tests/data/ (to 1e-9),
in-process and, for the paper's team, one process per robot.

The references were recorded before any speed work (benchmarks/reference.py writes them).
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

_SPEC = importlib.util.spec_from_file_location(
    "bench_reference", Path(__file__).resolve().parents[1] / "benchmarks" / "reference.py"
)
reference = importlib.util.module_from_spec(_SPEC)
_SPEC.loader.exec_module(reference)


@pytest.mark.parametrize("name", sorted(reference.REFERENCE_RUNS))
def test_run_matches_reference(name: str, tmp_path: Path) -> None:
    deviation = reference.compare(name, reference.record(name, tmp_path))
    worst = max(deviation, key=deviation.get)
    assert deviation[worst] <= reference.TOLERANCE, f"{name}/{worst}: {deviation[worst]:.3g}"
    assert set(deviation) >= {"position", "tau", "theta_hat", "team/min_gap", "team/lyapunov"}


def test_processes_match_reference(tmp_path: Path) -> None:
    path = reference.record("smoke", tmp_path, processes=True)
    deviation = reference.compare("smoke", path)
    worst = max(deviation, key=deviation.get)
    assert deviation[worst] <= reference.TOLERANCE, f"--processes/{worst}: {deviation[worst]:.3g}"


def test_a_changed_run_is_caught(tmp_path: Path) -> None:
    """The comparison can fail: the paper's team from another seed (other initial
    headings), same horizon and shapes, deviates from the reference by far more than 1e-9."""
    scenario, horizon = reference.REFERENCE_RUNS["paper_physical"]
    resolved = reference.load_scenario(reference.ROOT / scenario).resolve(seed=1, horizon=horizon)
    path = tmp_path / "seed1.rrd"
    assert reference.run_scenario(resolved, path).status == "completed"
    deviation = reference.compare("paper_physical", path)
    assert deviation["tau"] > 1.0
    assert deviation["position"] > 1e-3
