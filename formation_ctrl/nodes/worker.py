"""The loop one robot's controller process runs, and the messages it exchanges.

Wire protocol: length-prefixed messages over a Unix socket pair (:class:`Wire`), each
request a kind byte and its body:

- ``CALL + dumps((method, packed_args))``: ``packed_args`` holds, for each argument, its
  own pickle (``bytes``), or for a list argument the list of its elements' pickles: the
  parent pickles a message once however many robots hear it;
- ``ARRAY_CALL + method + NUL + raw float64 bytes``: a call whose only argument is a
  1-D float64 array (the fixed-layout messages of
  :mod:`formation_ctrl.runner.robot_node`), sent without pickling;
- ``DEFERRED + dumps((method, packed_args))``: a call that is answered only if it fails;
  the parent sends it in the same write as the request that follows it (``advance`` of
  tick k with ``stage_one`` of tick k+1: one round trip instead of two);
- ``GETATTR + name``; ``CLOSE``.

Replies: ``OK + dumps(value)``, ``ARRAY + raw bytes`` for a 1-D float64 array value, or
``ERROR + dumps((type_name, message, traceback))``. The worker sends one reply
when its controller is built (or failed to build) and one per request other than a
deferred call that succeeded; ``CLOSE`` and a closed socket end the loop.

``progress`` (shared with the parent, one int per robot) says where a worker is in a
request that carries a deferred call: the parent writes ``SENT`` before sending it, the
worker ``IN_DEFERRED`` when it starts the deferred call and ``IN_MAIN`` when that is done,
so that a worker that dies or hangs is reported at the call it was in.

Numpy arrays inside pickles travel as raw bytes + dtype + shape (:func:`dumps`), several
times cheaper than numpy's own pickling for the small arrays messages carry.

The worker ignores SIGINT (Ctrl+C reaches the whole process group: the parent decides and
closes its workers) and exits by itself as soon as its parent process is gone, even while
its controller is busy: a watchdog thread waits on the parent's sentinel.
"""

from __future__ import annotations

import copyreg
import importlib
import io
import multiprocessing
import os
import pickle
import signal
import socket
import struct
import threading
import traceback
from multiprocessing.connection import wait
from typing import Any

import numpy as np

from formation_ctrl.nodes.host import ControllerSpec
from formation_ctrl.nodes.shared import (
    GEN,
    ON_SOCKET,
    Layout,
    SharedBlock,
    arrive,
    futex_wait,
)

EXIT_PARENT_GONE = 75
"""Exit code of a worker whose parent process died."""


_HEADER = struct.Struct("!I")


_VIEWS = (np.ndarray, memoryview)
"""Parts whose size is ``nbytes`` (a memoryview of bytes or an array); ``len`` for bytes."""


class Wire:
    """One end of a worker's socket: whole messages, each a 4-byte length and its bytes.

    A message that has arrived is read with a single ``recv`` (``multiprocessing``'s
    ``Connection`` needs two per message; in a VM each system call costs ~20 us).
    """

    def __init__(self, sock: socket.socket) -> None:
        self.sock = sock
        self._buffer = bytearray()

    def fileno(self) -> int:
        return self.sock.fileno()

    def send(self, *messages: Any) -> None:
        """Send the messages in order, with one system call (``sendmsg``, no copy into one
        buffer); a message is a bytes-like object or a tuple of them (its parts)."""
        parts: list[Any] = []
        total = 0
        for m in messages:
            pieces = m if type(m) is tuple else (m,)
            size = sum([p.nbytes if type(p) in _VIEWS else len(p) for p in pieces])
            parts.append(_HEADER.pack(size))
            parts.extend(pieces)
            total += _HEADER.size + size
        sent = self.sock.sendmsg(parts)
        if sent < total:  # a partial write (a message larger than the socket's buffer)
            self.sock.sendall(b"".join([bytes(p) for p in parts])[sent:])

    def recv(self) -> bytes:
        """The next message; blocks until it is complete. EOFError once the peer is gone."""
        buffer = self._buffer
        if not buffer:  # the usual case: one recv holds exactly one whole message
            chunk = self.sock.recv(65536)
            if not chunk:
                raise EOFError("the other end of the worker's socket closed")
            if len(chunk) >= _HEADER.size and _HEADER.unpack_from(chunk)[0] + _HEADER.size == len(
                chunk
            ):
                return chunk[_HEADER.size :]
            buffer += chunk
        while True:
            if len(buffer) >= _HEADER.size:
                end = _HEADER.size + _HEADER.unpack_from(buffer)[0]
                if len(buffer) >= end:
                    message = bytes(buffer[_HEADER.size : end])
                    del buffer[:end]
                    return message
            chunk = self.sock.recv(65536)
            if not chunk:
                raise EOFError("the other end of the worker's socket closed")
            buffer += chunk

    def close(self) -> None:
        self.sock.close()


CALL, ARRAY_CALL, DEFERRED, GETATTR, CLOSE = b"c", b"a", b"d", b"g", b"q"
"""Request kinds (first byte)."""
OK, ARRAY, ERROR = b"o", b"f", b"e"
"""Reply kinds (first byte)."""
SENT, IN_DEFERRED, IN_MAIN = 0, 1, 2
"""Values of a worker's ``progress`` during a request that carries a deferred call."""


def _rebuild_array(data: bytes, dtype: str, shape: tuple[int, ...]) -> np.ndarray:
    return np.frombuffer(data, dtype=dtype).reshape(shape).copy()


def _reduce_array(a: np.ndarray) -> tuple[Any, ...]:
    if a.dtype.hasobject:
        return a.__reduce_ex__(pickle.HIGHEST_PROTOCOL)
    return _rebuild_array, (a.tobytes(), a.dtype.str, a.shape)


_DISPATCH = copyreg.dispatch_table.copy()
_DISPATCH[np.ndarray] = _reduce_array


def dumps(obj: Any) -> bytes:
    """``pickle.dumps`` with plain numpy arrays as raw bytes (C order, writable on load)."""
    buffer = io.BytesIO()
    pickler = pickle.Pickler(buffer, protocol=pickle.HIGHEST_PROTOCOL)
    pickler.dispatch_table = _DISPATCH
    pickler.dump(obj)
    return buffer.getvalue()


loads = pickle.loads


def unpack(packed_args: tuple[Any, ...]) -> tuple[Any, ...]:
    """Arguments from their pickles: ``bytes`` -> object, list of ``bytes`` -> list."""
    return tuple(loads(a) if isinstance(a, bytes) else [loads(b) for b in a] for a in packed_args)


def error_reply(exc: BaseException) -> bytes:
    text = "".join(traceback.format_exception(exc))
    message = str(exc).splitlines()[0] if str(exc) else ""
    return ERROR + dumps((type(exc).__name__, message, text))


def is_float_vector(x: Any) -> bool:
    """A 1-D float64 numpy array: what travels as raw bytes (``ARRAY_CALL``, ``ARRAY``)."""
    return type(x) is np.ndarray and x.dtype == np.float64 and x.ndim == 1


def value_reply(value: Any) -> bytes | tuple[bytes, np.ndarray]:
    """``ARRAY + raw bytes`` for a 1-D float64 array (as the parts ``(ARRAY, array)``, for
    :meth:`Wire.send`), else ``OK + dumps(value)``."""
    if is_float_vector(value):
        return ARRAY, np.ascontiguousarray(value)
    return OK + dumps(value)


def _exit_with_parent() -> None:
    parent = multiprocessing.parent_process()
    if parent is None:
        return
    sentinel = parent.sentinel

    def watch() -> None:
        wait([sentinel])
        os._exit(EXIT_PARENT_GONE)

    threading.Thread(target=watch, name="parent-watchdog", daemon=True).start()


def _answer(controller: Any, kind: bytes, request: bytes) -> Any:
    """The value a request asks for (raises what the controller raises)."""
    if kind == ARRAY_CALL:
        end = request.index(b"\0")
        arg = np.frombuffer(request, dtype=np.float64, offset=end + 1).copy()
        return getattr(controller, request[1:end].decode())(arg)
    if kind in (CALL, DEFERRED):
        method, packed_args = loads(memoryview(request)[1:])
        return getattr(controller, method)(*unpack(packed_args))
    if kind == GETATTR:
        return getattr(controller, request[1:].decode())
    raise ValueError(f"unknown request {kind!r}")


def _serve_message(wire: Wire, controller: Any, progress: Any, index: int) -> bytes:
    """Receive one request on the socket and answer it (a deferred call is answered only
    on failure); its kind, ``CLOSE`` once told to close or the socket is gone."""
    try:
        request = wire.recv()
    except (EOFError, OSError):
        return CLOSE
    kind = request[:1]
    if kind == CLOSE:
        return CLOSE
    if kind == DEFERRED:
        progress[index] = IN_DEFERRED
    try:
        value = _answer(controller, kind, request)
    except Exception as exc:  # reported to the parent, which raises it with the robot's name
        wire.send(error_reply(exc))
        return kind
    if kind == DEFERRED:
        progress[index] = IN_MAIN
    else:
        wire.send(value_reply(value))
    return kind


def _serve_shared(
    wire: Wire, controller: Any, block: SharedBlock, index: int, progress: Any, gen: int
) -> None:
    """Answer the requests of the shared block (:mod:`formation_ctrl.nodes.shared`) until
    told to close: a request in the block gets its reply row there, or on the socket (an
    error, a reply that is not a float64 vector that fits); a request on the socket is
    read from there (after the deferred call it may carry). ``gen``: the generation
    before this worker said it was ready."""
    n, width = block.layout.n, block.layout.reply
    while True:
        while int(block.control[GEN]) == gen:
            futex_wait(block.gen_address, gen, None)
        gen = int(block.control[GEN])
        method = block.method_name()
        if method is None:  # on the socket: a deferred call, then its request, or one request
            kind = _serve_message(wire, controller, progress, index)
            if kind == DEFERRED:
                kind = _serve_message(wire, controller, progress, index)
            if kind == CLOSE:
                return
            continue
        status = 0
        try:
            a, b = block.bounds[index], block.bounds[index + 1]
            value = getattr(controller, method)(block.request[a:b].copy())
        except Exception as exc:
            wire.send(error_reply(exc))
            status = ON_SOCKET
        else:
            if is_float_vector(value) and value.shape[0] <= width:
                block.reply[index, : value.shape[0]] = value
                block.lengths[index] = value.shape[0]
            else:
                wire.send(value_reply(value))
                status = ON_SOCKET
        block.status[index] = status
        block.done[index] = gen
        arrive(block.arrived_address, block.spare_address, n)  # the last one wakes the host


def serve(
    sock: socket.socket,
    spec: ControllerSpec,
    progress: Any,
    index: int,
    imports: list[str],
    layout: Layout | None = None,
) -> None:
    """Import ``imports`` (a no-op for what the fork server imported already), build the
    controller from ``spec``, then answer requests until told to close: on ``sock``, or
    with a ``layout``, through the shared block whose descriptor is the first message on
    ``sock``; ``progress[index]`` is this worker's progress counter (module docstring)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGHUP, signal.SIG_IGN)  # the host ends the run (runner.run)
    _exit_with_parent()
    block = None
    if layout is not None:
        _, fds, _, _ = socket.recv_fds(sock, 1, 1)
        block = SharedBlock.attach(fds[0], layout)
    wire = Wire(sock)
    try:
        for module in imports:
            importlib.import_module(module)
        controller = spec.build()
    except Exception as exc:
        wire.send(error_reply(exc))
        return
    if block is not None:
        gen = int(block.control[GEN])  # read before ready: the host's first wake bumps it
        wire.send(OK + dumps(None))
        _serve_shared(wire, controller, block, index, progress, gen)
        return
    wire.send(OK + dumps(None))
    while _serve_message(wire, controller, progress, index) != CLOSE:
        pass
