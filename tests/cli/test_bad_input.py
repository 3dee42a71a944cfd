"""Bad input through the command: every malformed scenario, model or recording is refused
before anything runs, with one line on stderr, exit code 2, no traceback, no file written.

The loader-level messages are tested in tests/scenario/test_errors.py; here every one of those
cases goes through ``formation-ctrl run`` (in-process, and a few as real subprocesses),
and a property test mutates valid scenarios and asserts the command's contract.
"""

from __future__ import annotations

import copy
import re
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest
import rerun as rr
import yaml
from bad_scenarios import CASES, mutated
from conftest import ROOT, one_line_error
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from formation_ctrl.cli import main
from formation_ctrl.recording.reader import read_recording

SCENARIOS = ROOT / "scenarios"
MODEL = ROOT / "models" / "diffdrive" / "diffdrive.xml"
DATA = ROOT / "tests" / "data"
EXE = [sys.executable, "-m", "formation_ctrl.cli"]


def _cli(argv: list[str], capsys: pytest.CaptureFixture) -> tuple[int, str, str]:
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


def _assert_refused(code: int, err: str, folder: Path, source: str) -> str:
    """Exit 2, exactly one stderr line naming ``source`` (besides the progress lines, e.g.
    the law's first compilation on a cold cache), nothing written in ``folder``."""
    line = one_line_error(code, err)
    assert line.startswith(f"formation-ctrl: {source}"), line
    assert not [p for p in folder.iterdir() if ".rrd" in p.name], list(folder.iterdir())
    return line


def _scenario_file(folder: Path, text: str, name: str = "bad.yaml") -> Path:
    """Write ``text`` beside a copy of nothing: model paths resolve as for scenarios/."""
    path = folder / name
    path.write_text(text, encoding="utf-8")
    return path


@pytest.mark.parametrize("case", list(CASES), ids=list(CASES))
def test_every_bad_scenario_is_refused_by_run(case: str, tmp_path: Path, capsys) -> None:
    """Each loader case of tests/scenario/test_errors.py, through ``formation-ctrl run``: the
    same one-line message (file: yaml.path: found; allowed), exit 2, no recording."""
    text, loc, _, _ = CASES[case]
    path = _scenario_file(tmp_path, text)
    code, out, err = _cli(["run", str(path), "-o", str(tmp_path / "out.rrd")], capsys)
    line = _assert_refused(code, err, tmp_path, str(path))
    assert line.startswith(f"formation-ctrl: {path}: {loc}: "), line
    assert "; " in line and out == ""


def _smoke_with(edit) -> str:
    data = yaml.safe_load((SCENARIOS / "smoke.yaml").read_text())
    edit(data)
    return yaml.safe_dump(data, sort_keys=False)


def _model_with(folder: Path, name: str, old: str, new: str) -> Path:
    text = MODEL.read_text()
    assert old in text
    path = folder / name
    path.write_text(text.replace(old, new, 1))
    return path


@pytest.mark.parametrize(
    ("model", "found"),
    [
        (lambda d: _model_with(d, "m0.xml", 'mass="30"', 'mass="0"'), "mass and inertia"),
        (lambda d: _model_with(d, "mneg.xml", 'mass="30"', 'mass="-5"'), "mass and inertia"),
        (lambda d: _model_with(d, "w0.xml", 'mass="1"', 'mass="0"'), "mass and inertia"),
        (lambda d: DATA / "zero_mass.urdf", "mass"),
        (lambda d: DATA / "negative_mass.urdf", "mass"),
        (lambda d: DATA / "not_xml.urdf", ""),
        (lambda d: d / "nowhere.xml", "no model file"),
    ],
    ids=[
        "chassis-mass-0",
        "chassis-mass-neg",
        "wheel-mass-0",
        "urdf-mass-0",
        "urdf-mass-neg",
        "urdf-not-xml",
        "missing",
    ],
)
def test_a_model_with_zero_or_negative_mass_is_refused(model, found, tmp_path, capsys) -> None:
    """Well-formed model files whose masses are zero or negative (MJCF and URDF), and a
    model that is not there: refused at ``team.model`` before any run."""
    folder = tmp_path / "run"
    folder.mkdir()
    path = model(tmp_path)
    scenario = _scenario_file(folder, _smoke_with(lambda d: d["team"].update(model=str(path))))
    code, _, err = _cli(["run", str(scenario), "-o", str(folder / "out.rrd")], capsys)
    line = _assert_refused(code, err, folder, str(scenario))
    assert f"{scenario}: team.model: " in line
    assert re.search(found, line, re.IGNORECASE), line


SUBPROCESS_CASES = {
    "not yaml": "a: [1, 2\n",
    "misspelt key": _smoke_with(lambda d: d["record"].update(rat=d["record"].pop("rate"))),
    "nan gain": _smoke_with(lambda d: d["gains"].update(k0=float("nan"))),
    "10^7 robots": _smoke_with(lambda d: d["team"].update(count=10**7)),
    "10^9 s horizon": _smoke_with(lambda d: d.update(horizon=1e9)),
}


@pytest.mark.parametrize("case", list(SUBPROCESS_CASES), ids=list(SUBPROCESS_CASES))
def test_bad_scenarios_through_a_real_process(case: str, tmp_path: Path) -> None:
    """The installed command as a user runs it: exit 2, one line, no traceback, no file;
    the 10^7-robot and 10^9-s scenarios are refused with their limit (not out of memory)."""
    path = _scenario_file(tmp_path, SUBPROCESS_CASES[case])
    proc = subprocess.run(
        [*EXE, "run", str(path), "-o", str(tmp_path / "o.rrd")],
        capture_output=True,
        text=True,
        timeout=120,
    )
    line = _assert_refused(proc.returncode, proc.stderr, tmp_path, str(path))
    expected = {
        "misspelt key": "record.rat: ",
        "10^7 robots": "team.count: found 10000000",
        "10^9 s horizon": "horizon: found 1000000000.0",
    }
    assert expected.get(case, "") in line, line
    if case == "misspelt key":
        assert "rate" in line.split("; ", 1)[1], line


def test_a_team_of_two_models_on_mujoco_is_refused_before_a_file_exists(tmp_path, capsys):
    """A scenario the loader accepts but the MuJoCo plant cannot build (one model per
    team): refused by ``run`` and by ``run --check`` alike, nothing written."""
    models = ["diffdrive/diffdrive.xml", "diffdrive/diffdrive.urdf", "diffdrive/diffdrive.xml"]
    path = _scenario_file(tmp_path, _smoke_with(lambda d: d["team"].update(model=models)))
    for extra in ([], ["--check"]):
        code, _, err = _cli(["run", str(path), "-o", str(tmp_path / "o.rrd"), *extra], capsys)
        line = _assert_refused(code, err, tmp_path, str(path))
        assert line == f"formation-ctrl: {path}: team.model: one model for the whole team on MuJoCo"


def test_check_validates_without_running(tmp_path: Path, capsys) -> None:
    """``run --check``: exit 0 and nothing written for a valid scenario, exit 2 for a bad
    one; an existing output does not matter to a check."""
    out = tmp_path / "smoke.rrd"
    code, text, err = _cli(
        ["run", str(SCENARIOS / "smoke.yaml"), "--check", "-o", str(out)], capsys
    )
    assert code == 0 and err == "" and "valid (3 robots, mujoco plant, horizon 3 s)" in text
    assert not out.exists()
    bad = _scenario_file(tmp_path, _smoke_with(lambda d: d["gains"].update(k0=5.0)))
    code, _, err = _cli(["run", str(bad), "--check"], capsys)
    assert _assert_refused(code, err, tmp_path, str(bad)).startswith(
        f"formation-ctrl: {bad}: gains.k0: "
    )


def test_bad_options_are_refused_before_running(tmp_path: Path, capsys) -> None:
    """An output that is not .rrd, in a missing folder, or that exists without --force;
    a negative --horizon: exit 2, one line, nothing written or overwritten."""
    smoke = str(SCENARIOS / "smoke.yaml")
    for argv, needle in (
        (["-o", str(tmp_path / "x.txt")], "expected a path ending in .rrd"),
        (["-o", str(tmp_path / "no" / "x.rrd")], "does not exist"),
        (["-o", str(tmp_path / "x.rrd"), "--horizon", "-1"], "horizon"),
        (["-o", str(tmp_path / "x.rrd"), "--horizon", "1e9"], "horizon"),
    ):
        code, _, err = _cli(["run", smoke, *argv], capsys)
        assert code == 2 and len(err.strip().splitlines()) == 1 and needle in err, err
    existing = tmp_path / "kept.rrd"
    existing.write_bytes(b"precious")
    code, _, err = _cli(["run", smoke, "-o", str(existing)], capsys)
    assert code == 2 and "--force" in err and existing.read_bytes() == b"precious"


# --- property: mutated valid scenarios through the command ---------------------------------


def _argv(text: str, folder: Path, check: bool) -> list[str]:
    path = _scenario_file(folder, text, "m.yaml")
    # real runs on MuJoCo: the continuous-time ideal plant integrates the literal paper
    # start at rtol 1e-10, minutes of wall time for 0.02 s
    mode = ["--check"] if check else ["--horizon", "0.02", "--plant", "mujoco"]
    return ["run", str(path), "-o", str(folder / "m.rrd"), *mode]


@settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(mutated(), st.integers(0, 9))
def test_mutated_scenarios_never_give_a_traceback(text: str, draw: int) -> None:
    """Deleted, renamed, retyped and perturbed fields of every scenario in scenarios/:
    ``--check`` exits 0 or 2; one example in ten really runs (``--horizon 0.02 --plant mujoco``) and
    exits 0, 2, or 1 with a recording that says it stopped. Never a traceback; on 2
    exactly one stderr line and no file."""
    import contextlib
    import io

    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        argv = _argv(text, folder, check=draw != 0)
        err = io.StringIO()
        with (
            contextlib.redirect_stderr(err),
            contextlib.redirect_stdout(io.StringIO()),
            contextlib.chdir(folder),
        ):  # MuJoCo writes MUJOCO_LOG.TXT here on a warning
            code = main(argv)
        message = err.getvalue()
        assert "Traceback" not in message
        if code == 2:
            _assert_refused(code, message, folder, str(folder / "m.yaml"))
        elif code == 1:
            assert draw == 0 and read_recording(folder / "m.rrd").status in ("stopped", "failed")
        else:
            assert code == 0, message


def test_mutated_scenarios_through_a_real_process(tmp_path: Path) -> None:
    """A few mutations as a user meets them (a real process): exit 0 or 2, no traceback."""
    base = yaml.safe_load((SCENARIOS / "smoke.yaml").read_text())
    edits = [
        lambda d: d["team"].update(R_lo="wide"),
        lambda d: d["team"].pop("positions"),
    ]
    for k, edit in enumerate(edits):
        data = copy.deepcopy(base)
        edit(data)
        folder = tmp_path / str(k)
        folder.mkdir()
        argv = _argv(yaml.safe_dump(data), folder, check=False)
        proc = subprocess.run([*EXE, *argv], capture_output=True, text=True, timeout=120)
        _assert_refused(proc.returncode, proc.stderr, folder, str(folder / "m.yaml"))


# --- bad recordings given to inspect / plot ------------------------------------------------


@pytest.fixture(scope="module")
def good_rrd(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("good") / "smoke.rrd"
    assert main(["run", str(SCENARIOS / "smoke.yaml"), "-o", str(out), "--horizon", "0.2"]) == 0
    return out


def _foreign_rrd(path: Path) -> Path:
    rec = rr.RecordingStream("someone_else")
    rec.save(path)
    rec.log("points", rr.Points3D([[0.0, 1.0, 2.0]]))
    rec.flush()
    rec.disconnect()
    return path


BAD_RECORDINGS = {
    "missing": (lambda d, g: d / "nope.rrd", "no such recording"),
    "empty": (lambda d, g: (d / "e.rrd").write_bytes(b"") or d / "e.rrd", ""),
    "text": (lambda d, g: (d / "t.rrd").write_text("hello\n") or d / "t.rrd", ""),
    "directory": (lambda d, g: d, "no such recording"),
    "truncated": (
        lambda d, g: (
            (d / "cut.rrd").write_bytes(g.read_bytes()[: g.stat().st_size // 2]) or d / "cut.rrd"
        ),
        "",
    ),
    "tail cut": (
        lambda d, g: (d / "tail.rrd").write_bytes(g.read_bytes()[:-40]) or d / "tail.rrd",
        "",
    ),
    "garbled": (
        lambda d, g: (d / "g.rrd").write_bytes(g.read_bytes()[:200] + b"\x00" * 999) or d / "g.rrd",
        "",
    ),
    "foreign": (lambda d, g: _foreign_rrd(d / "f.rrd"), "not a formation_ctrl recording"),
}


@pytest.mark.parametrize("case", list(BAD_RECORDINGS), ids=list(BAD_RECORDINGS))
@pytest.mark.parametrize("command", ["inspect", "plot"])
def test_bad_recording_gives_one_line_and_exit_2(case, command, good_rrd, tmp_path, capsys):
    """A missing, empty, text, truncated, garbled or foreign ``.rrd``: one line naming the
    file, exit 2; ``plot`` writes no PNG."""
    make, needle = BAD_RECORDINGS[case]
    path = make(tmp_path, good_rrd)
    extra = ["-o", str(tmp_path / "fig.png")] if command == "plot" else []
    code, out, err = _cli([command, str(path), *extra], capsys)
    assert code == 2, (out, err)
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    assert lines[0].startswith(f"formation-ctrl: {path}: "), lines[0]
    assert needle in lines[0], lines[0]
    assert not (tmp_path / "fig.png").exists()


def test_truncated_recording_through_a_real_process(good_rrd: Path, tmp_path: Path) -> None:
    cut = tmp_path / "cut.rrd"
    cut.write_bytes(good_rrd.read_bytes()[: good_rrd.stat().st_size // 3])
    proc = subprocess.run([*EXE, "inspect", str(cut)], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1 and str(cut) in proc.stderr
