"""formation-ctrl sweep: a tiny sweep (smoke.yaml, 2 seeds x 2 values of k, 0.2 s) in a
local process pool and on a local Ray instance gives one row per run with the inspect
metrics, the same in both; a bad combination stops before any run with one line naming it."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import pytest

from formation_ctrl.cli import main
from formation_ctrl.errors import ConfigError
from formation_ctrl.recording.metrics import SUMMARY_KEYS
from formation_ctrl.sweep import (
    apply_override,
    format_summary,
    parse_setting,
    plan,
    recording_name,
    run_sweep,
    seeds_matter,
    summary,
)

SMOKE = Path(__file__).resolve().parents[1] / "scenarios" / "smoke.yaml"
SETTINGS = [parse_setting("gains.k=1.0,2.0")]


def _jobs(tmp_path: Path | None = None):
    return plan(SMOKE, SETTINGS, range(2), horizon=0.2, record=tmp_path)


@pytest.fixture(scope="module")
def pool_rows() -> list[dict]:
    return run_sweep(_jobs(), workers=2)


def _check_rows(rows: list[dict]) -> None:
    assert [(r["run"], r["seed"], r["gains.k"]) for r in rows] == [
        (0, 0, 1.0), (1, 1, 1.0), (2, 0, 2.0), (3, 1, 2.0)]  # fmt: skip
    for r in rows:
        assert set(SUMMARY_KEYS) <= set(r)
        assert r["status"] == "completed" and r["robots"] == 3
        assert r["duration_s"] == pytest.approx(0.2)
        assert r["contacts"] == 0 and r["safety_violations"] == 0
        assert 5.0 < r["min_gap_m"] < 6.0  # smoke.yaml: closest pair 5.66 m apart
    # explicit headings: the seed changes nothing; the gain k changes the torques
    assert rows[0]["peak_torque_nm"] == rows[1]["peak_torque_nm"]
    assert rows[2]["peak_torque_nm"] == rows[3]["peak_torque_nm"]
    assert abs(rows[0]["peak_torque_nm"] - rows[2]["peak_torque_nm"]) > 1.0


def test_pool_sweep(pool_rows: list[dict]) -> None:
    _check_rows(pool_rows)
    s = summary(pool_rows)
    assert s["runs"] == 4 and s["completed"] == 1.0 and s["collision_free"] == 1.0
    assert s["settled"] == 0.0 and math.isnan(s["settle_time_s"]["median"])  # 0.2 s: not yet


@pytest.mark.slow
def test_ray_local_sweep(pool_rows: list[dict]) -> None:
    rows = run_sweep(_jobs(), workers=2, ray_address="local")
    _check_rows(rows)
    for a, b in zip(rows, pool_rows, strict=True):
        assert {k: v for k, v in a.items() if k != "wall_s"} == {
            k: v for k, v in b.items() if k != "wall_s"
        }


def test_cli_writes_csv_and_keeps_recordings(tmp_path: Path, capsys) -> None:
    out = tmp_path / "results.csv"
    code = main(
        [
            "sweep",
            str(SMOKE),
            "--seeds",
            "1",
            "--set",
            "gains.k=1.0",
            "--horizon",
            "0.2",
            "--workers",
            "1",
            "-o",
            str(out),
            "--record",
            str(tmp_path / "rrd"),
        ]
    )
    assert code == 0
    rows = list(csv.DictReader(out.open()))
    assert len(rows) == 1 and rows[0]["status"] == "completed" and rows[0]["gains.k"] == "1.0"
    assert len(list((tmp_path / "rrd").glob("*.rrd"))) == 1
    assert "1 runs: completed 100%, collision-free 100%" in capsys.readouterr().out


def test_bad_combination_is_named() -> None:
    with pytest.raises(ConfigError, match=r"^sweep: gains\.k0=5\.0: .*condition \(26\)"):
        plan(SMOKE, [parse_setting("gains.k0=0.25,5.0")], range(2), horizon=0.2)


def test_settings_and_paths() -> None:
    s = parse_setting("team.headings.values=[0, 0, 0],null")
    assert s.path == "team.headings.values" and s.values == ([0, 0, 0], None)
    with pytest.raises(ConfigError, match="expected PATH=VALUE"):
        parse_setting("gains.k0")
    data = {"a": {"b": [1, 2]}}
    apply_override(data, "a.b.1", 5)
    apply_override(data, "a.c", 7)
    assert data == {"a": {"b": [1, 5], "c": 7}}
    with pytest.raises(ConfigError, match=r"a\.b\.x is not in the scenario"):
        apply_override(data, "a.b.x", 1)


PAPER = SMOKE.with_name("paper_fig4.yaml")


def test_recordings_are_named_with_their_values(tmp_path: Path) -> None:
    jobs = plan(SMOKE, [parse_setting("gains.k=1.0,2.0")], range(2), horizon=0.2, record=tmp_path)
    assert [Path(j.record).name for j in jobs] == [
        "run_00000_gains.k=1.0_seed0.rrd",
        "run_00001_gains.k=1.0_seed1.rrd",
        "run_00002_gains.k=2.0_seed0.rrd",
        "run_00003_gains.k=2.0_seed1.rrd",
    ]
    assert (
        recording_name(0, (("team.headings.values", [0, 1]),), 3)
        == "run_00000_team.headings.values=_0_1_seed3.rrd"
    )


def test_seeds_that_change_nothing_are_found() -> None:
    assert not seeds_matter(SMOKE, [0, 1])  # explicit headings, no sensing noise
    assert seeds_matter(PAPER, [0, 1])  # headings drawn from the seed
    assert seeds_matter(SMOKE, [0])


def test_no_settled_run_prints_a_dash_not_nan(pool_rows: list[dict]) -> None:
    text = format_summary(summary(pool_rows))
    assert "nan" not in text
    assert text.endswith("settle time [s] (settled runs): -")


def test_cli_warns_when_the_seeds_change_nothing(tmp_path: Path, capsys) -> None:
    assert (
        main(
            [
                "sweep",
                str(SMOKE),
                "--seeds",
                "2",
                "--horizon",
                "0.1",
                "--workers",
                "1",
                "-o",
                str(tmp_path / "r.csv"),
            ]
        )
        == 0
    )
    assert "warning: the seeds change nothing in" in capsys.readouterr().err


# --- outputs checked first, failed and interrupted runs keep the finished rows ---------------


def test_outputs_are_checked_before_any_run(tmp_path: Path, capsys) -> None:
    """A CSV or recording in the way needs --force, a missing folder is found at once:
    nothing is run (the run's recordings would appear in --record)."""
    from conftest import one_line_error, run_cli

    base = ["sweep", SMOKE, "--seeds", "2", "--horizon", "0.2", "--workers", "1"]
    (tmp_path / "old.csv").write_text("keep")
    code, _, err = run_cli([*base, "-o", tmp_path / "old.csv"], capsys)
    assert "--force" in one_line_error(code, err) and (tmp_path / "old.csv").read_text() == "keep"
    code, _, err = run_cli([*base, "-o", tmp_path / "gone" / "r.csv"], capsys)
    assert "does not exist" in one_line_error(code, err)
    record = tmp_path / "rrd"
    record.mkdir()
    (record / "run_00001_seed1.rrd").write_text("keep")
    code, _, err = run_cli([*base, "--record", record], capsys)
    assert "run_00001_seed1.rrd: exists" in one_line_error(code, err)
    assert sorted(p.name for p in record.iterdir()) == ["run_00001_seed1.rrd"]


def test_a_run_that_raises_in_its_worker_is_a_failed_row(tmp_path: Path) -> None:
    """A ScenarioError raised in a worker comes back (it pickles) as that run's row,
    status failed with the reason; the other rows are kept and the pool is not broken."""
    from dataclasses import replace

    good = _jobs()[:2]
    bad = replace(good[1], run=2, text=good[1].text.replace("count: 3", "count: 4"))
    rows = run_sweep([*good, bad], workers=2)
    assert [r["status"] for r in rows] == ["completed", "completed", "failed"]
    assert rows[2]["stop_reason"].startswith("ScenarioError: ")
    assert "smoke.yaml: team.positions: 3 points" in rows[2]["stop_reason"]
    assert summary(rows)["completed"] == pytest.approx(2 / 3)


def test_sigint_during_a_sweep_writes_the_finished_rows(tmp_path: Path) -> None:
    import signal
    import subprocess
    import time

    from conftest import EXE

    out, record = tmp_path / "rows.csv", tmp_path / "rrd"
    proc = subprocess.Popen(
        [
            *EXE,
            "sweep",
            str(SMOKE),
            "--seeds",
            "40",
            "--horizon",
            "0.2",
            "--workers",
            "1",
            "-o",
            str(out),
            "--record",
            str(record),
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    deadline = time.monotonic() + 300.0
    while len(list(record.glob("*.rrd"))) < 3 and time.monotonic() < deadline:
        time.sleep(0.1)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=300)
    assert proc.returncode == 130 and "Traceback" not in err, err
    rows = list(csv.DictReader(out.open()))
    assert 1 <= len(rows) < 40 and {r["status"] for r in rows} == {"completed"}
    for row in rows:  # each row is a run that finished: its recording is there
        assert (record / f"run_{int(row['run']):05d}_seed{row['seed']}.rrd").is_file()
    assert f"sweep interrupted: {len(rows)} of 40 runs finished" in err


# --- a row is the run: the sweep's row of a seed against `formation-ctrl run` + `inspect` -----

PHYSICAL = SMOKE.with_name("paper_fig4_physical.yaml")


def _inspect_json(rrd: Path, capsys) -> dict:
    import json

    from conftest import run_cli

    code, out, _ = run_cli(["inspect", rrd, "--json"], capsys)
    assert code == 0
    return json.loads(out)


def _as_cell(value: object) -> str:
    """An ``inspect --json`` value as the sweep's CSV writes it (a pair joined by ``-``)."""
    if value is None:
        return ""
    return "-".join(value) if isinstance(value, list) else str(value)


@pytest.mark.slow
def test_a_row_is_the_single_run_of_its_seed(tmp_path: Path, capsys) -> None:
    """Two seeds of the Fig. 4 team for 10.2 s (past the recorder's 10 s flush period: the
    single run's recording is flushed twice and compacted, the sweep's kept nowhere and
    flushed once), in a pool of two workers: every CSV cell of a row is what ``inspect
    --json`` says of ``formation-ctrl run --seed S`` (floats to the last digit)."""
    from conftest import run_cli

    horizon = ["--horizon", "10.2"]
    out = tmp_path / "rows.csv"
    argv = ["sweep", PHYSICAL, "--seeds", "2", *horizon, "--workers", "2", "-o", out]
    code, _, _ = run_cli(argv, capsys)
    assert code == 0
    rows = list(csv.DictReader(out.open()))
    assert [r["seed"] for r in rows] == ["0", "1"]
    for row in rows:
        rrd = tmp_path / f"seed{row['seed']}.rrd"
        code, _, _ = run_cli(["run", PHYSICAL, "--seed", row["seed"], *horizon, "-o", rrd], capsys)
        assert code == 0
        single = _inspect_json(rrd, capsys)
        assert set(single) == set(SUMMARY_KEYS)
        assert {k: row[k] for k in SUMMARY_KEYS} == {k: _as_cell(v) for k, v in single.items()}
    assert rows[0]["min_gap_m"] != rows[1]["min_gap_m"]  # the seeds draw different runs
