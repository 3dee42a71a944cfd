"""Shared test fixtures."""

from __future__ import annotations

import contextlib
import io
from pathlib import Path

import pytest

SMOKE = Path(__file__).resolve().parents[1] / "scenarios" / "smoke.yaml"


@pytest.fixture(scope="session")
def smoke_recordings(tmp_path_factory) -> tuple[Path, Path]:
    """Two short recordings of scenarios/smoke.yaml written by ``formation-ctrl run``:
    0.3 s and 0.6 s of simulated time (so their metrics differ)."""
    from formation_ctrl.cli import main

    folder = tmp_path_factory.mktemp("smoke_recordings")
    paths = (folder / "short.rrd", folder / "long.rrd")
    for path, horizon in zip(paths, ("0.3", "0.6"), strict=True):
        with contextlib.redirect_stdout(io.StringIO()):  # not into a test's capsys
            assert main(["run", str(SMOKE), "-o", str(path), "--horizon", horizon]) == 0
    return paths
