"""formation_ctrl.safe_write: nothing a user had is lost. The output is checked before the
work, written to an exclusive temporary file (never through a link someone placed),
published without replacing anything unless forced, and a failed write (a full disk)
replaces nothing and leaves no temporary file."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import EXE, one_line_error, run_cli, short_scenario

from formation_ctrl.recording.reader import read_recording
from formation_ctrl.safe_write import (
    AtomicFile,
    OutputError,
    WriteError,
    check_output,
    publish,
    remove_stale_temporaries,
    write_bytes,
)


def _leftovers(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if p.name.endswith(".partial"))


BAD_OUTPUTS = {
    "missing folder": (lambda d: d / "nope" / "x.rrd", "does not exist"),
    "a directory": (lambda d: (d / "x.rrd").mkdir() or d / "x.rrd", "is a directory"),
    "trailing slash": (lambda d: f"{d / 'y.rrd'}/", "is a directory"),
    "name too long": (lambda d: d / ("x" * 300 + ".rrd"), "too long"),
    "exists": (lambda d: [(d / "x.rrd").write_bytes(b"keep"), d / "x.rrd"][1], "--force"),
    "dangling link": (lambda d: (d / "x.rrd").symlink_to(d / "gone") or d / "x.rrd", "--force"),
}


@pytest.mark.parametrize("case", list(BAD_OUTPUTS))
def test_bad_outputs_are_refused_before_any_work(case: str, tmp_path: Path) -> None:
    make, needle = BAD_OUTPUTS[case]
    with pytest.raises(OutputError, match=needle):
        check_output(make(tmp_path), force=False)
    assert _leftovers(tmp_path) == []


def test_a_read_only_folder_is_refused(small_tmpfs) -> None:
    with small_tmpfs("ro,size=64k") as folder, pytest.raises(OutputError, match="cannot write"):
        check_output(folder / "x.rrd", force=True)


def test_the_temporary_file_is_exclusive_and_never_a_link(tmp_path: Path) -> None:
    """Links planted at every name the old writer would have used (and a file at the final
    name's temporary prefix) are left alone: the data goes to a new file of our own."""
    victim = tmp_path / "victim.txt"
    victim.write_text("precious")
    for pid in range(os.getpid() - 5, os.getpid() + 5):
        (tmp_path / f".out.rrd.{pid}.partial").symlink_to(victim)
    with AtomicFile(tmp_path / "out.rrd", force=False) as out:
        assert not out.tmp.is_symlink() and out.tmp.stat().st_nlink == 1
        out.write(b"data")
    assert victim.read_text() == "precious"
    assert (tmp_path / "out.rrd").read_bytes() == b"data"


def test_force_replaces_a_link_itself_not_its_target(tmp_path: Path) -> None:
    victim = tmp_path / "victim.txt"
    victim.write_text("precious")
    (tmp_path / "out.csv").symlink_to(victim)
    write_bytes(tmp_path / "out.csv", b"new", force=True)
    assert victim.read_text() == "precious"
    assert not (tmp_path / "out.csv").is_symlink()
    assert (tmp_path / "out.csv").read_bytes() == b"new"


def test_publishing_never_replaces_without_force(tmp_path: Path) -> None:
    """The existence check at the start is not enough: a file that appeared meanwhile
    (another run with the same -o) is kept, and this write is refused."""
    target = tmp_path / "out.rrd"
    late = AtomicFile(target, force=False)
    late.write(b"second")
    target.write_bytes(b"first")  # another process published meanwhile
    with pytest.raises(OutputError, match="meanwhile"):
        late.commit()
    assert target.read_bytes() == b"first" and _leftovers(tmp_path) == []
    tmp = tmp_path / "t"
    tmp.write_bytes(b"x")
    with pytest.raises(FileExistsError):
        publish(tmp, target, force=False)
    assert target.read_bytes() == b"first" and tmp.read_bytes() == b"x"


def test_two_runs_with_the_same_output_the_second_is_refused(tmp_path: Path) -> None:
    """Both pass the check at the start (neither file exists yet); the one that finishes
    second is refused (exit 2) and the first one's recording is what the file holds."""
    scenario = short_scenario(tmp_path, horizon=4.0)
    out = tmp_path / "same.rrd"
    procs = [
        subprocess.Popen(
            [*EXE, "run", str(scenario), "-o", str(out)],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        for _ in range(2)
    ]
    results = [p.communicate(timeout=600) for p in procs]
    codes = sorted(p.returncode for p in procs)
    assert codes == [0, 2], results
    refused = next(err for p, (_, err) in zip(procs, results, strict=True) if p.returncode == 2)
    line = one_line_error(2, refused)
    assert "--force" in line
    assert read_recording(out).status == "completed" and _leftovers(tmp_path) == []


def test_stale_temporaries_of_killed_runs_are_removed(tmp_path: Path) -> None:
    dead = subprocess.run(
        [sys.executable, "-c", "import os; print(os.getpid())"],
        capture_output=True,
        text=True,
        check=True,
    )
    stale = tmp_path / f".x.rrd.{int(dead.stdout)}.abc123.partial"
    alive = tmp_path / f".x.rrd.{os.getppid()}.def456.partial"
    other = tmp_path / f".y.rrd.{int(dead.stdout)}.abc123.partial"
    for path in (stale, alive, other):
        path.write_bytes(b"half a recording")
    assert remove_stale_temporaries(tmp_path / "x.rrd") == [stale]
    assert not stale.exists() and alive.exists() and other.exists()


def test_a_full_disk_replaces_nothing(small_tmpfs) -> None:
    with small_tmpfs("size=64k") as disk:
        good = disk / "results.csv"
        good.write_bytes(b"good")
        with pytest.raises(WriteError, match="No space left"):
            write_bytes(good, b"x" * 200_000, force=True)
        assert good.read_bytes() == b"good" and _leftovers(disk) == []


def test_a_run_onto_a_full_disk_keeps_the_good_recording(small_tmpfs, tmp_path, capsys) -> None:
    """``run --force`` over a good recording on a disk that fills up during the run: the
    run fails with one line (exit 1) and the good recording is still there, whole."""
    scenario = short_scenario(tmp_path, horizon=3.0)
    with small_tmpfs("size=600k") as disk:
        good = disk / "run.rrd"
        assert run_cli(["run", scenario, "-o", good, "--horizon", "0.2"], capsys)[0] == 0
        before = good.read_bytes()
        code, _, err = run_cli(["run", scenario, "-o", good, "--force"], capsys)
        line = one_line_error(code, err, expected_code=1)
        assert "nothing was replaced" in line
        assert good.read_bytes() == before and read_recording(good).status == "completed"
        assert _leftovers(disk) == []
