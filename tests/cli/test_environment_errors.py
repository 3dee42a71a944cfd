"""A bad environment is never an internal error: a closed or full stdout, a terminal that
cannot show a name, a read-only or missing output folder, a name too long, a
non-UTF-8 path, and signals from the first import on (SIGINT, SIGTERM, SIGHUP) each end
with a clean one-line message and the right exit code (README.md, "exit codes")."""

from __future__ import annotations

import os
import signal
import subprocess
import time
from pathlib import Path

import pytest
from conftest import EXE, one_line_error, run_cli, short_scenario

from formation_ctrl.recording.reader import RecordingError, read_recording


@pytest.fixture(scope="module")
def good_rrd(tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp("env")
    out = folder / "good.rrd"
    proc = subprocess.run(
        [*EXE, "run", str(short_scenario(folder)), "-o", str(out)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    return out


def _shell(command: str, **env: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        ["bash", "-c", command],
        capture_output=True,
        text=True,
        timeout=300,
        env={**os.environ, **env},
    )


def test_a_closed_stdout_keeps_the_exit_code(good_rrd: Path) -> None:
    """``inspect X | head -c 1``: the reader went away; the command's status stands."""
    exe = " ".join(EXE)
    proc = _shell(f"{exe} inspect {good_rrd} | head -c 1 > /dev/null; exit ${{PIPESTATUS[0]}}")
    assert proc.returncode == 0 and proc.stderr == "", proc.stderr


@pytest.mark.parametrize("command", ["inspect", "run"])
def test_a_full_stdout_is_one_line(command: str, good_rrd: Path, tmp_path: Path) -> None:
    exe = " ".join(EXE)
    argv = (
        f"inspect {good_rrd}"
        if command == "inspect"
        else f"run {short_scenario(tmp_path)} -o {tmp_path / 'x.rrd'}"
    )
    proc = _shell(f"{exe} {argv} > /dev/full")
    line = one_line_error(proc.returncode, proc.stderr)
    assert "stdout" in line and "No space left" in line


def test_a_terminal_that_cannot_show_a_name_gets_it_escaped(tmp_path: Path) -> None:
    names = '  count: 3\n  names: ["é", "b", "c"]\n'
    scenario = short_scenario(tmp_path, **{"  count: 3\n": names})
    proc = subprocess.run(
        [*EXE, "run", str(scenario), "-o", str(tmp_path / "x.rrd")],
        capture_output=True,
        text=True,
        timeout=300,
        env={**os.environ, "PYTHONIOENCODING": "ascii"},
    )
    assert proc.returncode == 0 and "Traceback" not in proc.stderr, proc.stderr
    assert "\\xe9" in proc.stdout


BAD_OUTPUTS = {
    "an existing directory": (lambda d: (d / "dir.rrd").mkdir() or d / "dir.rrd", "is a directory"),
    "a missing folder": (lambda d: d / "gone" / "x.rrd", "does not exist"),
    "a folder name (trailing slash)": (lambda d: f"{d / 'new.rrd'}/", "is a directory"),
    "a name too long": (lambda d: d / ("x" * 300 + ".rrd"), "too long"),
}


@pytest.mark.parametrize("case", list(BAD_OUTPUTS))
def test_bad_run_outputs_are_refused_before_the_run(case: str, tmp_path: Path, capsys) -> None:
    make, needle = BAD_OUTPUTS[case]
    code, _, err = run_cli(
        ["run", short_scenario(tmp_path, horizon=600.0), "-o", make(tmp_path)], capsys
    )
    assert needle in one_line_error(code, err)


def test_a_read_only_folder_is_refused_before_the_run(small_tmpfs, tmp_path, capsys) -> None:
    with small_tmpfs("ro,size=64k") as folder:
        code, _, err = run_cli(
            ["run", short_scenario(tmp_path, horizon=600.0), "-o", folder / "x.rrd"], capsys
        )
        assert "cannot write" in one_line_error(code, err)


def test_a_non_utf8_output_path_is_written(tmp_path: Path) -> None:
    out = os.fsencode(tmp_path) + b"/\xff.rrd"
    proc = subprocess.run(
        [*[os.fsencode(a) for a in EXE], b"run", os.fsencode(short_scenario(tmp_path)), b"-o", out],
        capture_output=True,
        timeout=300,
    )
    assert proc.returncode == 0 and b"Traceback" not in proc.stderr, proc.stderr
    assert read_recording(os.fsdecode(out)).status == "completed"


def _long(tmp_path: Path) -> Path:
    return short_scenario(tmp_path, horizon=600.0)


def _loaded(pid: int, library: str) -> bool:
    """Whether process ``pid`` has mapped a shared library whose name contains ``library``
    (how far its imports are)."""
    try:
        return library in Path(f"/proc/{pid}/maps").read_text()
    except OSError:
        return False


MOMENTS = {
    "numpy being imported": lambda proc, folder: _loaded(proc.pid, "_multiarray_umath"),
    "mujoco being imported": lambda proc, folder: _loaded(proc.pid, "libmujoco"),
    "the run started": lambda proc, folder: _recording_started(folder, "long.rrd"),
}


def _recording_started(folder: Path, name: str) -> bool:
    """Whether the recorder's temporary file for ``name`` in ``folder`` has bytes: the run
    has begun (the output check before it makes and removes an empty probe of the same
    name pattern, so the name alone can be seen before the run starts)."""
    for candidate in folder.glob(f".{name}.*.partial"):
        try:
            if candidate.stat().st_size > 0:
                return True
        except FileNotFoundError:  # the probe, removed meanwhile
            continue
    return False


def _start_long_run(tmp_path: Path, out: Path, until) -> subprocess.Popen:
    """``run`` of a 600 s scenario to ``out``, returned once ``until(proc)`` holds."""
    proc = subprocess.Popen(
        [*EXE, "run", str(_long(tmp_path)), "-o", str(out)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    deadline = time.monotonic() + 120.0
    while not until(proc) and time.monotonic() < deadline:
        time.sleep(0.002)
    return proc


@pytest.mark.parametrize(
    "sig", [signal.SIGINT, signal.SIGTERM, signal.SIGHUP], ids=lambda s: signal.Signals(s).name
)
@pytest.mark.parametrize("moment", list(MOMENTS))
def test_a_signal_at_any_moment_is_exit_130(sig: int, moment: str, tmp_path: Path) -> None:
    """Whenever it lands once ``main`` runs — during the imports (which trimesh, through
    yourdfpy, wraps in ``except BaseException``; a C extension turns it into an
    ImportError), while loading, or in the run — a stop signal ends the command with
    130 and one line, no traceback, never 0; a recording, if there is one, says so."""
    out = tmp_path / "long.rrd"
    proc = _start_long_run(tmp_path, out, lambda p: MOMENTS[moment](p, tmp_path))
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=300)
    one_line_error(proc.returncode, err, expected_code=130)  # progress lines aside
    if out.exists():
        assert _ended(out).startswith("interrupted: received SIG")


def _ended(out: Path) -> str:
    """``status: reason`` of a recording, also of one interrupted before its first tick
    (which holds its status but no samples for read_recording)."""
    try:
        data = read_recording(out)
    except RecordingError as error:
        return str(error).split("recorded no samples (status ", 1)[1].rstrip(")")
    return f"{data.status}: {data.stop_reason}"


def test_sighup_mid_run_keeps_the_recording(tmp_path: Path) -> None:
    """A closed terminal (SIGHUP) ends the run like SIGINT: recorded, marked interrupted."""
    out = tmp_path / "long.rrd"
    proc = _start_long_run(tmp_path, out, lambda p: _recording_started(tmp_path, "long.rrd"))
    time.sleep(3.0)
    proc.send_signal(signal.SIGHUP)
    _, err = proc.communicate(timeout=300)
    assert proc.returncode == 130, err
    assert _ended(out) == "interrupted: received SIGHUP"


def test_the_output_folder_removed_during_the_run(tmp_path: Path) -> None:
    """The folder of ``-o`` deleted while the run goes on: one line, exit 1, nothing
    left anywhere (the recording cannot be published)."""
    import shutil

    folder = tmp_path / "out"
    folder.mkdir()
    out = folder / "x.rrd"
    proc = _start_long_run(tmp_path, out, lambda p: _recording_started(folder, out.name))
    shutil.rmtree(folder)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=300)
    assert "nothing was replaced" in one_line_error(proc.returncode, err, expected_code=1)
    assert not folder.exists()
