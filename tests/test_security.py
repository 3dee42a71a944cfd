"""Inputs from elsewhere cannot make formation-ctrl read, write, run or print what they
want: one YAML 1.2 loader (no tags, no duplicate keys, no octal surprises) for every YAML
the CLI reads, scenario files that are pipes or devices refused without a hang, names
without control characters, recordings from elsewhere printed escaped and checked, model
references kept inside the model's folder, errors that survive a trip to a worker."""

from __future__ import annotations

import json
import os
import pickle
import threading
from pathlib import Path

import numpy as np
import pytest
import rerun as rr
from conftest import ROOT, one_line_error, run_cli, short_scenario
from synthetic_run import B_SAFE, OFFSETS, R_HI, R_LO, synthetic_ticks

from formation_ctrl.errors import ConfigError, FormationCtrlError, ModelError
from formation_ctrl.models.access import check_mjcf_references
from formation_ctrl.models.geometry import resolve_mesh
from formation_ctrl.recording import Recorder, layout
from formation_ctrl.recording.reader import RecordingError
from formation_ctrl.safe_write import OutputError, WriteError
from formation_ctrl.scenario import ScenarioError, load_scenario
from formation_ctrl.scenario.yaml_io import parse_value

# --- one YAML loader, YAML 1.2 --------------------------------------------------------------

YAML_1_2 = {
    "010": 10,
    "0777": 777,
    "0o17": 15,
    "0x1F": 31,
    "1e-8": 1e-8,
    "true": True,
    "0b11": "0b11",
    "0_0_3.0_0": "0_0_3.0_0",
    "1_000": "1_000",
    "off": "off",
    "yes": "yes",
    "1:30": "1:30",
    "2001-12-14": "2001-12-14",
    "~": None,
}


@pytest.mark.parametrize("text", list(YAML_1_2))
def test_scalars_are_read_as_yaml_1_2(text: str) -> None:
    assert parse_value(text, "x") == YAML_1_2[text]
    assert type(parse_value(text, "x")) is type(YAML_1_2[text])


REFUSED = {
    "octal-looking horizon is ten": ("horizon: 0.2", "horizon: 010", None),
    "0b11 seed": ("seed: 0", "seed: 0b11", "seed: found '0b11'; must be an integer"),
    "underscores": ("horizon: 0.2", "horizon: 0_0_3.0_0", "horizon: found '0_0_3.0_0'"),
    "off as a boolean": (
        "  psi: arctan\n",
        "  psi: arctan\nadaptation: {enabled: off}\n",
        "adaptation.enabled: found 'off'; must be true or false",
    ),
    "a float tag": ("horizon: 0.2", "horizon: !!float 0.2", "a YAML tag"),
    "a python tag": ("horizon: 0.2", "horizon: !!python/object/apply:os.system [id]", "a YAML tag"),
    "a duplicate key": ("seed: 0", "seed: 0\nseed: 1", "duplicate key 'seed'"),
    "an ESC in a name": (
        "  count: 3\n",
        '  count: 3\n  names: ["a\\e[31m", "b", "c"]\n',
        "team.names[0]: found 'a\\x1b[31m'; must not hold control",
    ),
    "a newline in the name": ("name: smoke", 'name: "smo\\nke"', "name: found 'smo\\nke'"),
    "a NUL in a name": (
        "  count: 3\n",
        '  count: 3\n  names: ["a\\0", "b", "c"]\n',
        "must not hold control characters",
    ),
}


@pytest.mark.parametrize("command", ["run", "sweep"])
@pytest.mark.parametrize("case", list(REFUSED))
def test_every_command_reads_yaml_the_same_way(case, command, tmp_path, capsys) -> None:
    """``run --check`` and ``sweep`` use the one loader: the same file gives the same
    answer; ``horizon: 010`` is 10 s (0.2 s in the control periods of smoke), not 8."""
    old, new, needle = REFUSED[case]
    path = short_scenario(tmp_path, **{old: new})
    argv = (
        ["run", path, "--check"]
        if command == "run"
        else ["sweep", path, "--seeds", "1", "--workers", "1", "-o", tmp_path / "r.csv"]
    )
    if needle is None:
        assert load_scenario(path).spec.horizon == 10.0
        return
    code, _, err = run_cli(argv, capsys)
    assert needle in one_line_error(code, err)
    assert not (tmp_path / "r.csv").exists()


def test_set_values_are_read_by_the_same_loader(tmp_path, capsys) -> None:
    path = short_scenario(tmp_path)
    code, _, err = run_cli(
        [
            "sweep",
            path,
            "--seeds",
            "1",
            "--set",
            "seed=!!python/name:os.system",
            "-o",
            tmp_path / "r.csv",
        ],
        capsys,
    )
    assert "a tag" in one_line_error(code, err)


@pytest.mark.parametrize("source", ["/dev/zero", "fifo", "directory"])
def test_a_scenario_that_is_no_regular_file_is_refused_at_once(source, tmp_path, capsys):
    """``/dev/zero`` would be read until memory runs out (its size is 0, under any cap),
    a FIFO would block forever: both are refused without reading."""
    path = Path(source)
    if source == "fifo":
        path = tmp_path / "s.yaml"
        os.mkfifo(path)
    elif source == "directory":
        path = tmp_path
    done: list[tuple[int, str, str]] = []
    worker = threading.Thread(
        target=lambda: done.append(run_cli(["run", path, "--check"], capsys)), daemon=True
    )
    worker.start()
    worker.join(60.0)
    assert done, "formation-ctrl blocked on the file"
    code, _, err = done[0]
    line = one_line_error(code, err)
    assert "not a regular file" in line or "a directory" in line


# --- errors cross process boundaries ----------------------------------------------------------

ERRORS = [
    ScenarioError("a.yaml", ("team", "names", 2), "found 'x'", "a name"),
    ConfigError("bad"),
    ModelError("m"),
    OutputError("o"),
    WriteError("w"),
    RecordingError("r"),
    FormationCtrlError("f"),
]


@pytest.mark.parametrize("error", ERRORS, ids=lambda e: type(e).__name__)
def test_every_error_survives_pickle(error: Exception) -> None:
    """A sweep worker's error is pickled back to the parent (a ScenarioError could not
    be rebuilt, which broke the whole pool)."""
    again = pickle.loads(pickle.dumps(error))
    assert type(again) is type(error) and str(again) == str(error)
    assert getattr(again, "exit_code", None) == getattr(error, "exit_code", None)


# --- recordings from elsewhere ----------------------------------------------------------------


def _forged(path: Path, info: str) -> Path:
    rec = rr.RecordingStream("formation_ctrl")
    rec.save(path)
    rec.log(layout.META_INFO, rr.TextDocument(info), static=True)
    rec.flush()
    rec.disconnect()
    return path


FORGED = {
    "info is a list": ("[1, 2]", "is a JSON list"),
    "format version 999": (
        json.dumps({"format": layout.FORMAT_NAME, "format_version": 999}),
        "format version 999",
    ),
    "nested 100000 deep": ("[" * 100_000 + "]" * 100_000, "no valid /meta/info"),
    "names not a list": (
        json.dumps({"format": layout.FORMAT_NAME, "format_version": 1, "names": 5}),
        "malformed",
    ),
}


@pytest.mark.parametrize("case", list(FORGED))
def test_forged_recordings_are_one_line(case: str, tmp_path: Path, capsys) -> None:
    info, needle = FORGED[case]
    path = _forged(tmp_path / "forged.rrd", info)
    code, _, err = run_cli(["inspect", path], capsys)
    assert needle in one_line_error(code, err)


def test_inspect_escapes_what_a_foreign_recording_holds(tmp_path: Path, capsys) -> None:
    """A recording written elsewhere (not through our loader) whose names hold terminal
    escapes: inspect prints them escaped, never raw."""
    path = tmp_path / "evil.rrd"
    names = ["\x1b]0;owned\x07", "b\x1b[2J", "c\nd", "e\x00"]
    rec = Recorder(
        path,
        scenario_name="\x1b[31mred",
        scenario_text="",
        version="0",
        plant="p",
        names=names,
        R_lo=R_LO,
        R_hi=R_HI,
        offsets=OFFSETS,
    )
    t = np.arange(20) / 100.0
    for t_k, series in zip(t, synthetic_ticks(t, B_SAFE), strict=True):
        rec.log_tick(float(t_k), series)
    rec.close(status="completed", reason=None)
    code, out, err = run_cli(["inspect", path], capsys)
    assert code == 0, err
    assert not any(ch in out for ch in "\x1b\x07\x00")
    assert "\\x1b[31mred" in out


# --- what a model may open --------------------------------------------------------------------


def _model(folder: Path, body: str) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / "robot.xml"
    path.write_text(f"<mujoco>{body}</mujoco>")
    return path


MODEL_REFERENCES = {
    "include climbing out": ('<include file="../../../etc/passwd"/>', "climbs out"),
    "absolute include": ('<include file="/etc/hostname"/>', "absolute"),
    "absolute meshdir": (
        '<compiler meshdir="/etc"/><asset><mesh file="x.stl"/></asset>',
        "absolute",
    ),
    "link out of the folder": ('<include file="out.xml"/>', "outside the model's folder"),
    "a FIFO mesh": ('<asset><mesh name="m" file="pipe.stl"/></asset>', "not a regular file"),
}


@pytest.mark.parametrize("case", list(MODEL_REFERENCES))
def test_a_model_reads_only_inside_its_folder(case: str, tmp_path: Path) -> None:
    body, needle = MODEL_REFERENCES[case]
    folder = tmp_path / "model"
    path = _model(folder, body)
    (tmp_path / "secret.xml").write_text("<mujoco/>")
    (folder / "out.xml").symlink_to(tmp_path / "secret.xml")
    os.mkfifo(folder / "pipe.stl")
    with pytest.raises(ModelError, match=needle):
        check_mjcf_references(path)


def test_a_scenario_model_with_a_bad_reference_is_one_line(tmp_path: Path, capsys) -> None:
    model = _model(tmp_path / "model", '<include file="../../../etc/passwd"/>')
    scenario = short_scenario(
        tmp_path, **{f"model: {ROOT / 'models' / 'diffdrive' / 'diffdrive.xml'}": f"model: {model}"}
    )
    code, _, err = run_cli(["run", scenario, "--check"], capsys)
    assert "climbs out" in one_line_error(code, err)


def test_urdf_meshes_outside_the_folder_are_not_opened(tmp_path: Path) -> None:
    urdf = tmp_path / "pkg" / "urdf" / "r.urdf"
    urdf.parent.mkdir(parents=True)
    urdf.write_text("<robot name='r'/>")
    (tmp_path / "secret.stl").write_text("solid")
    (urdf.parent / "inside.stl").write_text("solid")
    assert resolve_mesh(urdf, "inside.stl") == (urdf.parent / "inside.stl").resolve()
    for reference in (
        "../../secret.stl",
        f"file://{tmp_path / 'secret.stl'}",
        "package://pkg/../../secret.stl",
    ):
        assert resolve_mesh(urdf, reference) is None, reference
