"""The controller hosts: same results in this process and one process per robot; failures
of a worker (death, hang, exception, interrupt, dead parent) end the run cleanly."""

from __future__ import annotations

import multiprocessing
import os
import re
import signal
import subprocess
import sys
import textwrap
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

import formation_ctrl.nodes.processes as processes_module
from formation_ctrl.nodes import ControllerProcessError, ControllerSpec, InProcessHost
from formation_ctrl.nodes import ProcessHost as _ProcessHost
from formation_ctrl.nodes.processes import TRANSPORTS
from formation_ctrl.nodes.shared import Layout
from formation_ctrl.nodes.shared import available as shared_available
from formation_ctrl.sensing import Channel, SensingOptions, select, who_hears

# --- a small controller with the two-stage shape of control/robot.py ------------------------


@dataclass(frozen=True)
class State:
    sender: int
    pose: np.ndarray
    vel: np.ndarray


@dataclass(frozen=True)
class StageOne:
    sender: int
    a: float
    c: np.ndarray


@dataclass(frozen=True)
class Output:
    tau: np.ndarray
    x_dot: np.ndarray
    heard: tuple[int, ...]


class ArithmeticController:
    """Deterministic arithmetic on everything it gets, so that any difference in what a
    host delivers (order, values, who was heard) changes its outputs.

    ``misbehave``: (method, tick, action) with action "raise", "hang" or "exit", done when
    that method is called after ``tick`` completed advances.
    """

    def __init__(self, index: int, gain: float, misbehave: tuple[str, int, str] | None = None):
        self.index = index
        self.gain = gain
        self.misbehave = misbehave
        self.x = np.array([0.1 * index, -0.2, 0.3])
        self.ticks = 0
        self._s1: StageOne | None = None

    def _maybe_misbehave(self, method: str) -> None:
        if self.misbehave is None or self.misbehave[:2] != (method, self.ticks):
            return
        action = self.misbehave[2]
        if action == "raise":
            raise ZeroDivisionError(f"robot {self.index} divides by zero\nsecond line")
        if action == "hang":
            time.sleep(60.0)
        if action == "exit":
            os._exit(3)

    def stage_one(self, own: State, heard: list[State], ref: dict) -> StageOne:
        self._maybe_misbehave("stage_one")
        c = self.gain * own.pose[:2] + ref["q"] * ref["t"] + self.x[:2]
        for k, m in enumerate(heard):
            c = c + (k + 1) * (m.pose[:2] - own.pose[:2]) * np.sin(m.pose[2]) + 0.5 * m.vel
        self._s1 = StageOne(self.index, float(np.dot(c, c)) ** 0.5, c)
        return self._s1

    def stage_two(self, heard: list[StageOne]) -> Output:
        self._maybe_misbehave("stage_two")
        tau = self._s1.c * self._s1.a
        for m in heard:
            tau = tau - m.a * m.c / (1.0 + m.sender)
        return Output(tau, np.append(tau, self._s1.a), tuple(m.sender for m in heard))

    def advance(self, dt: float, x_dot: np.ndarray) -> None:
        self._maybe_misbehave("advance")
        self.x = self.x + dt * x_dot
        self.ticks += 1


def ProcessHost(*args, **kwargs) -> _ProcessHost:
    """The host under test. Each worker re-runs pytest's ``__main__`` script and imports this
    module; its fork server preloads what both import, so that they are cheap."""
    return _ProcessHost(*args, preload=["pytest", "formation_ctrl.sensing"], **kwargs)


def specs(n: int, misbehave: dict[int, tuple[str, int, str]] | None = None):
    misbehave = misbehave or {}
    return [
        ControllerSpec(ArithmeticController, (i, 1.0 + 0.1 * i, misbehave.get(i))) for i in range(n)
    ]


def run_ticks(host, n: int, ticks: int, seed: int = 0) -> list:
    """The runner's tick loop: sensing, channel, the two exchanges and advance."""
    rng = np.random.default_rng(seed)
    pose = np.column_stack([rng.uniform(0.0, 2.0 * np.sqrt(n), (n, 2)), rng.uniform(-3, 3, n)])
    vel = rng.normal(size=(n, 2))
    channel = Channel(SensingOptions(position_noise_sigma=0.01, loss_probability=0.2, seed=seed))
    trace = []
    for tick in range(ticks):
        in_range = who_hears(pose[:, :2], np.linspace(3.0, 6.0, n))
        rx = channel.transmit(tick, in_range, pose, vel, np.zeros((n, 2)))
        own = [State(i, pose[i], vel[i]) for i in range(n)]
        heard = [
            [State(int(j), p, v) for j, p, v, _ in zip(*rx.rows(i), strict=True)] for i in range(n)
        ]
        s1 = host.stage_one(own, heard, {"t": 0.01 * tick, "q": np.array([1.0, -1.0])})
        out = host.stage_two(select(rx.heard, s1))
        host.advance(0.01, [o.x_dot for o in out])
        pose = pose + 0.01 * np.column_stack([vel, np.ones(n)])
        trace.append((s1, out))
    trace.append(host.attribute("x"))
    return trace


def assert_same(a, b) -> None:
    if isinstance(a, np.ndarray):
        assert a.dtype == b.dtype
        np.testing.assert_array_equal(a, b)
    elif isinstance(a, list | tuple):
        assert type(a) is type(b) and len(a) == len(b)
        for x, y in zip(a, b, strict=True):
            assert_same(x, y)
    elif hasattr(a, "__dataclass_fields__"):
        assert type(a) is type(b)
        for name in a.__dataclass_fields__:
            assert_same(getattr(a, name), getattr(b, name))
    else:
        assert a == b


# --- helpers to see processes without psutil ------------------------------------------------


def gone(pid: int) -> bool:
    """True once ``pid`` has exited (a zombie counts as exited)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return True
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except FileNotFoundError:
        return True
    return stat.rsplit(")", 1)[1].split()[0] == "Z"


def descendants(pid: int) -> list[int]:
    """Every living process below ``pid``, from the parent ids in /proc."""
    children: dict[int, list[int]] = {}
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except (FileNotFoundError, ProcessLookupError):
            continue
        children.setdefault(int(fields[1]), []).append(int(stat.parent.name))
    found, todo = [], [pid]
    while todo:
        for child in children.get(todo.pop(), []):
            found.append(child)
            todo.append(child)
    return found


def all_gone(pids: list[int], within: float) -> bool:
    deadline = time.monotonic() + within
    while time.monotonic() < deadline:
        if all(gone(p) for p in pids):
            return True
        time.sleep(0.02)
    return all(gone(p) for p in pids)


@pytest.fixture(autouse=True)
def no_children_left():
    yield
    assert multiprocessing.active_children() == []


# --- same results -------------------------------------------------------------------------


@pytest.mark.parametrize(("start_method", "n"), [("forkserver", 6), ("spawn", 2)])
def test_process_host_equals_in_process_host(start_method, n):
    with InProcessHost(specs(n)) as local:
        expected = run_ticks(local, n, ticks=6)
    with ProcessHost(specs(n), start_method=start_method) as remote:
        assert len(set(remote.pids)) == n and os.getpid() not in remote.pids
        got = run_ticks(remote, n, ticks=6)
        assert remote.ticks == 6
    assert_same(expected, got)
    # the exchange did something: robots heard different neighbours over the run
    assert len({o.heard for s1, out in expected[:-1] for o in out}) > n


def test_in_process_exception_is_the_controllers_own_with_a_note():
    with InProcessHost(specs(3, {1: ("stage_two", 2, "raise")})) as host:
        with pytest.raises(ZeroDivisionError) as info:
            run_ticks(host, 3, ticks=4)
    assert "in the controller of robot 1 during stage_two at tick 2" in info.value.__notes__


# --- failures of a worker ---------------------------------------------------------------------


def test_exception_in_a_worker_names_the_robot_and_carries_the_traceback():
    names = [f"robot_{i:02d}" for i in range(4)]
    host = ProcessHost(specs(4, {2: ("stage_two", 1, "raise")}), names=names)
    pids = host.pids
    with pytest.raises(ControllerProcessError) as info:
        run_ticks(host, 4, ticks=3)
    error = info.value
    assert str(error) == (
        "robot_02: controller raised ZeroDivisionError: robot 2 divides by zero "
        "(during stage_two at tick 1)"
    )
    assert (error.robot, error.request, error.tick) == ("robot_02", "stage_two", 1)
    assert "Traceback" in error.traceback_text and "_maybe_misbehave" in error.traceback_text
    assert "second line" in error.traceback_text
    assert host.closed and all_gone(pids, within=1.0)
    with pytest.raises(ControllerProcessError, match="the host is closed"):
        host.attribute("x")


def test_killed_worker_is_reported_and_every_worker_stopped():
    with ProcessHost(specs(5)) as host:
        pids = host.pids
        run_ticks(host, 5, ticks=2)
        os.kill(pids[3], signal.SIGKILL)
        t0 = time.monotonic()
        with pytest.raises(ControllerProcessError) as info:
            run_ticks(host, 5, ticks=2)
        assert time.monotonic() - t0 < 1.5
    assert info.value.robot == "robot 3"
    assert "killed by signal 9" in str(info.value)
    # dead before it read the request that carried tick 1's advance: reported at the
    # caller's request, as without the deferral
    assert (info.value.request, info.value.tick) == ("stage_one", 2)
    assert all_gone(pids, within=1.0)


def test_worker_exit_code_is_reported():
    with ProcessHost(specs(3, {0: ("advance", 1, "exit")})) as host:
        with pytest.raises(
            ControllerProcessError,
            match=r"robot 0: worker process died \(exit code 3\) \(during advance at tick 1\)",
        ):
            run_ticks(host, 3, ticks=3)


@pytest.mark.parametrize(
    ("action", "reason"),
    [
        ("raise", "controller raised ZeroDivisionError: robot 2 divides by zero"),
        ("hang", "no reply within 0.5 s (hung)"),
    ],
)
def test_a_failing_advance_is_reported_at_the_advance(action, reason):
    """``advance`` travels with the next request; a failure inside it is still reported
    as ``during advance`` at its own tick, not at the request that carried it."""
    with ProcessHost(specs(3, {2: ("advance", 1, action)}), timeout=0.5) as host:
        run_ticks(host, 3, ticks=1)
        with pytest.raises(ControllerProcessError) as info:
            run_ticks(host, 3, ticks=2)
    assert str(info.value) == f"robot 2: {reason} (during advance at tick 1)"


def test_two_advances_in_a_row_are_both_served_in_order():
    """A second ``advance`` before any other request sends the first one on its own; a
    failure of either is reported at its own tick, and the state is as in process."""
    with InProcessHost(specs(3)) as local, ProcessHost(specs(3)) as remote:
        for host in (local, remote):
            host.advance(0.5, [np.ones(3)] * 3)
            host.advance(0.25, [np.arange(3.0)] * 3)
        assert_same(local.attribute("x"), remote.attribute("x"))
        assert remote.ticks == 2
    with ProcessHost(specs(3, {1: ("advance", 0, "raise")})) as host:
        host.advance(0.5, [np.ones(3)] * 3)
        with pytest.raises(ControllerProcessError, match=r"robot 1: .* advance at tick 0\)"):
            host.advance(0.5, [np.ones(3)] * 3)


class VectorController:
    """Returns what it was given, scaled in place: the argument must arrive writable."""

    def __init__(self, gain: float) -> None:
        self.gain = gain

    def scale(self, v: np.ndarray) -> np.ndarray:
        v *= self.gain
        return v

    def count(self, v: np.ndarray) -> np.ndarray:
        return np.arange(v.size)


def test_float_vectors_travel_as_raw_bytes_with_their_values_and_dtype():
    """The fast path (one 1-D float64 argument, a 1-D float64 result) and the pickled one
    (other dtypes, shapes) give what the in-process host gives."""
    vectors = [np.array([1.5, -2.0, np.pi, 1e-300, np.nan]), np.zeros(0), np.ones((2, 3))]
    with InProcessHost([ControllerSpec(VectorController, (g,)) for g in (2.0, -0.5, 3.0)]) as a:
        expected = [a.call(m, [(v.copy(),) for v in vectors]) for m in ("scale", "count")]
    with ProcessHost([ControllerSpec(VectorController, (g,)) for g in (2.0, -0.5, 3.0)]) as b:
        got = [b.call(m, [(v.copy(),) for v in vectors]) for m in ("scale", "count")]
    assert_same(expected, got)
    assert np.isnan(got[0][0][4]) and got[0][0][3] == 2e-300 and got[0][2].shape == (2, 3)
    assert all(r.flags.writeable for r in got[0])


def test_call_vectors_gives_every_robot_its_slice_and_stacks_the_replies():
    """One flat buffer, robot i's slice its argument: the (N, m) array of the replies is
    the same in both hosts, row i robot i's, also for empty slices; a reply that is not
    a float64 vector of the common length ends the run naming a robot."""
    gains = (2.0, -0.5, 3.0)
    flat = np.array([1.5, -2.0, np.pi, 1e-300, np.nan, 7.0])
    bounds = np.array([0, 2, 4, 6])
    with InProcessHost([ControllerSpec(VectorController, (g,)) for g in gains]) as a:
        expected = a.call_vectors("scale", flat.copy(), bounds)
        expected_empty = a.call_vectors("scale", np.zeros(0), np.zeros(4, dtype=np.intp))
    with ProcessHost([ControllerSpec(VectorController, (g,)) for g in gains]) as b:
        got = b.call_vectors("scale", flat.copy(), bounds)
        got_empty = b.call_vectors("scale", np.zeros(0), np.zeros(4, dtype=np.intp))
        assert b.call_vectors("scale", flat.copy(), bounds).flags.writeable
    want = np.array([flat[0:2] * 2.0, flat[2:4] * -0.5, flat[4:6] * 3.0])
    assert_same(expected, want)
    assert_same(got, want)
    assert got_empty.shape == expected_empty.shape == (3, 0)
    with ProcessHost([ControllerSpec(VectorController, (g,)) for g in gains]) as c:
        with pytest.raises(ControllerProcessError, match=r"robot \d: a reply of \d+ bytes, not"):
            c.call_vectors("scale", flat.copy(), np.array([0, 1, 3, 6]))
        assert c.closed
    with ProcessHost([ControllerSpec(VectorController, (g,)) for g in gains]) as d:
        with pytest.raises(ControllerProcessError, match=r"not a float64 vector .* at tick 0"):
            d.call_vectors("count", flat.copy(), bounds)


def test_hung_worker_times_out_within_the_timeout_plus_one_second():
    host = ProcessHost(specs(4, {1: ("stage_one", 1, "hang")}), timeout=0.5)
    pids = host.pids
    run_ticks(host, 4, ticks=1)
    t0 = time.monotonic()
    with pytest.raises(ControllerProcessError, match=r"robot 1: no reply within 0.5 s \(hung\)"):
        run_ticks(host, 4, ticks=1)
    assert time.monotonic() - t0 < 1.5
    assert all_gone(pids, within=1.0)


def interrupted(call, after: float = 0.3) -> None:
    """``call()`` with a KeyboardInterrupt raised in it ``after`` seconds (as Ctrl+C)."""

    def interrupt(signum, frame):
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGALRM, interrupt)
    signal.setitimer(signal.ITIMER_REAL, after)
    try:
        with pytest.raises(KeyboardInterrupt):
            call()
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0.0)
        signal.signal(signal.SIGALRM, previous)


def test_keyboard_interrupt_during_a_request_stops_every_worker():
    host = ProcessHost(specs(3, {2: ("stage_one", 0, "hang")}))
    interrupted(lambda: run_ticks(host, 3, ticks=1))
    assert host.closed and all_gone(host_pids := host.pids, within=1.0) and host_pids == []


def test_workers_ignore_ctrl_c_the_parent_decides():
    """Ctrl+C reaches the whole process group; a worker must not die of it mid-tick."""
    with ProcessHost(specs(2)) as host:
        os.kill(host.pids[0], signal.SIGINT)
        time.sleep(0.2)
        assert len(host.attribute("x")) == 2
        assert not any(gone(p) for p in host.pids)


def test_failed_construction_is_reported():
    bad = [
        ControllerSpec(ArithmeticController, (0, 1.0)),
        ControllerSpec(ArithmeticController, ("x",)),
    ]
    with pytest.raises(
        ControllerProcessError,
        match=r"robot 1: controller raised TypeError: .*during start at tick 0",
    ):
        ProcessHost(bad)


def test_a_factory_that_cannot_be_sent_is_reported():
    with pytest.raises(ControllerProcessError, match=r"robot 1: cannot start its worker: .*lambda"):
        ProcessHost([ControllerSpec(dict), ControllerSpec(lambda: None)])


def test_workers_run_single_threaded_blas_and_the_parent_keeps_its_environment():
    before = dict(os.environ)
    names = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS")
    with ProcessHost([ControllerSpec(os.getenv, (name,)) for name in names]) as host:
        got = host.call("__str__", [(), ()])  # each worker's "controller" is its getenv
    assert got == [before.get("OPENBLAS_NUM_THREADS", "1"), before.get("OMP_NUM_THREADS", "1")]
    assert dict(os.environ) == before


def test_close_is_idempotent_and_joins_the_workers():
    host = ProcessHost(specs(3))
    pids = host.pids
    host.close()
    assert host.closed and host.pids == []
    host.close()
    assert all_gone(pids, within=1.0)


@pytest.mark.parametrize("busy", [True, False])
def test_workers_exit_when_the_parent_is_killed(tmp_path, busy):
    """Busy in their controller, or idle between two requests (waiting on the shared
    block's futex, or on the socket)."""
    script = textwrap.dedent(
        f"""
        import threading, time
        from formation_ctrl.nodes import ControllerSpec, ProcessHost
        if __name__ == "__main__":
            host = ProcessHost([ControllerSpec(threading.Event)] * 3, timeout=60.0)
            print(*host.pids, flush=True)
            if {busy}:  # every worker busy in Event.wait() when the parent dies
                threading.Thread(target=host.call, args=("wait", [()] * 3), daemon=True).start()
            time.sleep(60)
        """
    )
    path = tmp_path / "parent.py"
    path.write_text(script)
    parent = subprocess.Popen([sys.executable, str(path)], stdout=subprocess.PIPE, text=True)
    try:
        pids = [int(p) for p in parent.stdout.readline().split()]
        assert len(pids) == 3 and not any(gone(p) for p in pids)
        below = descendants(parent.pid)  # the workers, the fork server, the resource tracker
        assert set(pids) < set(below)
        parent.kill()
        parent.wait()
        assert all_gone(below, within=2.0)
    finally:
        parent.kill()
        parent.wait()
        parent.stdout.close()


# --- the shared transport (nodes/shared.py) -----------------------------------------------

shared_only = pytest.mark.skipif(
    not shared_available(), reason="the shared transport runs on Linux x86-64 only"
)


class RowController:
    """``scale`` as VectorController's; ``wide`` a reply longer than the block's row;
    ``misbehave``: (call number, action) for ``scale``: raise, hang, exit or big (a reply
    longer than the others)."""

    def __init__(self, gain: float, misbehave: tuple[int, str] | None = None) -> None:
        self.gain, self.misbehave, self.calls = gain, misbehave, 0

    def scale(self, v: np.ndarray) -> np.ndarray:
        if self.misbehave is not None and self.misbehave[0] == self.calls:
            action = self.misbehave[1]
            if action == "raise":
                raise ZeroDivisionError("row controller divides by zero")
            if action == "hang":
                time.sleep(60.0)
            if action == "exit":
                os._exit(3)
            if action == "big":
                return np.zeros(v.size + 1)
        self.calls += 1
        return v * self.gain + self.calls

    def wide(self, v: np.ndarray) -> np.ndarray:
        return np.repeat(v * self.gain, 100)


def memfd_links(pid: int | str = "self") -> list[str]:
    """The shared blocks process ``pid`` holds: open descriptors and mappings."""
    fds = []
    for fd in Path(f"/proc/{pid}/fd").iterdir():
        try:
            fds.append(os.readlink(fd))
        except FileNotFoundError:
            continue
    maps = Path(f"/proc/{pid}/maps").read_text().splitlines()
    return [x for x in fds + maps if "formation_ctrl-nodes" in x]


@shared_only
def test_the_shared_transport_gives_what_the_socket_and_the_in_process_hosts_give():
    """Rounds of call_vectors with changing slices, a request larger than the block (it
    goes by socket) and replies wider than a row of the block (they come by socket),
    between pickled calls: the same arrays from every host."""
    gains = (2.0, -0.5, 3.0, 0.25)
    rng = np.random.default_rng(3)
    big = Layout.for_team(len(gains)).request + 4
    plan = []
    for size in (8, 0, 12, big, 20):  # four equal slices: replies of one common length
        plan.append(("scale", rng.normal(size=size), np.linspace(0, size, 5).astype(np.intp)))
    plan.append(("wide", rng.normal(size=8), np.array([0, 2, 4, 6, 8])))
    results = []
    for host in (
        InProcessHost([ControllerSpec(RowController, (g,)) for g in gains]),
        ProcessHost([ControllerSpec(RowController, (g,)) for g in gains], transport="socket"),
        ProcessHost([ControllerSpec(RowController, (g,)) for g in gains], transport="shared"),
    ):
        with host:
            got = [host.call_vectors(m, flat.copy(), b) for m, flat, b in plan]
            got.append(host.attribute("calls"))
        results.append(got)
    assert_same(results[0], results[1])
    assert_same(results[0], results[2])


@shared_only
@pytest.mark.parametrize(
    ("action", "reason"),
    [
        ("raise", r"controller raised ZeroDivisionError: row controller divides by zero"),
        ("hang", r"no reply within 0.5 s \(hung\)"),
        ("exit", r"worker process died \(exit code 3\)"),
        ("big", r"a reply of 48 bytes, not 5 floats"),
    ],
)
def test_a_failure_in_a_shared_round_names_the_robot_and_releases_everything(action, reason):
    rows = [ControllerSpec(RowController, (1.0, (2, action) if i == 2 else None)) for i in range(4)]
    host = ProcessHost(rows, transport="shared", timeout=0.5)
    pids = host.pids
    flat, bounds = np.arange(20.0), np.arange(0, 21, 5)
    assert all(memfd_links(pid) for pid in pids) and memfd_links()
    for _ in range(2):
        host.call_vectors("scale", flat, bounds)
    expected = rf"^robot 2: {reason} \(during scale at tick 0\)$"
    with pytest.raises(ControllerProcessError, match=expected) as info:
        host.call_vectors("scale", flat, bounds)
    if action == "raise":
        assert "ZeroDivisionError" in info.value.traceback_text
    assert host.closed and all_gone(pids, within=2.0)
    assert memfd_links() == []


@shared_only
def test_the_shared_block_has_no_file_name_and_is_released_at_close():
    with ProcessHost([ControllerSpec(RowController, (1.0,))] * 2, transport="shared") as host:
        links = memfd_links()
        assert links and all("/memfd:formation_ctrl-nodes (deleted)" in x for x in links)
        assert all(memfd_links(pid) for pid in host.pids)
    assert memfd_links() == []


@shared_only
def test_keyboard_interrupt_during_a_shared_round_stops_every_worker():
    host = ProcessHost([ControllerSpec(RowController, (1.0, (0, "hang")))] * 2, transport="shared")
    pids = host.pids
    interrupted(lambda: host.call_vectors("scale", np.ones(4), np.array([0, 2, 4])))
    assert host.closed and all_gone(pids, within=2.0)
    assert memfd_links() == []


def test_an_unknown_transport_is_refused():
    expected = re.escape(f"transport 'pigeon': expected one of {TRANSPORTS}")
    with pytest.raises(ValueError, match=expected):
        ProcessHost(specs(1), transport="pigeon")


@shared_only
def test_the_host_sleeps_once_per_shared_round_not_once_per_reply(monkeypatch):
    """Only the last worker's arrival wakes the host (nodes/shared.py ``arrive``): over many
    rounds of ten workers the host sleeps about once per round, where a wake-up per reply
    would be up to ten. The death checks and the timeout are put out of reach, so that
    only a wake-up ends a sleep: how many there are does not depend on how fast the
    workers answer (a fresh clone's cold workers made the 50 ms death checks count)."""
    monkeypatch.setattr(processes_module, "_DEATH_CHECK", 600.0)
    waits = []
    real_wait = processes_module.futex_wait

    def counted(*args):
        waits.append(args)
        return real_wait(*args)

    monkeypatch.setattr(processes_module, "futex_wait", counted)
    rounds, n = 200, 10
    specs = [ControllerSpec(RowController, (1.0,))] * n
    with ProcessHost(specs, transport="shared", timeout=600.0) as host:
        flat, bounds = np.arange(4.0 * n), np.arange(0, 4 * n + 1, 4)
        for _ in range(rounds):
            out = host.call_vectors("scale", flat, bounds)
    np.testing.assert_array_equal(out.ravel(), flat + rounds)  # scale: v + its call count
    assert len(waits) <= 1.25 * rounds
