"""One OS process per robot (``--processes``): each builds its controller and serves the
lock-step requests of :mod:`formation_ctrl.nodes.host`: over its own Unix socket pair, and
with the ``shared`` transport (the default on Linux x86-64) the float64 vector rounds of
:meth:`ProcessHost.call_vectors` — the runner's two requests per tick — through one shared
block with futex wake-ups (:mod:`formation_ctrl.nodes.shared`).

Requests of one stage go to every worker before any reply is read, so the robots compute
in parallel; one ``poll`` object watches every worker's socket and exit sentinel. A worker
that dies (its exit code), hangs (no reply within ``timeout``) or whose controller raises
ends the run at that request: every worker is terminated (SIGTERM, then SIGKILL after
0.5 s) and :class:`ControllerProcessError` names the robot.

Two round trips per control tick, not three: :meth:`ProcessHost.advance` sends nothing;
each worker gets tick k's ``advance`` in the same write as the next request (tick k+1's
``stage_one``) and runs it first, replying only if it fails. The lock-step order is the
same, and so is the error: a worker's shared progress counter
(:mod:`formation_ctrl.nodes.worker`) says whether it died, hung or raised inside the
advance (reported ``during advance`` at tick k) or after it (at the request that carried
it). A lone 1-D float64 array argument or result (the runner's fixed-layout messages,
:mod:`formation_ctrl.runner.robot_node`) travels as raw bytes, without pickling;
:meth:`ProcessHost.call_vectors` sends each robot its slice of one flat buffer straight
from that buffer's memory (one ``sendmsg`` of header, kind and slice) and reads the
replies into one (N, m) array.

The shared transport: the system calls, not the bytes, were the cost (≈ 22 per round on
this side: a ``sendmsg`` and a ``recv`` per worker and the polls). Through the block a
round is one ``FUTEX_WAKE`` for every worker and one ``FUTEX_WAIT`` until the last reply
(the last worker's count wakes this process, :func:`~formation_ctrl.nodes.shared.arrive`);
each worker waits once and counts itself once. Every other request (pickled calls, attributes,
the deferred advance, ``close``) still goes by socket, the workers told so through the
block; so does a round whose arguments exceed the block and a reply that is an error or
does not fit its row. While waiting, the workers' exit sentinels are looked at every
``_DEATH_CHECK`` seconds: a death is reported within that, a hang at the timeout, an error
with the controller's traceback, as on the socket.

Start method: ``forkserver`` on POSIX, ``spawn`` elsewhere. ``fork`` would copy a parent
that by then runs threads (MuJoCo, Rerun's recording stream, BLAS), and a child forked
while another thread holds a lock can deadlock; the fork server is a clean
single-threaded process, so a worker costs a fork plus the import of its factory's
module, against a fresh interpreter for ``spawn``; what the fork server preloads (e.g. the
compiled law, :mod:`formation_ctrl.runner.node_warmup`) every worker inherits.

Measured on the 2-core VM, 10 robots on the paper's states, machine loaded by other jobs
(load 4-9), per control tick: the transport alone (a controller that does no work, the
runner's real layouts) costs 1.0-1.2 ms of wall time over the same loop in process
(2.9-3.5 ms with three round trips and pickled message objects), 0.8-0.9 ms of this
process's CPU (was 1.6-1.9) and 0.08-0.09 ms of CPU per worker (was 0.22-0.26): ~50
system calls here (2 x 10 sends, 2 x 10 receives, 2-4 polls per round). Busy-polling
before blocking (0.1 and 0.3 ms) gave no gain and up to 2x this process's CPU. With the
real RobotNode (compiled law) a tick takes 2.6-3.9 ms of control in processes, 3.2-4.0 ms
of CPU over the workers, most of it the per-robot law's Python around its compiled loops
(~0.15-0.2 ms per robot and tick); in process the whole team's law is one compiled call
(0.2-0.35 ms). With ``call_vectors`` (one gather per stage in the runner, replies into
one array, replies sent from the array's memory), at load 3-5: this process's CPU per
tick 0.77-0.79 ms (0.83 before, same script), 3.5 polls per round (was ~5); what is left
is the system calls themselves (20 ``sendmsg``, 20 ``recv``, ~7 ``poll`` per tick;
the Python of the tick, its gather and the reads ~0.15 ms). Starting 10 workers: 0.2-0.5
s once the fork server runs; the fork server itself 3-5 s (numba's import and cache load,
once instead of in each worker's first tick).
"""

from __future__ import annotations

import itertools
import multiprocessing
import os
import select
import socket
import time
import weakref
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from multiprocessing.process import BaseProcess
from typing import Any, NoReturn

import numpy as np

from formation_ctrl.nodes.host import (
    ControllerProcessError,
    ControllerSpec,
    LockStepHost,
    default_names,
)
from formation_ctrl.nodes.shared import (
    ARRIVED,
    GEN,
    METHOD_BYTES,
    METHOD_LENGTH,
    ON_SOCKET,
    SOCKET_REQUEST,
    Layout,
    SharedBlock,
    futex_wait,
    futex_wake,
)
from formation_ctrl.nodes.shared import available as shared_available
from formation_ctrl.nodes.worker import (
    ARRAY,
    ARRAY_CALL,
    CALL,
    CLOSE,
    DEFERRED,
    ERROR,
    GETATTR,
    IN_DEFERRED,
    OK,
    SENT,
    Wire,
    dumps,
    is_float_vector,
    loads,
    serve,
)

DEFAULT_START_METHOD = (
    "forkserver" if "forkserver" in multiprocessing.get_all_start_methods() else "spawn"
)
_PRELOAD = ["numpy", "formation_ctrl.nodes.worker"]
"""Imported once by the fork server, so that its forks inherit them."""
_GRACE = 0.5
"""Seconds a worker gets to exit after SIGTERM (and after ``close``) before SIGKILL."""
_DEATH_CHECK = 0.05
"""Seconds between two looks at the workers' exit sentinels while waiting for shared
replies (a dead worker is reported within this, a hung one at the timeout)."""
TRANSPORTS = ("shared", "socket")
DEFAULT_TRANSPORT = "shared" if shared_available() else "socket"


_ONE_THREAD = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
"""One BLAS/OpenMP thread per worker: the processes are the parallelism, and ten workers'
thread pools spinning on two cores made the per-robot law twice as costly (measured)."""


@contextmanager
def _single_threaded_children() -> Iterator[None]:
    """Children started inside (and a fork server started inside) get ``_ONE_THREAD`` in
    their environment, unless the user set those variables; this process's is restored."""
    added = {k: v for k, v in _ONE_THREAD.items() if k not in os.environ}
    os.environ.update(added)
    try:
        yield
    finally:
        for key in added:
            os.environ.pop(key, None)


def _terminate(processes: list[BaseProcess], conns: list[Wire], blocks: list[SharedBlock]) -> None:
    """Stop every worker within about 2 x _GRACE seconds and release the pipes and the
    shared block."""
    started = [p for p in processes if p.pid is not None]
    for p in started:
        if p.is_alive():
            p.terminate()
    deadline = time.monotonic() + _GRACE
    for p in started:
        p.join(max(deadline - time.monotonic(), 0.0))
    for p in started:
        if p.is_alive():
            p.kill()
            p.join(_GRACE)
    for conn in conns:
        conn.close()
    for block in blocks:
        block.close()
    processes.clear()
    conns.clear()
    blocks.clear()


class ProcessHost(LockStepHost):
    """N worker processes, robot i's controller built there by ``specs[i].build()``.

    ``timeout`` [s]: the longest a request may take before the worker counts as hung;
    ``start_timeout`` [s]: the same for starting and building; ``preload``: modules the
    fork server imports once when it starts (with the first host of a run), besides
    numpy and the factories' modules; a worker of a fork server started without them (by
    an earlier host) imports them itself before building its controller, within
    ``start_timeout``. The fork server of Python 3.11 does not see the
    parent's ``sys.path`` additions, so only installed modules preload. Every worker
    re-runs the parent's ``__main__`` script (as with ``spawn``; it must guard its entry
    point): preloading what that script imports (e.g. ``pytest``) makes this cheap.
    Use as a context manager;
    ``close`` is idempotent, and workers are also stopped when the host is garbage
    collected, when the interpreter exits, and (by themselves) when this process dies.
    """

    def __init__(
        self,
        specs: Sequence[ControllerSpec],
        names: Sequence[str] | None = None,
        *,
        timeout: float = 5.0,
        start_timeout: float = 60.0,
        start_method: str | None = None,
        preload: Sequence[str] = (),
        transport: str = DEFAULT_TRANSPORT,
    ) -> None:
        if transport not in TRANSPORTS or (transport == "shared" and not shared_available()):
            raise ValueError(
                f"transport {transport!r}: expected one of {TRANSPORTS} "
                f"(shared on Linux x86-64 only)"
            )
        self.names = tuple(names) if names is not None else default_names(len(specs))
        if len(self.names) != len(specs):
            raise ValueError(f"{len(specs)} specs but {len(self.names)} names")
        self.timeout = timeout
        self.ticks = 0
        self._processes: list[BaseProcess] = []
        self._conns: list[Wire] = []
        self._poller = select.poll()
        self._fds: dict[int, tuple[bool, int]] = {}  # fd -> (is the exit sentinel, robot)
        self._sentinels = select.poll()  # the exit sentinels alone
        self._blocks: list[SharedBlock] = []  # the shared block, if that is the transport
        self._gen = 0  # the generation of the last shared request
        self._pending: list[bytes] | None = None  # each robot's deferred advance (its body)
        self._carrying_deferred = False  # the request in flight carries the deferred advance
        self._request_tick = 0  # the tick a failure of the request in flight is reported at
        self._finalizer = weakref.finalize(
            self, _terminate, self._processes, self._conns, self._blocks
        )
        context = multiprocessing.get_context(start_method or DEFAULT_START_METHOD)
        self._progress = context.RawArray("i", len(specs))
        if context.get_start_method() == "forkserver":
            modules = {spec.factory.__module__ for spec in specs} | set(preload)
            context.set_forkserver_preload([*_PRELOAD, *sorted(modules - set(_PRELOAD))])
        try:
            if transport == "shared":
                self._blocks.append(SharedBlock.create(Layout.for_team(len(specs))))
            with _single_threaded_children():
                self._start(context, specs, list(preload))
            self._collect("start", start_timeout)
        except BaseException:
            self._finalizer()
            raise

    def _start(self, context: Any, specs: Sequence[ControllerSpec], imports: list[str]) -> None:
        block = self._blocks[0] if self._blocks else None
        layout = None if block is None else block.layout
        for i, (name, spec) in enumerate(zip(self.names, specs, strict=True)):
            parent_end, child_end = socket.socketpair()
            process = context.Process(
                target=serve,
                args=(child_end, spec, self._progress, i, imports, layout),
                name=f"formation_ctrl {name}",
                daemon=True,
            )
            self._processes.append(process)
            self._conns.append(Wire(parent_end))
            try:
                process.start()
            except Exception as exc:  # e.g. a factory that cannot be pickled by name
                reason = f"cannot start its worker: {type(exc).__name__}: {exc}"
                raise ControllerProcessError(name, "start", 0, reason) from exc
            finally:
                child_end.close()
            if block is not None:  # the worker's first message: the block's descriptor
                try:
                    socket.send_fds(parent_end, [b"b"], [block.fd])
                except OSError:
                    raise ControllerProcessError(name, "start", 0, self._death(i)) from None
            for fd, is_sentinel in ((parent_end.fileno(), False), (process.sentinel, True)):
                self._poller.register(fd, select.POLLIN)
                self._fds[fd] = (is_sentinel, i)
            self._sentinels.register(process.sentinel, select.POLLIN)

    @property
    def pids(self) -> list[int]:
        """The workers' process ids, in robot order (empty once closed)."""
        return [p.pid for p in self._processes if p.pid is not None]

    @property
    def closed(self) -> bool:
        return not self._finalizer.alive

    def _body(self, method: str, args: tuple[Any, ...], packed: dict[int, bytes]) -> bytes:
        """``(method, packed_args)`` pickled; ``packed`` holds the pickles made so far, by
        object id (the objects stay alive in the caller's arguments)."""

        def pack(obj: Any) -> bytes:
            data = packed.get(id(obj))
            if data is None:
                data = packed[id(obj)] = dumps(obj)
            return data

        return dumps(
            (method, tuple([pack(x) for x in a] if isinstance(a, list) else pack(a) for a in args))
        )

    def call(self, method: str, per_robot_args: Sequence[tuple[Any, ...]]) -> list[Any]:
        """As :meth:`LockStepHost.call`; an object passed to several robots in one call
        (a broadcast heard by many) is pickled once, and a lone 1-D float64 array argument
        is sent as its raw bytes."""
        self._check_count(method, per_robot_args)
        packed: dict[int, bytes] = {}
        head = ARRAY_CALL + method.encode() + b"\0"
        messages = [
            head + args[0].tobytes()
            if len(args) == 1 and is_float_vector(args[0])
            else CALL + self._body(method, args, packed)
            for args in per_robot_args
        ]
        return self._exchange(method, messages)

    def call_vectors(self, method: str, flat: np.ndarray, bounds: np.ndarray) -> np.ndarray:
        """As :meth:`LockStepHost.call_vectors`: robot i's slice of ``flat`` is sent from
        ``flat``'s memory (no per-robot array or bytes object) and the replies are read
        into one (N, m) array, m the length of robot 0's reply."""
        self._check_count(method, bounds[1:])
        flat = np.ascontiguousarray(flat, dtype=np.float64)
        name = method.encode()
        block = self._blocks[0] if self._blocks else None
        if (
            block is not None
            and self._pending is None
            and flat.shape[0] <= block.layout.request
            and len(name) <= METHOD_BYTES
        ):
            return self._shared_round(method, name, flat, bounds)
        view = memoryview(flat).cast("B")
        head = ARRAY_CALL + method.encode() + b"\0"
        edges = (bounds * 8).tolist()
        messages = [(head, view[a:b]) for a, b in itertools.pairwise(edges)]
        return self._exchange(method, messages, vectors=True)

    def advance(self, dt: float, per_robot_args: Sequence[Any]) -> None:
        """As :meth:`LockStepHost.advance`, sent with the next request (in the same write,
        served first): one round trip per tick saved. A failure of the advance is reported
        with that next request as ``during advance`` at this tick. ``close`` drops an
        advance no request followed (its controllers are discarded)."""
        self._check_count("advance per_robot_args", per_robot_args)
        if self.closed:
            raise ControllerProcessError("host", "advance", self.ticks, "the host is closed")
        if self._pending is not None:  # two advances in a row: the first one on its own
            bodies = self._take_pending()
            self._exchange("advance", [CALL + body for body in bodies], self.ticks - 1)
        packed: dict[int, bytes] = {}
        bodies: dict[int, bytes] = {}  # one body for the robots given the same object
        pending = []
        for x in per_robot_args:
            body = bodies.get(id(x))
            if body is None:
                body = bodies[id(x)] = self._body("advance", (dt, x), packed)
            pending.append(body)
        self._pending = pending
        self.ticks += 1

    def attribute(self, name: str) -> list[Any]:
        message = GETATTR + name.encode()
        return self._exchange(f"getattr {name}", [message] * len(self.names))

    def close(self) -> None:
        """Ask every worker to exit, wait up to 0.5 s, then terminate what is left."""
        if self.closed:
            return
        self._pending = None
        for conn in self._conns:
            try:
                conn.send(CLOSE)
            except OSError:
                pass  # that worker is gone already
        self._wake_for_socket()
        deadline = time.monotonic() + _GRACE
        for p in self._processes:
            p.join(max(deadline - time.monotonic(), 0.0))
        self._finalizer()

    def _take_pending(self) -> list[bytes]:
        pending, self._pending = self._pending or [], None
        return pending

    def _exchange(
        self, request: str, messages: list[Any], tick: int | None = None, vectors: bool = False
    ) -> Any:
        """Send each worker its message (bytes, or a tuple of parts; after the deferred
        advance, if one is pending) and collect the replies (``vectors``: into one array,
        :meth:`_collect`); a failure is reported at ``tick`` (default: ``ticks``)."""
        if self.closed:
            raise ControllerProcessError("host", request, self.ticks, "the host is closed")
        deferred = self._take_pending()
        self._carrying_deferred = bool(deferred)
        self._request_tick = self.ticks if tick is None else tick
        try:
            for i, message in enumerate(messages):
                try:
                    if deferred:
                        self._progress[i] = SENT
                        self._conns[i].send(DEFERRED + deferred[i], message)
                    else:
                        self._conns[i].send(message)
                except OSError:
                    self._fail(i, request, self._death(i))
            self._wake_for_socket()
            return self._collect(request, self.timeout, vectors)
        except BaseException:
            self._finalizer()  # no worker outlives a failed or interrupted request
            raise
        finally:
            self._carrying_deferred = False

    def _collect(self, request: str, timeout: float, vectors: bool = False) -> Any:
        """Read one reply from every worker, watching their sentinels and the clock: the
        list of them, or with ``vectors`` the (N, m) array of their float64 vectors."""
        replies: list[Any] = [None] * len(self._conns)
        rows: np.ndarray | None = None
        pending = set(range(len(self._conns)))
        deadline = time.monotonic() + timeout
        while pending:
            remaining = deadline - time.monotonic()
            events = self._poller.poll(remaining * 1e3) if remaining > 0 else []
            if not events:
                self._fail(min(pending), request, f"no reply within {timeout:g} s (hung)")
            died = []
            for fd, _ in events:
                is_sentinel, i = self._fds[fd]
                if is_sentinel:
                    died.append(i)
                elif i in pending:
                    if vectors:
                        rows = self._read_row(i, request, rows)
                    else:
                        replies[i] = self._read(i, request)
                    pending.discard(i)
            for i in died:
                if i in pending and select.select([self._conns[i]], [], [], 0)[0]:
                    continue  # its last reply arrived after this poll: read it first
                self._fail(i, request, self._death(i))
        return replies if not vectors else rows

    def _wake(self, method_length: int) -> None:
        """Start a shared round: the next generation, every worker woken by one system call;
        ``method_length``: that of the method name in the block, or ``SOCKET_REQUEST``."""
        block = self._blocks[0]
        self._gen = self._gen % (2**31 - 1) + 1
        block.control[METHOD_LENGTH] = method_length
        block.control[ARRIVED] = 0
        block.control[GEN] = self._gen
        futex_wake(block.gen_address)

    def _wake_for_socket(self) -> None:
        """With the shared transport: tell the workers that their request is on the socket."""
        if self._blocks:
            self._wake(SOCKET_REQUEST)

    def _shared_round(
        self, method: str, name: bytes, flat: np.ndarray, bounds: np.ndarray
    ) -> np.ndarray:
        """:meth:`call_vectors` through the shared block: the arguments written there, every
        worker woken, the (N, m) replies read from there (or from a worker's socket, for
        an error or a reply that does not fit)."""
        if self.closed:
            raise ControllerProcessError("host", method, self.ticks, "the host is closed")
        self._request_tick = self.ticks
        block = self._blocks[0]
        try:
            block.request[: flat.shape[0]] = flat
            block.bounds[:] = bounds
            block.method[: len(name)] = np.frombuffer(name, dtype=np.uint8)
            self._wake(len(name))
            self._await_shared(method)
            on_socket = block.status == ON_SOCKET
            vectors = [
                self._socket_vector(i, method) if on_socket[i] else None
                for i in range(len(self.names))
            ]
            widths = [block.lengths[i] if v is None else v.shape[0] for i, v in enumerate(vectors)]
            m = widths[0]
            for i, width in enumerate(widths):
                if width != m:
                    self._fail(i, method, f"a reply of {8 * width} bytes, not {m} floats")
            rows = block.reply[:, :m].copy()
            for i, v in enumerate(vectors):
                if v is not None:
                    rows[i] = v
            return rows
        except BaseException:
            self._finalizer()  # no worker outlives a failed or interrupted request
            raise

    def _await_shared(self, request: str) -> None:
        """Sleep until every worker marked its slot done with this generation (each then
        counts itself in the arrivals word, and the count that reaches N wakes this
        process: :func:`~formation_ctrl.nodes.shared.arrive`); a worker whose sentinel
        fires first died, one that has not replied within the timeout hung.

        The slots decide, the count only wakes: a worker's count may land after this
        round is over (its slot was done) and the next round's reset, so the count is
        never below the workers arrived, and the last of them always wakes this process."""
        block, gen = self._blocks[0], self._gen
        deadline = time.monotonic() + self.timeout
        look = time.monotonic() + _DEATH_CHECK
        while True:
            arrived = int(block.control[ARRIVED])
            waiting = np.flatnonzero(block.done != gen)
            if waiting.size == 0:
                return
            now = time.monotonic()
            if now >= look:
                for fd, _ in self._sentinels.poll(0):
                    i = self._fds[fd][1]
                    if block.done[i] != gen:
                        self._fail(i, request, self._death(i))
                look = now + _DEATH_CHECK
            if now >= deadline:
                self._fail(int(waiting[0]), request, f"no reply within {self.timeout:g} s (hung)")
            futex_wait(block.arrived_address, arrived, min(deadline, look) - now)

    def _socket_vector(self, i: int, request: str) -> np.ndarray:
        """Robot i's reply from its socket, which must be a float64 vector (an error reply
        raises with the robot's name)."""
        reply = self._receive(i, request)
        if reply[:1] != ARRAY or (len(reply) - 1) % 8:
            self._read(i, request, reply)  # raises for an error; else returns a value:
            self._fail(i, request, f"a reply that is not a float64 vector {reply[:16]!r}")
        return np.frombuffer(reply, dtype=np.float64, offset=1)

    def _read_row(self, i: int, request: str, rows: np.ndarray | None) -> np.ndarray:
        """Robot i's float64 vector reply written into ``rows[i]`` (allocated, (N, m), at
        the first reply); an error reply or a vector of another length fails the run."""
        row = self._socket_vector(i, request)
        if rows is None:
            rows = np.empty((len(self._conns), row.shape[0]))
        m = rows.shape[1]
        if row.shape[0] != m:
            self._fail(i, request, f"a reply of {8 * row.shape[0]} bytes, not {m} floats")
        rows[i] = row
        return rows

    def _receive(self, i: int, request: str) -> bytes:
        try:
            return self._conns[i].recv()
        except (EOFError, OSError):
            self._fail(i, request, self._death(i))

    def _read(self, i: int, request: str, reply: bytes | None = None) -> Any:
        if reply is None:
            reply = self._receive(i, request)
        kind, body = reply[:1], memoryview(reply)[1:]
        if kind == ARRAY:
            return np.frombuffer(reply, dtype=np.float64, offset=1).copy()
        if kind == OK:
            return loads(body)
        if kind != ERROR:
            self._fail(i, request, f"unreadable reply {reply[:16]!r}")
        type_name, message, traceback_text = loads(body)
        self._fail(i, request, f"controller raised {type_name}: {message}", traceback_text)

    def _death(self, i: int) -> str:
        process = self._processes[i]
        process.join(_GRACE)
        code = process.exitcode
        if code is None:
            return "its socket closed while the process still runs"
        if code < 0:
            return f"worker process died (killed by signal {-code})"
        return f"worker process died (exit code {code})"

    def _fail(
        self, i: int, request: str, reason: str, traceback_text: str | None = None
    ) -> NoReturn:
        """Stop every worker and raise for robot ``i``: at the deferred advance if that is
        where its worker was (its progress counter), else at ``request``."""
        tick = self._request_tick
        if self._carrying_deferred and self._progress[i] == IN_DEFERRED:
            request, tick = "advance", tick - 1
        self._finalizer()
        raise ControllerProcessError(self.names[i], request, tick, reason, traceback_text)
