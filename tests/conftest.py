"""Helpers and fixtures shared by the tests."""

from __future__ import annotations

import contextlib
import io
import os
import subprocess
import sys
import uuid
from collections.abc import Callable, Iterator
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
ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ROOT / "scenarios"
EXE = [sys.executable, "-m", "formation_ctrl.cli"]


@contextlib.contextmanager
def _mounted(tmp_path: Path, options: str) -> Iterator[Path]:
    """A fresh tmpfs at a folder of ``tmp_path`` mounted with ``options``; the test is
    skipped where mounting is not allowed (not root, no tmpfs, a container without
    CAP_SYS_ADMIN)."""
    where = tmp_path / f"mnt_{uuid.uuid4().hex[:8]}"
    where.mkdir()
    mount = subprocess.run(["mount", "-t", "tmpfs", "-o", options, "tmpfs", str(where)],
                           capture_output=True, text=True)  # fmt: skip
    if mount.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here ({mount.stderr.strip() or 'mount failed'})")
    try:
        yield where
    finally:
        subprocess.run(["umount", "-l", str(where)], capture_output=True)


@pytest.fixture
def small_tmpfs(tmp_path: Path) -> Iterator[Callable[[str], contextlib.AbstractContextManager]]:
    """``small_tmpfs("size=64k")`` / ``small_tmpfs("ro,size=64k")``: a context manager
    giving a mounted tmpfs (a full disk, a read-only folder), or skipping the test."""
    yield lambda options: _mounted(tmp_path, options)


PROGRESS = ("formation-ctrl: simulated ", "formation-ctrl: compiling the control law",
            "formation-ctrl: compiled: ")
"""How the lines of a run's progress report on stderr begin (formation_ctrl.progress)."""


def one_line_error(code: int, err: str, expected_code: int = 2) -> str:
    """The single stderr line of a refused command, or of a run that went wrong after its
    progress report (asserted: exit code, one line besides the progress lines, no
    traceback)."""
    lines = [line for line in err.splitlines() if line.strip() and not line.startswith(PROGRESS)]
    assert code == expected_code, err
    assert "Traceback" not in err and len(lines) == 1, err
    assert lines[0].startswith("formation-ctrl: "), lines[0]
    return lines[0]


def run_cli(argv: list[str], capsys: pytest.CaptureFixture) -> tuple[int, str, str]:
    """``formation-ctrl ARGV`` in this process: (exit code, stdout, stderr)."""
    from formation_ctrl.cli import main

    code = main([os.fspath(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def short_scenario(folder: Path, horizon: float = 0.2, **replace: str) -> Path:
    """scenarios/smoke.yaml with ``horizon`` and the model by absolute path, written to
    ``folder``; ``replace`` maps text to put in place of other text."""
    text = (SCENARIOS / "smoke.yaml").read_text()
    text = text.replace("horizon: 3.0 ", f"horizon: {horizon} ")
    text = text.replace(
        "model: diffdrive/diffdrive.xml",
        f"model: {ROOT / 'models' / 'diffdrive' / 'diffdrive.xml'}",
    )
    for old, new in replace.items():
        assert old in text, old
        text = text.replace(old, new)
    path = folder / "short.yaml"
    path.write_text(text)
    return path


def load_robot_model(path: str | Path, **import_options):
    """The robot's MjSpec (``models.loader.read_robot_spec``) and the parameters of
    [Do2008] read back from the compiled spec by ``models.mjcf_xml.params_from_model``
    (for a URDF they equal the importer's derivation, which the built MJCF encodes)."""
    from formation_ctrl.models.loader import compile_robot, read_robot_spec
    from formation_ctrl.models.mjcf_xml import params_from_model

    spec = read_robot_spec(path, **import_options)
    name = f"'{Path(path).name}'"
    return spec, params_from_model(compile_robot(spec, name), source=name)
