"""What the ``formation-ctrl`` command imports before it does anything (issue 13's start-up
targets, docs/performance.md): argument parsing imports none of the heavy libraries nor the
controllers registry, world or safety packages, and ``inspect`` reads a recording without
Rerun's Python package, numba, scipy or MuJoCo. Checked in a fresh interpreter, since the
test process itself has imported everything."""

from __future__ import annotations

import json
import subprocess
import sys

_IMPORTED = """
import contextlib, io, json, sys
from formation_ctrl.cli import main
with contextlib.redirect_stdout(io.StringIO()):
    try:
        code = main(sys.argv[1:])
    except SystemExit as done:
        code = done.code
print(json.dumps({"code": code, "modules": sorted(sys.modules)}))
"""


def _imported(*argv: str) -> tuple[int, set[str]]:
    done = subprocess.run(
        [sys.executable, "-c", _IMPORTED, *argv], capture_output=True, text=True, check=True
    )
    found = json.loads(done.stdout.strip().splitlines()[-1])
    return found["code"], set(found["modules"])


def _heavy(modules: set[str], names: tuple[str, ...]) -> set[str]:
    return {m for m in modules if any(m == n or m.startswith(n + ".") for n in names)}


def test_argument_parsing_imports_no_heavy_library_or_package():
    code, modules = _imported("--help")
    assert code == 0
    heavy = (
        "numba",
        "scipy",
        "rerun",
        "mujoco",
        "trimesh",
        "yourdfpy",
        "matplotlib",
        "formation_ctrl.controllers.registry",
        "formation_ctrl.world",
        "formation_ctrl.safety",
        "formation_ctrl.runner",
    )
    assert _heavy(modules, heavy) == set()


def test_inspect_reads_a_recording_without_rerun_numba_scipy_or_mujoco(smoke_recordings):
    code, modules = _imported("inspect", str(smoke_recordings[0]))
    assert code == 0
    assert _heavy(modules, ("numba", "scipy", "rerun", "mujoco", "matplotlib")) == set()
    assert "rerun_bindings" in modules  # it did read the file, with Rerun's native reader


def test_the_scenario_schema_imports_no_law_numba_or_simulator():
    """The schema's plant kinds come from the plant registry, which names its classes
    without importing them: validating a file needs neither the law nor a plant."""
    code = (
        "import json, sys; import formation_ctrl.scenario.schema; "
        "print(json.dumps(sorted(sys.modules)))"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    modules = set(json.loads(done.stdout.strip().splitlines()[-1]))
    assert "formation_ctrl.plants.registry" in modules
    heavy = (
        "numba",
        "scipy",
        "mujoco",
        "rerun",
        "formation_ctrl.control",
        "formation_ctrl.controllers",
        "formation_ctrl.plants.ideal",
        "formation_ctrl.plants.mujoco",
    )
    assert _heavy(modules, heavy) == set()
