"""The loop one robot's controller process runs, and the messages it exchanges.

Wire protocol: length-prefixed messages over a Unix socket pair (:class:`Wire`):

- requests, one pickled tuple each: ``("call", method, packed_args)``, ``("getattr",
  name)``, ``("close",)``. ``packed_args`` holds, for each argument, its own pickle
  (``bytes``), or for a list argument the list of its elements' pickles: the parent
  pickles a message once however many robots hear it;
- replies: ``OK + dumps(value)`` or ``ERROR + dumps((type_name, message, traceback))``;
- the worker sends one reply when its controller is built (or failed to build) and one
  per ``call`` / ``getattr``; ``close`` and a closed socket end the loop.

Numpy arrays travel as raw bytes + dtype + shape (:func:`dumps`), several times cheaper
than numpy's own pickling for the small arrays messages carry.

The worker ignores SIGINT (Ctrl+C reaches the whole process group: the parent decides and
closes its workers) and exits by itself as soon as its parent process is gone, even while
its controller is busy: a watchdog thread waits on the parent's sentinel.
"""

from __future__ import annotations

import copyreg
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

EXIT_PARENT_GONE = 75
"""Exit code of a worker whose parent process died."""


_HEADER = struct.Struct("!I")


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

    def send(self, data: bytes) -> None:
        self.sock.sendall(_HEADER.pack(len(data)) + data)

    def recv(self) -> bytes:
        """The next message; blocks until it is complete. EOFError once the peer is gone."""
        buffer = self._buffer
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


OK = b"o"
ERROR = b"e"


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


def _exit_with_parent() -> None:
    parent = multiprocessing.parent_process()
    if parent is None:
        return
    sentinel = parent.sentinel

    def watch() -> None:
        wait([sentinel])
        os._exit(EXIT_PARENT_GONE)

    threading.Thread(target=watch, name="parent-watchdog", daemon=True).start()


def _reply(controller: Any, request: tuple[Any, ...]) -> bytes:
    try:
        if request[0] == "call":
            _, method, packed_args = request
            value = getattr(controller, method)(*unpack(packed_args))
        elif request[0] == "getattr":
            value = getattr(controller, request[1])
        else:
            raise ValueError(f"unknown request {request[0]!r}")
        return OK + dumps(value)
    except Exception as exc:  # reported to the parent, which raises it with the robot's name
        return error_reply(exc)


def serve(sock: socket.socket, spec: ControllerSpec) -> None:
    """Build the controller from ``spec``, then answer requests on ``sock`` until told to
    close."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    _exit_with_parent()
    wire = Wire(sock)
    try:
        controller = spec.build()
    except Exception as exc:
        wire.send(error_reply(exc))
        return
    wire.send(OK + dumps(None))
    while True:
        try:
            request = loads(wire.recv())
        except (EOFError, OSError):
            return
        if request[0] == "close":
            return
        wire.send(_reply(controller, request))
