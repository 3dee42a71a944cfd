"""The compiled ticks of a sampled run (formation_ctrl.runner.fast_loop) against the Python
tick they stand for: the same recording (every sample, window series and event, at the
same tick), bit for bit (both read the state and step MuJoCo with the same compiled
functions and the C library's sin, cos and atan2), on the paper's team (contact and
planar plant), the smoke scenario, two robots that touch (3 s, 15 contact episodes) and
a run that stops on its first contact, and those two again with every tick a sample (so
that every event follows a compiled recorded sample); the samples inside segments are counted;
a signal is seen after the segment it came in; and the runs that are not eligible take
the Python tick. (A run that MuJoCo's warnings stop right after a compiled tick ends its recording
with that tick: tests/test_reliability_faults.py.)"""

from __future__ import annotations

import os
import signal
from pathlib import Path

import numpy as np
import pytest
import yaml

import formation_ctrl.runner.run as run_module
from formation_ctrl.recording.reader import read_recording
from formation_ctrl.runner.fast_loop import SEGMENT_SAMPLES, FastLoop
from formation_ctrl.scenario import load_scenario_text

ROOT = Path(__file__).resolve().parents[2]
SCENARIOS = ROOT / "scenarios"


def _text(name: str, horizon: float, **changes: object) -> str:
    data = yaml.safe_load((SCENARIOS / name).read_text())
    data["horizon"] = horizon
    for path, value in changes.items():
        node = data
        *parents, leaf = path.split("__")
        for key in parents:
            node = node.setdefault(key, {})
        node[leaf] = value
    return yaml.safe_dump(data, sort_keys=False)


CLOSE_PAIR = {  # two robots that swap places head-on; the barrier a_ij lies inside their bodies
    "team__count": 2, "team__R_lo": 0.2, "team__R_hi": 3.0,
    "team__positions": [[-3.0, 0.05], [3.0, -0.05]],
    "team__headings": {"mode": "explicit", "values": [0.0, 3.14159]},
    "team__omega0": [6.6, 6.6], "formation__offsets": [[1.3, 0.0], [-1.3, 0.0]],
    "gains__a_ij": 0.4, "gains__b_ij": 2.5,
}  # fmt: skip
CASES = {
    "paper_contact": ("paper_fig4_physical.yaml", 1.0, {}),
    "paper_planar": ("paper_fig4_physical.yaml", 1.0, {"plant__kind": "mujoco_planar"}),
    "smoke": ("smoke.yaml", 1.0, {"plant__kind": "mujoco"}),
    "close_pair": ("paper_fig4_physical.yaml", 3.0, CLOSE_PAIR),  # first contact: 0.766 s
    "close_pair_stops": (
        "paper_fig4_physical.yaml",
        0.8,
        {**CLOSE_PAIR, "faults__contact": "stop"},
    ),
    # every tick a sample: each event follows a compiled recorded sample, the stop too
    "close_pair_every_tick": (
        "paper_fig4_physical.yaml",
        1.5,
        {**CLOSE_PAIR, "record__rate": 500.0},
    ),
    "close_pair_every_tick_stops": (
        "paper_fig4_physical.yaml",
        0.8,
        {**CLOSE_PAIR, "record__rate": 500.0, "faults__contact": "stop"},
    ),
}


def _run(
    text: str, out: Path, fast: bool, monkeypatch: pytest.MonkeyPatch, **kwargs: object
) -> tuple:
    """The run of ``text`` on the fast path (``fast``) or the Python tick only: its
    outcome, its recording, the ticks and the recorded samples that segments did (with
    the law of (44) compiled, :attr:`FastLoop.lyapunov`, or not: the samples counted
    negative)."""
    done, samples = [], []
    with monkeypatch.context() as m:
        if fast:
            run, record = FastLoop.run, FastLoop.record

            def counted(self, *args, **kwargs):
                resumed = run(self, *args, **kwargs)
                done.append(0 if resumed is None else resumed[0] - args[0])
                return resumed

            def recorded(self, rec, times, kept_samples, *args):
                samples.append(len(kept_samples) * (1 if self.lyapunov else -1))
                return record(self, rec, times, kept_samples, *args)

            m.setattr(FastLoop, "run", counted)
            m.setattr(FastLoop, "record", recorded)
        else:
            m.setattr(run_module, "fast_loop", lambda *args, **kwargs: None)
        sc = load_scenario_text(text, "case.yaml", SCENARIOS).resolve()
        outcome = run_module.run_scenario(sc, out, **kwargs)
    return outcome, read_recording(out), sum(done), sum(samples)


def _series(data) -> dict[str, np.ndarray]:
    out = {}
    for key, value in vars(data).items():
        items = value.items() if isinstance(value, dict) else [("", value)]
        for sub, v in items:
            if isinstance(v, np.ndarray):
                out[f"{key}/{sub}"] = np.asarray(v, dtype=float)
    return out


@pytest.mark.parametrize("case", sorted(CASES))
def test_fast_path_records_what_the_python_tick_records(
    case: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    name, horizon, changes = CASES[case]
    text = _text(name, horizon, **changes)
    fast, a, compiled, samples = _run(text, tmp_path / "fast.rrd", True, monkeypatch)
    slow, b, _, _ = _run(text, tmp_path / "slow.rrd", False, monkeypatch)
    # most ticks were compiled ones; those of robots close enough to touch are Python's;
    # most samples were recorded from compiled ticks
    assert compiled > (0 if case.startswith("close_pair") else fast.ticks // 2)
    assert samples > (0 if case.startswith("close_pair") else a.time.size // 2)
    assert (fast.status, fast.reason, fast.ticks, fast.counts) == (
        slow.status,
        slow.reason,
        slow.ticks,
        slow.counts,
    )
    assert [(e.t, e.kind, e.message) for e in a.events] == [
        (e.t, e.kind, e.message) for e in b.events
    ]
    assert (a.status, a.ticks) == (b.status, b.ticks)
    sa, sb = _series(a), _series(b)
    assert sa.keys() == sb.keys()
    for key in sa:
        np.testing.assert_array_equal(sa[key], sb[key], err_msg=key)
    if case.startswith("close_pair"):  # the events the segments must hand back
        assert slow.counts["contact"] >= 1
    if case == "close_pair_stops":
        assert slow.status == "stopped" and "robot-robot contact" in slow.reason


@pytest.mark.parametrize(
    "changes",
    [
        {"sensing": {"position_sigma": 0.01}},
        {"controller": {"kind": "do2008", "params": {"backend": "numpy"}}},
    ],
)
def test_runs_that_are_not_eligible_take_the_python_tick(
    changes: dict, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    data = yaml.safe_load(_text("paper_fig4_physical.yaml", 0.1))
    data.update(changes)
    text = yaml.safe_dump(data, sort_keys=False)
    outcome, _, compiled, _ = _run(text, tmp_path / "run.rrd", True, monkeypatch)
    assert outcome.status == "completed" and compiled == 0


def test_a_signal_is_seen_after_the_segment_it_came_in(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """SIGINT during compiled ticks: the run ends interrupted at most SEGMENT_SAMPLES + 1
    recording periods later (at the Python tick after the segment), its recording valid
    and ending with the tick before that one, the segment's last (as the Python loop)."""
    text = _text("paper_fig4_physical.yaml", 5.0, plant__kind="mujoco_planar")
    sent = []

    def progress(t: float) -> None:
        if t > 0.5 and not sent:
            sent.append(t)
            os.kill(os.getpid(), signal.SIGINT)

    outcome, data, compiled, samples = _run(
        text, tmp_path / "run.rrd", True, monkeypatch, progress=progress
    )
    scenario = yaml.safe_load(text)
    period, dt = 1.0 / scenario["record"]["rate"], scenario["control_dt"]
    assert compiled > 0 and samples > 0 and sent
    assert outcome.status == "interrupted" and data.status == "interrupted"
    assert sent[0] <= outcome.t_end <= sent[0] + (SEGMENT_SAMPLES + 1) * period
    assert data.time[-1] == pytest.approx(outcome.t_end - dt, abs=1e-9)
