"""Faults during a run, each from a real cause: detected at the tick it happens, handled
as the scenario's ``faults:`` policy says, and the run never lies about it — status,
reason, recording (complete up to that tick, the reason as an event), exit code, and no
child process left behind."""

from __future__ import annotations

import json
import multiprocessing
import os
import signal
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from conftest import ROOT, one_line_error, run_text

from formation_ctrl.recording.gaps import close_gaps
from formation_ctrl.runner.events import FaultMonitor, StopRunError, violating_pairs
from formation_ctrl.scenario import ScenarioError, load_scenario, load_scenario_text

SCENARIOS = ROOT / "scenarios"
EXE = [sys.executable, "-m", "formation_ctrl.cli"]


def _head_on(
    *,
    R_lo: float,
    gap: float,
    omega: float,
    torque_limit: object,
    horizon: float,
    faults: str = "{}",
    fraction: float = 1.0,
    side_by_side: bool = False,
) -> str:
    """Two robots rolling straight at each other, ``gap`` metres apart between axles,
    both wheels at ``omega`` [rad/s] (v = 0.15 omega), torque clipped to ``torque_limit``:
    they cannot brake, so they meet. The hulls (radius 1.02 m about a point 0.3 m ahead
    of the axle) touch when the axles are 2.64 m apart. ``side_by_side``: instead both
    at their places, (0, 0) and (0, 6), heading along the reference."""
    positions = f"[[0.0, 0.0], [0.0, {gap}]]" if side_by_side else f"[[0.0, 0.0], [{gap}, 0.0]]"
    headings = "[0.0, 0.0]" if side_by_side else "[0.0, 3.14159]"
    return textwrap.dedent(f"""\
        name: head_on
        horizon: {horizon}
        team:
          count: 2
          R_lo: {R_lo}
          R_hi: 5.0
          positions: {positions}
          headings: {{mode: explicit, values: {headings}}}
          omega0: [{omega}, {omega}]
          theta_hat0: {{fraction: {fraction}}}
        formation:
          offsets: [[0.0, 0.0], [0.0, 6.0]]
        reference: {{kind: line, start: [0.0, 0.0], heading: 0.0, speed: 1.0}}
        gains: {{k0: 0.25, k: 1.0, L: 2.0, Gamma: 0.1}}
        plant: {{kind: mujoco}}
        control_dt: 0.002
        torque_limit: {torque_limit}
        faults: {faults}
        record: {{rate: 50.0}}
        """)


def _warnings(data, what: str) -> list:
    return [e for e in data.events if e.kind == "warning" and what in e.message]


def _assert_stopped_at(outcome, data, needle: str, *recorded_to: float) -> None:
    """Stopped (exit 1), the reason says ``needle``, the recording ends at the tick of the
    stop (or at one of ``recorded_to``) and holds the reason as a stop event and in its
    status."""
    assert outcome.status == "stopped" and outcome.exit_code == 1, outcome
    assert needle in outcome.reason, outcome.reason
    assert data.status == "stopped" and data.stop_reason == outcome.reason
    assert [e.message for e in data.events if e.kind == "stop"] == [outcome.reason]
    allowed = recorded_to or (outcome.t_end,)
    assert min(abs(data.time[-1] - t) for t in allowed) < 1e-9, (data.time[-1], allowed)


# --- NaN, instability, safety violation, contact -------------------------------------------


def test_non_finite_torque_of_the_literal_paper_run_stops_at_its_tick(tmp_path: Path) -> None:
    """The law taken literally (scenarios/paper_fig4.yaml, instability only recorded):
    a safety disc is entered, eq. (22) becomes infinite and the torque non-finite at that
    same tick; the violation is logged, then the stop."""
    text = (SCENARIOS / "paper_fig4.yaml").read_text() + "faults: {instability: record}\n"
    outcome, data = run_text(text, tmp_path, "literal")
    _assert_stopped_at(outcome, data, "non-finite torque")
    assert 0.5 < outcome.t_end < 4.0
    (violation,) = _warnings(data, "safety-disc violation")
    assert violation.t == pytest.approx(outcome.t_end)
    assert data.team["min_gap"][-1, 0] < 0.0 < np.nanmin(data.team["min_gap"][:-1, 0])
    assert outcome.counts["safety_violation"] == 1


def test_non_finite_state_is_named_by_robot() -> None:
    """A non-finite pose or velocity stops the run and names the robots it belongs to."""

    class _Rec:
        def log_event(self, *args) -> None:
            raise AssertionError("a stop is logged by the runner, not the monitor")

    from formation_ctrl.scenario.schema import Faults

    monitor = FaultMonitor(Faults(), _Rec(), ["a", "b", "c"])
    pose, vel = np.zeros((3, 3)), np.zeros((3, 2))
    monitor.state(pose, vel, 0.5, 250)  # finite: nothing happens
    vel[2, 1] = np.inf
    pose[0, 2] = np.nan
    with pytest.raises(StopRunError) as info:
        monitor.state(pose, vel, 0.5, 250)
    assert info.value.status == "stopped" and info.value.ticks == 250
    assert info.value.reason == "non-finite state at t = 0.5 s (a, c)"


@pytest.mark.parametrize("policy", ["stop", "record"])
def test_mujoco_instability_follows_its_policy(policy: str, tmp_path: Path) -> None:
    """theta_hat(0) = 10^6 Theta asks for absurd torques: MuJoCo warns (bad control)
    from the first periods. ``stop`` ends the run there; ``record`` logs a warning when it
    starts (not every period it recurs), counts it, and goes on — until MuJoCo resets its
    data (a non-finite acceleration), where no run can go on: stopped, said so."""
    text = _head_on(
        R_lo=1.0,
        gap=6.0,
        omega=0.0,
        torque_limit="null",
        horizon=0.2,
        fraction=1e6,
        faults=f"{{instability: {policy}}}",
        side_by_side=True,
    )
    outcome, data = run_text(text, tmp_path, f"unstable_{policy}")
    events = _warnings(data, "MuJoCo")
    assert events[0].message == "MuJoCo warning mjWARN_BADCTRL at t = 0.004 s"
    if policy == "stop":
        # the step that went unstable is not recorded: the recording ends a tick before
        _assert_stopped_at(outcome, data, events[0].message, outcome.t_end - 0.002)
        assert len(events) == 1
    else:
        assert len(events) == outcome.counts["instability"] >= 2
        assert outcome.ticks >= 10 > len(events)  # not one event per period
        _assert_stopped_at(
            outcome, data, "MuJoCo reset the simulation (mjWARN_BADQACC", outcome.t_end - 0.002
        )
        assert events[-1].message == outcome.reason
        assert np.all(np.diff(data.time) > 0.0)  # the reset is not in the recording


def test_safety_violation_default_logs_once_and_stop_policy_stops(tmp_path: Path) -> None:
    """Two robots closing at 3 m/s with 1 mN m of torque: their safety discs (R_lo 1.8 m)
    overlap at ~0.054 s. Default (record): one event for the episode; (22) is infinite
    there, so the non-finite torque stops the run at the same tick. ``stop``: the
    violation itself is the reason."""
    common = dict(R_lo=1.8, gap=3.9, omega=20.0, torque_limit=0.001, horizon=1.0)
    outcome, data = run_text(_head_on(**common), tmp_path, "violation")
    _assert_stopped_at(outcome, data, "non-finite torque")
    (event,) = _warnings(data, "safety-disc violation robot_00 - robot_01")
    assert event.t == pytest.approx(outcome.t_end) and 0.03 < event.t < 0.1
    stopping = _head_on(**common, faults="{safety_violation: stop}")
    stop, data_s = run_text(stopping, tmp_path, "vstop")
    _assert_stopped_at(stop, data_s, "safety-disc violation robot_00 - robot_01")
    assert stop.t_end == pytest.approx(outcome.t_end)
    assert data_s.team["min_gap"][-1, 0] < 0.0


def test_a_recorded_violation_goes_on_while_the_law_still_has_a_torque(tmp_path: Path) -> None:
    """The same crash with messages 50 ticks (0.1 s) old: robot i's law still sees j
    outside the disc when the discs really overlap, so ``record`` logs the violation at
    ~0.054 s and the run goes on, one episode, until the delayed positions cross the
    barrier too (non-finite torque, ~0.05 s later)."""
    text = _head_on(R_lo=1.8, gap=3.9, omega=20.0, torque_limit=0.001, horizon=1.0)
    outcome, data = run_text(text + "sensing: {delay_ticks: 50}\n", tmp_path, "delayed")
    (event,) = _warnings(data, "safety-disc violation robot_00 - robot_01")
    assert 0.03 < event.t < 0.1
    _assert_stopped_at(outcome, data, "non-finite torque")
    assert outcome.t_end > event.t + 0.02 and outcome.counts["safety_violation"] == 1
    going_on = (data.time > event.t + 1e-6) & (data.time < outcome.t_end - 1e-6)
    assert np.count_nonzero(going_on) >= 2
    assert np.all(data.team["min_gap"][going_on, 0] < 0.0)
    assert np.all(np.isfinite(data.tau[going_on])) and not np.all(np.isfinite(data.tau[-1]))


def test_contact_is_logged_when_it_starts_and_counted(tmp_path: Path) -> None:
    """Small safety discs (R_lo 0.3 m), hulls 0.36 m apart closing at 6 m/s: they hit in
    ~0.06 s and stay pressed together. Default (record): the run completes, one event for
    the episode (``counts``), while the recording counts every (pair, tick) in contact;
    ``stop``: the contact is the reason, at its tick."""
    common = dict(R_lo=0.3, gap=3.0, omega=20.0, torque_limit=0.001, horizon=0.5)
    outcome, data = run_text(_head_on(**common), tmp_path, "contact")
    assert outcome.status == "completed" and outcome.exit_code == 0
    events = _warnings(data, "robot-robot contact robot_00 - robot_01")
    assert len(events) == outcome.counts["contact"] >= 1
    contact_ticks = int(np.nansum(data.team["contacts"]))
    assert contact_ticks > 10 * len(events)
    assert any(e.kind == "counts" and f"contact {len(events)}" in e.message for e in data.events)
    stop, data_s = run_text(_head_on(**common, faults="{contact: stop}"), tmp_path, "cstop")
    _assert_stopped_at(stop, data_s, "robot-robot contact robot_00 - robot_01")
    assert stop.t_end == pytest.approx(events[0].t)


def test_violating_pairs_is_eq_7_broken() -> None:
    q = np.array([[0.0, 0.0], [3.0, 0.0], [0.0, 3.7], [10.0, 10.0]])
    d = np.linalg.norm(q[:, None] - q[None], axis=-1)
    assert violating_pairs(d, np.full(4, 1.8)) == {(0, 1)}
    assert violating_pairs(d, np.full(4, 1.9)) == {(0, 1), (0, 2)}
    # the close pairs (a KD-tree) give the same pairs as the (N, N) distances
    r_lo = np.array([1.8, 1.3, 2.0, 0.5])
    assert violating_pairs(close_gaps(q, r_lo).distances, r_lo) == {(0, 1), (0, 2)}
    assert violating_pairs(d, r_lo) == {(0, 1), (0, 2)}


@pytest.mark.parametrize("key", ["nan", "process_death", "signal"])
def test_policies_that_can_only_stop_say_why(key: str) -> None:
    text = (SCENARIOS / "smoke.yaml").read_text() + f"faults: {{{key}: record}}\n"
    with pytest.raises(ScenarioError) as info:
        load_scenario_text(text, "s.yaml", SCENARIOS)
    assert str(info.value).startswith(f"s.yaml: faults.{key}: found 'record'; must be 'stop' (")


# --- controller processes that die or hang --------------------------------------------------


def _workers() -> list[multiprocessing.Process]:
    return [p for p in multiprocessing.active_children() if p.name.startswith("formation_ctrl ")]


def _alive(pid: int) -> bool:
    """The process exists and is not a zombie."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except (FileNotFoundError, IndexError):
        return False


def _hit_a_worker_later(sig: int, after_s: float) -> tuple[threading.Thread, dict]:
    """Once the run ticks (``seen["progress"]`` is its progress callback), wait
    ``after_s`` and send ``sig`` to robot 1's worker."""
    running = threading.Event()
    seen: dict = {"progress": lambda t: running.set()}

    def go() -> None:
        running.wait(60.0)
        time.sleep(after_s)
        workers = _workers()
        seen["pids"] = [p.pid for p in workers]
        victim = next(p for p in workers if p.name.endswith("robot_01"))
        seen["at"] = time.monotonic()
        os.kill(victim.pid, sig)

    thread = threading.Thread(target=go, daemon=True)
    thread.start()
    return thread, seen


def _long_run(horizon: float = 600.0) -> str:
    """Two robots at their places rolling along the reference, for ``horizon`` [s]."""
    return _head_on(
        R_lo=1.0, gap=6.0, omega=6.6667, torque_limit="null", horizon=horizon, side_by_side=True
    )


@pytest.mark.parametrize(
    ("sig", "needle", "limit_s"),
    [
        (signal.SIGKILL, "worker process died (killed by signal 9)", 1.0),
        (signal.SIGSTOP, "no reply within 1 s (hung)", 1.0 + 1.0),
    ],
)
def test_a_controller_process_that_dies_or_hangs_stops_the_run(sig, needle, limit_s, tmp_path):
    """``--processes``: robot 1's worker is killed (SIGKILL) or frozen (SIGSTOP) mid-run.
    The run stops within a second of the death (of the 1 s host timeout + 1 s for a
    hang), says which robot and why, and leaves no worker behind."""
    thread, seen = _hit_a_worker_later(sig, 0.5)
    outcome, data = run_text(
        _long_run(),
        tmp_path,
        "victim",
        processes=True,
        process_timeout=1.0,
        progress=seen["progress"],
    )
    took = time.monotonic() - seen["at"]
    thread.join(1.0)
    # a death while the tick's control is computed: that tick is not recorded
    _assert_stopped_at(
        outcome,
        data,
        f"controller process: robot_01: {needle}",
        outcome.t_end,
        outcome.t_end - 0.002,
    )
    assert took <= limit_s, took
    assert 0.0 < outcome.t_end < 600.0
    assert len(seen["pids"]) == 2 and _workers() == []
    assert not [pid for pid in seen["pids"] if _alive(pid)]


def test_a_stop_in_processes_mode_closes_every_worker(tmp_path: Path) -> None:
    """A fault stop (the safety violation, ``stop``) with one process per robot: the same
    stop at the same tick as in-process, and no worker left."""
    text = _head_on(
        R_lo=1.8,
        gap=3.9,
        omega=20.0,
        torque_limit=0.001,
        horizon=1.0,
        faults="{safety_violation: stop}",
    )
    vec, _ = run_text(text, tmp_path, "vec")
    seen: list[int] = []
    proc, data = run_text(
        text,
        tmp_path,
        "proc",
        processes=True,
        progress=lambda t: seen.extend(p.pid for p in _workers()),
    )
    _assert_stopped_at(proc, data, "safety-disc violation robot_00 - robot_01")
    assert (proc.reason, proc.t_end, proc.ticks) == (vec.reason, vec.t_end, vec.ticks)
    # progress is called after every tick: the same two workers, seen at each
    assert len(set(seen)) == 2 and _workers() == [] and not [p for p in seen if _alive(p)]


# --- SIGTERM to the command ----------------------------------------------------------------


def _descendants(pid: int) -> set[int]:
    children: dict[int, list[int]] = {}
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except (FileNotFoundError, ProcessLookupError, IndexError):
            continue
        children.setdefault(int(fields[1]), []).append(int(stat.parent.name))
    out, todo = set(), [pid]
    while todo:
        for child in children.get(todo.pop(), []):
            out.add(child)
            todo.append(child)
    return out


def _hosts_workers(pid: int) -> set[int]:
    """The fork server and the robots' workers among ``pid``'s descendants (they run the
    fork server's command line; multiprocessing's resource tracker and any short-lived
    helper do not)."""
    found = set()
    for child in _descendants(pid):
        try:
            cmdline = Path(f"/proc/{child}/cmdline").read_bytes()
        except (FileNotFoundError, ProcessLookupError):
            continue
        if b"multiprocessing.forkserver" in cmdline:
            found.add(child)
    return found


@pytest.mark.parametrize("processes", [False, True], ids=["in-process", "processes"])
def test_sigterm_to_the_command(processes: bool, tmp_path: Path) -> None:
    """SIGTERM to ``formation-ctrl run`` mid-run: exit code 130, one line on stderr, the
    recording complete and marked interrupted (``inspect`` says so), no process left."""
    scenario = tmp_path / "long.yaml"
    scenario.write_text(_long_run())
    out = tmp_path / "long.rrd"
    argv = [*EXE, "run", str(scenario), "-o", str(out), *(["--processes"] if processes else [])]
    proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 60.0
    want = 3 if processes else 0  # the fork server and two workers
    while time.monotonic() < deadline and not (
        list(tmp_path.glob(".*.partial")) and len(_hosts_workers(proc.pid)) >= want
    ):
        time.sleep(0.05)
    time.sleep(1.0)
    family = _descendants(proc.pid)
    assert len(_hosts_workers(proc.pid)) >= want and proc.poll() is None
    proc.send_signal(signal.SIGTERM)
    stdout, stderr = proc.communicate(timeout=120)  # a hang, not a duration, fails here
    # the run may have printed progress lines first (it is fast: 10 % of 600 s in 1 s)
    line = one_line_error(proc.returncode, stderr, expected_code=130)
    assert line == "formation-ctrl: run interrupted: received SIGTERM"
    deadline = time.monotonic() + 60.0  # the workers exit on their own once the host is gone
    while [pid for pid in family if _alive(pid)] and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not [pid for pid in family if _alive(pid)]
    assert not list(tmp_path.glob(".*.partial"))
    insp = subprocess.run([*EXE, "inspect", str(out), "--json"], capture_output=True, text=True)
    if insp.returncode == 2:  # under load the signal can land before the first tick:
        assert "recorded no samples (status interrupted: received SIGTERM)" in insp.stderr
        return  # the recording holds the status, no samples
    summary = json.loads(insp.stdout)
    assert summary["status"] == "interrupted" and summary["stop_reason"] == "received SIGTERM"
    assert 0.0 <= summary["duration_s"] < 600.0  # before the horizon, maybe at its first tick
    assert "interrupted" in stdout


# --- the recording is never lost or overwritten ----------------------------------------------


def test_force_is_needed_to_overwrite_and_a_stopped_run_says_so(tmp_path: Path, capsys) -> None:
    """An existing recording survives a second run without --force (exit 2) and is
    replaced with it; a run that stopped early is marked so in the file and by inspect."""
    from formation_ctrl.cli import main

    text = _head_on(
        R_lo=1.8,
        gap=3.9,
        omega=20.0,
        torque_limit=0.001,
        horizon=1.0,
        faults="{safety_violation: stop}",
    )
    scenario = tmp_path / "v.yaml"
    scenario.write_text(text)
    out = tmp_path / "v.rrd"
    out.write_bytes(b"an earlier run")
    assert main(["run", str(scenario), "-o", str(out)]) == 2
    assert "--force" in capsys.readouterr().err and out.read_bytes() == b"an earlier run"
    assert main(["run", str(scenario), "-o", str(out), "--force"]) == 1
    err = capsys.readouterr().err
    assert err.startswith("formation-ctrl: run stopped: safety-disc violation robot_00 - robot_01")
    assert main(["inspect", str(out), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["status"] == "stopped"
    assert summary["stop_reason"].startswith("safety-disc violation robot_00 - robot_01")
    assert load_scenario(scenario).spec.faults.safety_violation == "stop"
