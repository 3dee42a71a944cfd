"""formation-ctrl compare (formation_ctrl.recording.compare): the inspect metrics of two runs
side by side with their differences, as a markdown table and as JSON; one run is bad input."""

from __future__ import annotations

import json

import pytest

from formation_ctrl.cli import main
from formation_ctrl.recording import read_recording, summarize
from formation_ctrl.recording.metrics import SUMMARY_KEYS


def test_markdown_table(smoke_recordings, capsys) -> None:
    short, long = smoke_recordings
    assert main(["compare", str(short), str(long)]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0] == (
        "| metric | (1) smoke / seed 0 (short.rrd) | (2) smoke / seed 0 (long.rrd) | (2) - (1) |"
    )  # the same label: the file names tell them apart
    assert lines[1] == "| --- | ---: | ---: | ---: |"
    rows = {line.split(" | ")[0].lstrip("| "): line.strip("| ").split(" | ") for line in lines[2:]}
    assert list(rows) == list(SUMMARY_KEYS)
    assert rows["duration_s"][1:] == ["0.3", "0.6", "+0.3"]
    assert rows["status"][1:] == ["completed", "completed", "-"]
    assert rows["settle_time_s"][1:] == ["-", "-", "-"]  # undefined: not settled in 0.6 s


def test_json_differences(smoke_recordings, capsys) -> None:
    short, long = smoke_recordings
    assert main(["compare", str(short), str(long), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    a, b = (summarize(read_recording(p)) for p in smoke_recordings)
    assert [run["summary"] for run in out["runs"]] == [a, b]
    assert [run["path"] for run in out["runs"]] == [str(short), str(long)]
    d = out["differences"]
    assert d["duration_s"][0] == 0.0 and d["duration_s"][1] == pytest.approx(0.3)
    expected = b["final_position_error_m"] - a["final_position_error_m"]
    assert d["final_position_error_m"] == [0.0, pytest.approx(expected)]
    assert d["scenario"] == [None, None] and d["min_gap_pair"] == [None, None]


def test_one_run_is_bad_input(smoke_recordings, capsys) -> None:
    assert main(["compare", str(smoke_recordings[0])]) == 2
    assert "expected two or more recordings" in capsys.readouterr().err
