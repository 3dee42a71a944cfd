"""``benchmarks/bench.py`` runs from the README (issue 14's measure): a short version of
every part but the regression check and the ideal run (tested on their own:
tests/test_regression.py, tests/runner/test_continuous.py). It checks that the bench runs
and reports, not how fast anything is (no wall-clock assertions: the machine is shared).
The bench broke once without a test noticing (it patched runner names that had moved)."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import pytest
from conftest import ROOT


@pytest.mark.slow
def test_the_bench_runs_every_part_and_reports_its_ratios(tmp_path):
    out = tmp_path / "bench.json"
    argv = [sys.executable, str(ROOT / "benchmarks" / "bench.py"), "--skip", "regression,ideal"]
    argv += ["--horizon", "0.3", "--processes-horizon", "0.2", "--scaling-horizon", "0.2"]
    argv += ["--sizes", "10", "--sweep-seeds", "2", "--sweep-horizon", "0.2"]
    argv += ["--batch-sizes", "1,2", "--batch-horizon", "0.2", "--json", str(out)]
    done = subprocess.run(argv, capture_output=True, text=True, cwd=ROOT, timeout=1200)
    assert done.returncode == 0, done.stderr[-3000:]
    assert "Traceback" not in done.stderr
    found = json.loads(out.read_text())
    paper = found["paper"]
    assert paper["status"] == "completed" and paper["ticks"] == 150
    assert paper["replay_max_qpos_diff"] == 0.0  # the replayed physics is the run's
    for key in ("ratio_to_physics", "cpu_ratio_to_physics", "processes_ratio"):
        assert math.isfinite(paper[key]) and paper[key] > 0.0, key
    assert {"physics", "control", "observe", "compiled"}.issubset(paper["breakdown_s"])
    assert [row["n"] for row in found["scaling"]] == [10]
    assert found["scaling"][0]["status"] == "completed"
    sweep = found["sweep"]
    assert sweep["seeds"] == 2 and sweep["statuses"] == {"completed": 2}
    assert math.isfinite(sweep["ratio"]) and math.isfinite(sweep["cpu_ratio"])
    assert [row["copies"] for row in found["batch"]] == [1, 2]
